//! The ROS 2 node of this crate on ros2-client: domain from `ROS_DOMAIN_ID`, name and namespace
//! from [`RosArgs`], explicit QoS on every endpoint, declared parameters with read-only support
//! and a validator, accepted changes delivered through a channel, and `/rosout` logging that
//! honours `--log-level`.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use ros2_client::log::LogLevel as WireLogLevel;
use ros2_client::rosout::{NodeLoggingHandle, RosoutRaw};
use ros2_client::{
    Context, ContextOptions, Message, MessageTypeName, Name, Node, NodeName, NodeOptions,
    Parameter, ParameterValue, Publisher, QosProfile, Spinner, Subscription,
};
use smol::channel::{Receiver, Sender};
use thiserror::Error;

use super::args::{LogLevel, RosArgs, RosArgsError, validate_namespace, validate_node_name};
use super::qos;
use super::security::{SecurityEnv, SecurityError, SecurityMode, SecurityPlan, plan_security};

/// Name of the parameter every ROS node declares for simulated time.
pub const USE_SIM_TIME: &str = "use_sim_time";

/// Highest domain id whose RTPS ports fit in 16 bits: 7400 + 250 * 232 + 11 < 65536
/// (RTPS 2.x port mapping, as documented in "The ROS_DOMAIN_ID" concept page).
pub const MAX_DOMAIN_ID: u16 = 232;

/// Errors of setting up the node and its endpoints.
#[derive(Debug, Error)]
pub enum RosNodeError {
    /// A ROS argument or name is invalid.
    #[error(transparent)]
    Args(#[from] RosArgsError),
    /// `ROS_DOMAIN_ID` is set but not a domain id.
    #[error("ROS_DOMAIN_ID `{value}` is invalid: {reason}")]
    BadDomainId { value: String, reason: String },
    /// The security asked for (`ROS_SECURITY_*`, `--enclave`) cannot be had.
    #[error(transparent)]
    Security(#[from] SecurityError),
    /// ros2-client or RustDDS refused to create something.
    #[error("cannot create {what}: {reason}")]
    Create { what: String, reason: String },
    /// Two parameter specs share a name.
    #[error("parameter `{name}` is declared twice")]
    DuplicateParameter { name: String },
    /// A spec uses a name the node declares itself.
    #[error("parameter `{name}` is reserved (declared by the node itself)")]
    ReservedParameter { name: String },
    /// An override (`-p` or params file) has another type than the declared parameter.
    #[error("parameter `{name}` is declared as {declared} but was given {given}")]
    ParameterOverrideType {
        name: String,
        declared: String,
        given: String,
    },
    /// The validator rejected an initial or overridden value.
    #[error("parameter `{name}` = {value} rejected: {reason}")]
    ParameterRejected {
        name: String,
        value: String,
        reason: String,
    },
}

/// Reads a domain id the way rcl reads `ROS_DOMAIN_ID`: unset or empty means 0, otherwise a
/// decimal integer in `0..=MAX_DOMAIN_ID`.
pub fn domain_id_from_env_value(value: Option<&str>) -> Result<u16, RosNodeError> {
    let Some(text) = value.map(str::trim).filter(|t| !t.is_empty()) else {
        return Ok(0);
    };
    let bad = |reason: String| RosNodeError::BadDomainId {
        value: text.to_string(),
        reason,
    };
    let id: u32 = text
        .parse()
        .map_err(|_| bad("not a non-negative integer".to_string()))?;
    if id > u32::from(MAX_DOMAIN_ID) {
        return Err(bad(format!("must be at most {MAX_DOMAIN_ID}")));
    }
    Ok(id as u16)
}

/// How to build the node.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeConfig {
    /// Node name before `__node` remapping (default: "gearbox_sim").
    pub node_name: String,
    /// Namespace before `__ns` remapping, absolute (default: "/").
    pub namespace: String,
    /// DDS domain id; `None` reads `ROS_DOMAIN_ID` (default: None).
    pub domain_id: Option<u16>,
    /// Parameter values from params files, applied before `-p` values (default: empty).
    pub parameter_overrides: Vec<(String, ParameterValue)>,
    /// The `ROS_SECURITY_*` variables; `None` reads them from the process (default: None).
    pub security_env: Option<SecurityEnv>,
}

impl Default for NodeConfig {
    fn default() -> Self {
        Self {
            node_name: "gearbox_sim".to_string(),
            namespace: "/".to_string(),
            domain_id: None,
            parameter_overrides: Vec::new(),
            security_env: None,
        }
    }
}

impl NodeConfig {
    /// Checks names and the domain id.
    pub fn validate(&self) -> Result<(), RosNodeError> {
        validate_node_name(&self.node_name)?;
        validate_namespace(&self.namespace)?;
        if let Some(id) = self.domain_id
            && id > MAX_DOMAIN_ID
        {
            return Err(RosNodeError::BadDomainId {
                value: id.to_string(),
                reason: format!("must be at most {MAX_DOMAIN_ID}"),
            });
        }
        Ok(())
    }
}

/// A parameter the node declares.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterSpec {
    /// Parameter name, dotted for nested names.
    pub name: String,
    /// Value before overrides; its type is the parameter's type.
    pub initial: ParameterValue,
    /// If true, only overrides at start-up may set it; `ros2 param set` is refused.
    pub read_only: bool,
    /// The application's validator refuses every set after start-up, with a reason of its own
    /// (unlike `read_only`, which the node enforces with rclcpp's reason);
    /// `describe_parameters` reports such a parameter read-only too.
    pub refused_after_start: bool,
    /// Human-readable description.
    pub description: String,
}

/// An accepted parameter change, sent after the node started.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterChange {
    /// Parameter name.
    pub name: String,
    /// New value.
    pub value: ParameterValue,
}

/// Application check of a parameter value; `Err(reason)` is returned to the setter
/// (the `reason` of `rcl_interfaces/SetParametersResult`).
pub type ParameterValidator =
    Box<dyn Fn(&str, &ParameterValue) -> Result<(), String> + Send + Sync>;

/// Reason rclcpp gives when a read-only parameter is set (`node_parameters.cpp`).
pub fn read_only_reason(name: &str) -> String {
    format!("parameter '{name}' cannot be set because it is read-only")
}

fn type_name(value: &ParameterValue) -> String {
    format!("{:?}", value.to_parameter_type())
}

/// Computes the start-up value of every declared parameter (specs, then `overrides` in order)
/// and checks each with `validator`. Pure: used by [`RosNode::new`] and testable without DDS.
pub fn resolve_initial_parameters(
    specs: &[ParameterSpec],
    overrides: &[(String, ParameterValue)],
    validator: &(dyn Fn(&str, &ParameterValue) -> Result<(), String> + Send + Sync),
) -> Result<Vec<Parameter>, RosNodeError> {
    let mut values: BTreeMap<String, ParameterValue> = BTreeMap::new();
    for spec in specs {
        if spec.name == USE_SIM_TIME {
            return Err(RosNodeError::ReservedParameter {
                name: spec.name.clone(),
            });
        }
        if values
            .insert(spec.name.clone(), spec.initial.clone())
            .is_some()
        {
            return Err(RosNodeError::DuplicateParameter {
                name: spec.name.clone(),
            });
        }
    }
    values.insert(USE_SIM_TIME.to_string(), ParameterValue::Boolean(false));
    for (name, given) in overrides {
        // As rclcpp, an override for an undeclared parameter is ignored.
        let Some(current) = values.get_mut(name) else {
            continue;
        };
        if std::mem::discriminant(current) != std::mem::discriminant(given) {
            return Err(RosNodeError::ParameterOverrideType {
                name: name.clone(),
                declared: type_name(current),
                given: type_name(given),
            });
        }
        *current = given.clone();
    }
    for (name, value) in &values {
        if name != USE_SIM_TIME
            && let Err(reason) = validator(name, value)
        {
            return Err(RosNodeError::ParameterRejected {
                name: name.clone(),
                value: format!("{value:?}"),
                reason,
            });
        }
    }
    Ok(values
        .into_iter()
        .map(|(name, value)| Parameter { name, value })
        .collect())
}

/// The rcl logger name of a node: its fully qualified name without the leading `/`, with `.`
/// for `/` (rcl `rcl_node_get_logger_name`).
pub fn logger_name(node_name: &str, namespace: &str) -> String {
    let ns = namespace.trim_start_matches('/');
    if ns.is_empty() {
        node_name.to_string()
    } else {
        format!("{}.{node_name}", ns.replace('/', "."))
    }
}

/// A cheap, cloneable logger writing to `/rosout` (and stderr), filtered by the level.
#[derive(Clone)]
pub struct RosLogger {
    handle: Arc<NodeLoggingHandle>,
    name: String,
    min_level: LogLevel,
    console: bool,
}

impl RosLogger {
    /// The logger name (also the `name` field of `rcl_interfaces/Log`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The lowest level that is emitted.
    pub fn min_level(&self) -> LogLevel {
        self.min_level
    }

    /// Whether a message of `level` is emitted.
    pub fn enabled(&self, level: LogLevel) -> bool {
        level != LogLevel::Unset && level >= self.min_level
    }

    /// Emits `message` at `level` if enabled.
    pub fn log(&self, level: LogLevel, message: &str) {
        if !self.enabled(level) {
            return;
        }
        let wire = match level {
            LogLevel::Unset | LogLevel::Debug => WireLogLevel::Debug,
            LogLevel::Info => WireLogLevel::Info,
            LogLevel::Warn => WireLogLevel::Warn,
            LogLevel::Error => WireLogLevel::Error,
            LogLevel::Fatal => WireLogLevel::Fatal,
        };
        let stamp = ros2_client::builtin_interfaces::Time::now();
        if self.console {
            let nanos = stamp.to_nanos();
            eprintln!(
                "[{level:?}] [{}.{:09}] [{}]: {message}",
                nanos.div_euclid(1_000_000_000),
                nanos.rem_euclid(1_000_000_000),
                self.name
            );
        }
        self.handle
            .rosout_raw(stamp, wire, &self.name, message, file!(), "", line!());
    }

    /// Level 10.
    pub fn debug(&self, message: &str) {
        self.log(LogLevel::Debug, message);
    }
    /// Level 20.
    pub fn info(&self, message: &str) {
        self.log(LogLevel::Info, message);
    }
    /// Level 30.
    pub fn warn(&self, message: &str) {
        self.log(LogLevel::Warn, message);
    }
    /// Level 40.
    pub fn error(&self, message: &str) {
        self.log(LogLevel::Error, message);
    }
    /// Level 50.
    pub fn fatal(&self, message: &str) {
        self.log(LogLevel::Fatal, message);
    }
}

/// The running node: context, ros2-client node, logger and parameter channel.
pub struct RosNode {
    node: Node,
    args: RosArgs,
    node_name: String,
    namespace: String,
    domain_id: u16,
    security: SecurityPlan,
    logger: RosLogger,
    changes: Receiver<ParameterChange>,
    specs: Vec<ParameterSpec>,
    // Dropped last: RustDDS says goodbye when the participant goes.
    _context: Context,
}

fn create_error(what: impl Into<String>, reason: impl std::fmt::Debug) -> RosNodeError {
    RosNodeError::Create {
        what: what.into(),
        reason: format!("{reason:?}"),
    }
}

/// The ros2-client context (the DDS participant) in `domain_id`, with DDS Security from the
/// enclave when the plan says so.
fn new_context(domain_id: u16, security: &SecurityPlan) -> Result<Context, RosNodeError> {
    let options = ContextOptions::new().domain_id(domain_id);
    match &security.mode {
        SecurityMode::Off | SecurityMode::Unsecured { .. } => Context::with_options(options)
            .map_err(|e| create_error(format!("DDS participant in domain {domain_id}"), e)),
        SecurityMode::Secured { enclave, dir, .. } => {
            #[cfg(feature = "security")]
            {
                // SROS2 keys are unencrypted PKCS#8 (sros2 writes them so): no password.
                let options = options.enable_security(dir, String::new());
                Context::with_options(options).map_err(|e| {
                    SecurityError::Participant {
                        enclave: enclave.clone(),
                        dir: dir.clone(),
                        reason: format!("{e:?}"),
                    }
                    .into()
                })
            }
            #[cfg(not(feature = "security"))]
            {
                // plan_security never plans Secured without the feature.
                let _ = options;
                Err(SecurityError::Participant {
                    enclave: enclave.clone(),
                    dir: dir.clone(),
                    reason: "built without the `security` feature".to_string(),
                }
                .into())
            }
        }
    }
}

impl RosNode {
    /// Creates the DDS participant and the node. `parameters` are declared (plus
    /// `use_sim_time`), their start-up values taken from the config's overrides then `-p`;
    /// `validator` checks every value, at start-up and on each remote set.
    pub fn new(
        config: &NodeConfig,
        args: &RosArgs,
        parameters: Vec<ParameterSpec>,
        validator: ParameterValidator,
    ) -> Result<Self, RosNodeError> {
        config.validate()?;
        let node_name = args.node_name(&config.node_name)?;
        let namespace = args.namespace(&config.node_name, &config.namespace)?;
        let domain_id = match config.domain_id {
            Some(id) => id,
            None => domain_id_from_env_value(std::env::var("ROS_DOMAIN_ID").ok().as_deref())?,
        };

        let mut overrides = config.parameter_overrides.clone();
        overrides.extend(
            args.params_for_node(&node_name)
                .map(|p| (p.name.clone(), p.value.clone())),
        );
        let initial = resolve_initial_parameters(&parameters, &overrides, validator.as_ref())?;
        let specs = parameters.clone();

        let read_only: Arc<BTreeMap<String, bool>> = Arc::new(
            parameters
                .iter()
                .map(|p| (p.name.clone(), p.read_only))
                .collect(),
        );
        // ros2-client also runs the validator and set action on the declared values while the
        // node is built; read-only checks and change notifications start after that.
        let started = Arc::new(AtomicBool::new(false));
        let (notify, changes): (Sender<ParameterChange>, Receiver<ParameterChange>) =
            smol::channel::unbounded();

        let started_v = Arc::clone(&started);
        let read_only_v = Arc::clone(&read_only);
        let full_validator = move |name: &str, value: &ParameterValue| {
            if started_v.load(Ordering::SeqCst) && read_only_v.get(name).copied().unwrap_or(false) {
                return Err(read_only_reason(name));
            }
            validator(name, value)
        };
        let started_a = Arc::clone(&started);
        let set_action = move |name: &str, value: &ParameterValue| {
            if started_a.load(Ordering::SeqCst) {
                // Unbounded: fails only when the application dropped the receiver.
                let _ = notify.try_send(ParameterChange {
                    name: name.to_string(),
                    value: value.clone(),
                });
            }
            Ok(())
        };

        let rosout = args.rosout_logs.unwrap_or(true);
        let mut options = NodeOptions::new()
            .enable_rosout(rosout)
            .start_parameter_services(true)
            .parameter_validator(Box::new(full_validator))
            .parameter_set_action(Box::new(set_action));
        for p in &initial {
            options = options.declare_parameter(&p.name, p.value.clone());
        }

        let security_env = config
            .security_env
            .clone()
            .unwrap_or_else(SecurityEnv::from_process);
        let security = plan_security(
            &security_env,
            args.enclave.as_deref(),
            cfg!(feature = "security"),
        )?;
        let context = new_context(domain_id, &security)?;
        let ros_name = NodeName::new(&namespace, &node_name)
            .map_err(|e| create_error(format!("node name {namespace} {node_name}"), e))?;
        let node = context
            .new_node(ros_name, options)
            .map_err(|e| create_error("node", e))?;
        started.store(true, Ordering::SeqCst);
        // What `ros2 param describe` shows (ros2-client answers a placeholder otherwise,
        // vendor/README.md ros2-client patch 2).
        for spec in &specs {
            node.set_parameter_descriptor(ros2_client::parameters::ParameterDescriptor {
                name: spec.name.clone(),
                param_type: spec.initial.to_parameter_type(),
                description: spec.description.clone(),
                additional_constraints: String::new(),
                read_only: spec.read_only || spec.refused_after_start,
                dynamic_typing: false,
                range: ros2_client::parameters::NumericRange::NotSpecified,
            });
        }

        let logger_name = logger_name(&node_name, &namespace);
        let logger = RosLogger {
            handle: Arc::new(node.logging_handle()),
            min_level: args.effective_log_level(&logger_name),
            name: logger_name,
            console: args.stdout_logs.unwrap_or(true),
        };
        for warning in args.warnings.iter().chain(&security.warnings) {
            logger.warn(warning);
        }
        if let SecurityMode::Secured { .. } = security.mode {
            logger.info(&security.summary());
        }
        Ok(Self {
            node,
            args: args.clone(),
            node_name,
            namespace,
            domain_id,
            security,
            logger,
            changes,
            specs,
            _context: context,
        })
    }

    /// The spinner future (parameter services, discovery info); run it on the executor.
    pub fn spinner(&mut self) -> Result<Spinner, RosNodeError> {
        self.node.spinner().map_err(|e| create_error("spinner", e))
    }

    /// Node name after remapping.
    pub fn name(&self) -> &str {
        &self.node_name
    }

    /// Namespace after remapping.
    pub fn namespace(&self) -> &str {
        &self.namespace
    }

    /// `/ns/name`.
    pub fn fully_qualified_name(&self) -> String {
        self.node.fully_qualified_name()
    }

    /// The DDS domain in use.
    pub fn domain_id(&self) -> u16 {
        self.domain_id
    }

    /// The DDS security the participant runs with, and why.
    pub fn security(&self) -> &SecurityPlan {
        &self.security
    }

    /// The node's logger.
    pub fn logger(&self) -> &RosLogger {
        &self.logger
    }

    /// Accepted parameter changes (remote or local sets) after start-up, in order.
    pub fn parameter_changes(&self) -> Receiver<ParameterChange> {
        self.changes.clone()
    }

    /// The declared parameters with their descriptions and read-only flags (what the
    /// `describe_parameters` service answers too); read-only is enforced on every set.
    pub fn parameter_specs(&self) -> &[ParameterSpec] {
        &self.specs
    }

    /// The current value of a parameter.
    pub fn parameter(&self, name: &str) -> Option<ParameterValue> {
        self.node.get_parameter(name)
    }

    /// Whether `use_sim_time` is true.
    pub fn use_sim_time(&self) -> bool {
        self.parameter(USE_SIM_TIME) == Some(ParameterValue::Boolean(true))
    }

    /// Resolves a topic name with this node's name, namespace and remaps.
    pub fn resolve_topic(&self, topic: &str) -> Result<String, RosNodeError> {
        Ok(self
            .args
            .resolve_topic_name(topic, &self.node_name, &self.namespace)?)
    }

    fn topic(
        &mut self,
        topic: &str,
        type_name: MessageTypeName,
        qos: &QosProfile,
    ) -> Result<ros2_client::dds::rustdds::Topic, RosNodeError> {
        let resolved = self.resolve_topic(topic)?;
        let name =
            Name::parse(&resolved).map_err(|e| create_error(format!("topic {resolved}"), e))?;
        self.node
            .create_topic(&name, type_name, qos)
            .map_err(|e| create_error(format!("topic {resolved}"), e))
    }

    /// A publisher of `M` on `topic` (resolved and remapped) with the given QoS.
    pub fn publisher<M: Message>(
        &mut self,
        topic: &str,
        type_name: MessageTypeName,
        qos: &QosProfile,
    ) -> Result<Publisher<M>, RosNodeError> {
        let t = self.topic(topic, type_name, qos)?;
        self.node
            .create_publisher(&t, Some(qos.clone()))
            .map_err(|e| create_error(format!("publisher on {topic}"), e))
    }

    /// Forgets a publisher of this node that was dropped (ros2-client would otherwise list it
    /// in `ros_discovery_info` and keep its matched-reader set for the node's lifetime).
    pub fn forget_publisher(&mut self, writer: ros2_client::dds::rustdds::GUID) {
        self.node.forget_publisher(writer);
    }

    /// How many subscriptions DDS has matched with `publisher` (one of this node's).
    ///
    /// ros2-client logs an error through the `log` crate while no subscription has ever
    /// matched; the node installs no `log` logger, so that costs one level check.
    pub fn subscription_count<M: Message>(&self, publisher: &Publisher<M>) -> usize {
        publisher.get_subscription_count(&self.node)
    }

    /// A subscription to `M` on `topic` (resolved and remapped) with the given QoS.
    pub fn subscription<M: Message + 'static>(
        &mut self,
        topic: &str,
        type_name: MessageTypeName,
        qos: &QosProfile,
    ) -> Result<Subscription<M>, RosNodeError> {
        let t = self.topic(topic, type_name, qos)?;
        self.node
            .create_subscription(&t, Some(qos.clone()))
            .map_err(|e| create_error(format!("subscription on {topic}"), e))
    }

    /// The `/clock` publisher with the type rclcpp and rosbag2 use, `rosgraph_msgs/msg/Clock`
    /// (ros2-client's own clock uses `builtin_interfaces/Time`, which nobody matches).
    /// `M` must serialize as `rosgraph_msgs/Clock { builtin_interfaces/Time clock }`.
    pub fn clock_publisher<M: Message>(&mut self) -> Result<Publisher<M>, RosNodeError> {
        self.publisher(
            "/clock",
            MessageTypeName::new("rosgraph_msgs", "Clock"),
            &qos::CLOCK,
        )
    }

    /// The underlying ros2-client node, for what this wrapper does not cover.
    pub fn inner(&mut self) -> &mut Node {
        &mut self.node
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn accept_all() -> ParameterValidator {
        Box::new(|_, _| Ok(()))
    }

    fn spec(name: &str, initial: ParameterValue) -> ParameterSpec {
        ParameterSpec {
            name: name.into(),
            initial,
            read_only: false,
            refused_after_start: false,
            description: String::new(),
        }
    }

    #[test]
    fn domain_id_follows_rcl_get_default_domain_id() {
        // rcl_get_default_domain_id: unset or empty -> default; otherwise an unsigned integer.
        // The upper bound 232 is where the RTPS port (7400 + 250 * id + offsets) leaves u16.
        assert_eq!(domain_id_from_env_value(None).unwrap(), 0);
        assert_eq!(domain_id_from_env_value(Some("")).unwrap(), 0);
        assert_eq!(domain_id_from_env_value(Some("7")).unwrap(), 7);
        assert_eq!(domain_id_from_env_value(Some("232")).unwrap(), 232);
        for bad in ["233", "-1", "abc", "1.5", "70000"] {
            let err = domain_id_from_env_value(Some(bad)).unwrap_err();
            assert!(err.to_string().contains(bad), "{err}");
        }
        let cfg = NodeConfig {
            domain_id: Some(233),
            ..NodeConfig::default()
        };
        assert!(cfg.validate().is_err());
        assert!(NodeConfig::default().validate().is_ok());
    }

    #[test]
    fn logger_names_follow_rcl() {
        // rcl: logger name is the FQN without leading slash, '/' replaced by '.'.
        assert_eq!(logger_name("sim", "/"), "sim");
        assert_eq!(logger_name("sim", "/gearbox/left"), "gearbox.left.sim");
    }

    #[test]
    fn overrides_apply_in_order_and_keep_types() {
        let specs = vec![
            spec("gain", ParameterValue::Double(1.0)),
            spec("label", ParameterValue::String("a".into())),
        ];
        let overrides = vec![
            ("gain".to_string(), ParameterValue::Double(2.0)),
            ("gain".to_string(), ParameterValue::Double(3.0)),
            ("undeclared".to_string(), ParameterValue::Integer(1)),
            (USE_SIM_TIME.to_string(), ParameterValue::Boolean(true)),
        ];
        let values = resolve_initial_parameters(&specs, &overrides, &*accept_all()).unwrap();
        let get = |n: &str| values.iter().find(|p| p.name == n).map(|p| p.value.clone());
        assert_eq!(get("gain"), Some(ParameterValue::Double(3.0)));
        assert_eq!(get(USE_SIM_TIME), Some(ParameterValue::Boolean(true)));
        assert_eq!(get("undeclared"), None);

        // rclcpp throws InvalidParameterTypeException for an override of another type.
        let wrong = vec![("gain".to_string(), ParameterValue::Integer(2))];
        let err = resolve_initial_parameters(&specs, &wrong, &*accept_all()).unwrap_err();
        assert!(
            matches!(err, RosNodeError::ParameterOverrideType { ref name, .. } if name == "gain")
        );
    }

    #[test]
    fn validator_checks_start_up_values_and_duplicates_are_refused() {
        let specs = vec![spec("gain", ParameterValue::Double(-1.0))];
        let validator: ParameterValidator = Box::new(|name, value| match value {
            ParameterValue::Double(d) if *d < 0.0 => Err(format!("{name} must be >= 0")),
            _ => Ok(()),
        });
        let err = resolve_initial_parameters(&specs, &[], &*validator).unwrap_err();
        assert!(err.to_string().contains("gain must be >= 0"), "{err}");

        let dup = vec![
            spec("a", ParameterValue::Integer(1)),
            spec("a", ParameterValue::Integer(2)),
        ];
        assert!(matches!(
            resolve_initial_parameters(&dup, &[], &*accept_all()),
            Err(RosNodeError::DuplicateParameter { .. })
        ));
        let reserved = vec![spec(USE_SIM_TIME, ParameterValue::Boolean(true))];
        assert!(matches!(
            resolve_initial_parameters(&reserved, &[], &*accept_all()),
            Err(RosNodeError::ReservedParameter { .. })
        ));
    }
}
