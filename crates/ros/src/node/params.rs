//! The node's parameters: the gearbox registry ([`gearbox_sim_core::config::PARAMETERS`]) extended by the
//! node-only entries ([`NODE_PARAMETERS`], the same [`ParamSpec`] type and entry macros on
//! [`NodeParams`]), their start-up values from params files and `-p`, and the checks of
//! run-time changes. The crack growth and torque steps are the run's
//! [`gearbox_sim_core::scenario::Scenario`], which builds the engine's schedule.
//!
//! One typing path: every scalar, from `-p` or from a params file, is typed by rcl's rules
//! ([`gearbox_sim_core::config::value::rcl_scalar`]: params files through
//! [`gearbox_sim_core::config::read_params_file`], `-p` through
//! [`crate::ros::args::yaml_scalar_to_parameter_value`]), and [`to_param_value`] /
//! [`to_ros_value`] convert between ros2-client's [`ParameterValue`] and the registry's
//! [`ParamValue`] at this one boundary; every value is applied through the registry's typed
//! setters.

use std::path::PathBuf;

use ros2_client::ParameterValue;

use crate::ros::RosArgsError;
use crate::ros::args::RosArgs;
use crate::ros::node::{ParameterSpec, USE_SIM_TIME};
use crate::topics::{DiagnosticThresholds, TopicSettings};
use gearbox_sim_core::config::faults::FaultsConfig;
use gearbox_sim_core::config::{
    ConfigError, GearboxConfig, Mutability, PARAMETERS, ParamKind, ParamSpec, ParamValue, SetError,
    ValueSource, double_param, doubles_param, param_spec, read_params_file, string_param,
};
use gearbox_sim_core::physics::{GearSide, InputSchedule};
use gearbox_sim_core::scenario::{Scenario, ScenarioError, ScenarioInput};

/// Default node name (before `__node` remapping).
pub const NODE_NAME: &str = "gearbox_sim";

/// Parameters of the gearbox that the running engine can change (everything else is fixed
/// after start-up).
pub const ENGINE_RUNTIME_PARAMETERS: &[&str] = &[
    "crack_depth_m",
    "load_torque_nm",
    "driver_speed_rpm",
    "sensor.driver.noise_density_mps2_per_sqrt_hz",
    "sensor.driven.noise_density_mps2_per_sqrt_hz",
    "spall.depth_m",
    "spall.length_m",
    "spall.width_m",
    "spall.center_offset_m",
    "spall.face_offset_m",
    "pitting.count",
    "pitting.min_radius_m",
    "pitting.max_radius_m",
    "pitting.depth_m",
    "chip.length_m",
    "chip.width_m",
    "missing_tooth.tooth",
];

pub use gearbox_sim_core::scenario::{CrackGrowth, TorqueSteps};

/// Settings of the node itself.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeParams {
    /// Simulated seconds per wall-clock second; 0 = as fast as the subscribers allow
    /// (default: 1.0).
    pub realtime_factor: f64,
    /// Wall-clock period of publication, s: each message goes out at the first multiple of
    /// the period (from the start) at or after its deadline, so the node wakes once a period,
    /// not once a message; up to one period late, never early; 0 = each message at its own
    /// deadline (default: 0.0).
    pub publish_period_s: f64,
    /// The topics (rates, frames, diagnostics; `node_name` and `publish_clock` are set by the
    /// node) (default: [`TopicSettings::default`]).
    pub topics: TopicSettings,
    /// rosbag2 directory to record every published topic into, empty for none (default: "").
    pub record: String,
    /// Serve every topic over the Foxglove WebSocket protocol on `[ADDR:]PORT` (loopback when
    /// no address is given), empty for off (default: "").
    pub foxglove: String,
    /// Chunk compression of the `record` bag: "zstd", "lz4" or "none" (default: "zstd").
    pub bag_compression: String,
    /// Start a new file of the `record` bag after this much log time, s; 0 = never
    /// (default: 0.0).
    pub bag_max_duration_s: f64,
    /// Start a new file of the `record` bag before a file exceeds this size, MiB; 0 = never
    /// (default: 0.0).
    pub bag_max_size_mib: f64,
    /// Crack growth; a duration of 0 means none (default: none).
    pub crack_growth: CrackGrowth,
    /// Torque steps (default: none).
    pub torque_steps: TorqueSteps,
}

impl Default for NodeParams {
    fn default() -> Self {
        Self {
            realtime_factor: 1.0,
            publish_period_s: 0.0,
            topics: TopicSettings::default(),
            record: String::new(),
            foxglove: String::new(),
            bag_compression: "zstd".to_string(),
            bag_max_duration_s: 0.0,
            bag_max_size_mib: 0.0,
            crack_growth: CrackGrowth::default(),
            torque_steps: TorqueSteps::default(),
        }
    }
}

/// Errors of the node's parameters, naming the parameter and where its value came from.
#[derive(Debug, thiserror::Error)]
pub enum NodeParamError {
    /// A gearbox parameter is wrong (the message names the key and the file).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A node parameter has the wrong type.
    #[error("parameter `{name}` in {origin} must be of type {expected}, got {got}")]
    WrongType {
        /// The name.
        name: String,
        /// Where it came from.
        origin: ValueSource,
        /// Declared type.
        expected: ParamKind,
        /// The value given.
        got: String,
    },
    /// A node parameter value is not acceptable.
    #[error("parameter `{name}` in {origin}: {reason}")]
    Invalid {
        /// The name.
        name: String,
        /// Where it came from.
        origin: ValueSource,
        /// Why.
        reason: String,
    },
    /// A ROS name or argument is wrong.
    #[error(transparent)]
    Args(#[from] RosArgsError),
    /// A flag of `gearbox_sim node` is not acceptable (checked before the node starts).
    #[error("{flag} {value}: {reason}")]
    Flag {
        /// The flag.
        flag: &'static str,
        /// Its value.
        value: String,
        /// Why.
        reason: String,
    },
}

/// A node-only parameter: an entry of the one registry type ([`ParamSpec`]) on [`NodeParams`].
pub type NodeParamSpec = ParamSpec<NodeParams>;

/// Every node-only parameter, in `ros2 param list` order.
pub static NODE_PARAMETERS: &[NodeParamSpec] = &[
    double_param!(
        "realtime_factor",
        realtime_factor,
        StartupOnly,
        "Simulated seconds per wall-clock second, 0..1000; 0 = as fast as the subscribers allow (reliable QoS back-pressure); off 1.0 the node publishes /clock and stamps in sim time (default: 1.0)"
    ),
    double_param!(
        "publish_period_s",
        publish_period_s,
        StartupOnly,
        "Wall-clock period of publication, s, 0..1: each message goes out at the first tick at or after its deadline (the node wakes once a tick, not once a message; up to one tick late, never early); 0 = each message at its own deadline (default: 0.0)"
    ),
    double_param!(
        "imu_rate_hz",
        topics.imu_rate_hz,
        StartupOnly,
        "Rate of imu/data_raw, Hz, up to the sensor's output data rate; its band is 0.4 x the rate (default: 5000.0)"
    ),
    double_param!(
        "vibration_batch_s",
        topics.vibration_batch_s,
        StartupOnly,
        "Length of one vibration batch, s (default: 0.01)"
    ),
    string_param!(
        "frame_id",
        topics.driver_frame_id,
        "frame_id of the driver accelerometer (default: imu_link)"
    ),
    string_param!(
        "driven_frame_id",
        topics.driven_frame_id,
        "frame_id of the driven-side accelerometer (default: driven_imu_link)"
    ),
    string_param!(
        "gearbox_frame_id",
        topics.gearbox_frame_id,
        "frame_id of ground_truth (default: gearbox_link)"
    ),
    double_param!(
        "diagnostics_period_s",
        topics.diagnostics_period_s,
        StartupOnly,
        "Period of /diagnostics, s (default: 1.0)"
    ),
    double_param!(
        "ground_truth_period_s",
        topics.ground_truth_period_s,
        StartupOnly,
        "Period of ground_truth, s (default: 0.01)"
    ),
    double_param!(
        "diagnostics.fm4_warn",
        topics.thresholds.fm4_warn,
        Runtime,
        "FM4 at which the gear mesh status turns WARN (default: 3.2)"
    ),
    double_param!(
        "diagnostics.fm4_error",
        topics.thresholds.fm4_error,
        Runtime,
        "FM4 at which the gear mesh status turns ERROR (default: 10.0)"
    ),
    double_param!(
        "diagnostics.na4_warn",
        topics.thresholds.na4_warn,
        Runtime,
        "NA4 at which the gear mesh status turns WARN (default: 3.3)"
    ),
    double_param!(
        "diagnostics.na4_error",
        topics.thresholds.na4_error,
        Runtime,
        "NA4 at which the gear mesh status turns ERROR (default: 10.0)"
    ),
    string_param!(
        "hardware_id",
        topics.hardware_id,
        "hardware_id of the diagnostic statuses (default: gearbox_sim)"
    ),
    string_param!(
        "record",
        record,
        "rosbag2 directory (MCAP, metadata v8) recording every published topic, empty for none (default: '')"
    ),
    string_param!(
        "foxglove",
        foxglove,
        "Foxglove WebSocket server on [ADDR:]PORT serving every topic (loopback when no address), empty for off (default: '')"
    ),
    string_param!(
        "bag.compression",
        bag_compression,
        "MCAP chunk compression of the record bag: zstd, lz4 or none (default: zstd)"
    ),
    double_param!(
        "bag.max_duration_s",
        bag_max_duration_s,
        StartupOnly,
        "Split the record bag into a new file after this much log time, s; 0 = never (default: 0.0)"
    ),
    double_param!(
        "bag.max_size_mib",
        bag_max_size_mib,
        StartupOnly,
        "Split the record bag into a new file before one exceeds this size, MiB; 0 = never (default: 0.0)"
    ),
    double_param!(
        "crack_growth.to_m",
        crack_growth.to_m,
        StartupOnly,
        "Crack depth reached at the end of the growth, m (default: 0.0)"
    ),
    double_param!(
        "crack_growth.duration_s",
        crack_growth.duration_s,
        StartupOnly,
        "Duration of the linear crack growth from crack_depth_m to crack_growth.to_m, s; 0 = no growth (default: 0.0)"
    ),
    double_param!(
        "crack_growth.start_s",
        crack_growth.start_s,
        StartupOnly,
        "Simulated time at which the crack starts to grow, s (default: 0.0)"
    ),
    doubles_param!(
        "torque_steps.at_s",
        torque_steps.at_s,
        "Instants of load torque steps, s of simulated time, non-decreasing (default: [])"
    ),
    doubles_param!(
        "torque_steps.torque_nm",
        torque_steps.torque_nm,
        "Load torque from each instant of torque_steps.at_s on, N m (default: [])"
    ),
];

/// The node-only parameter `name`.
pub fn node_param_spec(name: &str) -> Option<&'static NodeParamSpec> {
    NODE_PARAMETERS.iter().find(|p| p.name == name)
}

impl NodeParams {
    /// Sets one node parameter (type-checked; ranges are checked by [`Self::validate`]).
    pub fn apply(
        &mut self,
        name: &str,
        value: &ParamValue,
        origin: &ValueSource,
    ) -> Result<(), NodeParamError> {
        let spec = node_param_spec(name).ok_or_else(|| NodeParamError::Invalid {
            name: name.to_string(),
            origin: origin.clone(),
            reason: "not a node parameter".into(),
        })?;
        spec.set(self, value).map_err(|e| match e {
            SetError::WrongType => NodeParamError::WrongType {
                name: name.to_string(),
                origin: origin.clone(),
                expected: spec.kind,
                got: value.to_string(),
            },
            SetError::Invalid(reason) => NodeParamError::Invalid {
                name: name.to_string(),
                origin: origin.clone(),
                reason,
            },
        })
    }

    /// Checks the ranges and the combinations.
    pub fn validate(&self, origin: &ValueSource) -> Result<(), NodeParamError> {
        let invalid = |name: &str, reason: String| NodeParamError::Invalid {
            name: name.to_string(),
            origin: origin.clone(),
            reason,
        };
        if !(0.0..=1000.0).contains(&self.realtime_factor) {
            return Err(invalid(
                "realtime_factor",
                format!("{} is outside 0..1000", self.realtime_factor),
            ));
        }
        if !(0.0..=1.0).contains(&self.publish_period_s) {
            return Err(invalid(
                "publish_period_s",
                format!("{} is outside 0..1", self.publish_period_s),
            ));
        }
        self.topics.validate().map_err(|e| match e {
            crate::topics::TopicError::Invalid {
                field,
                reason,
                value,
            } => invalid(field, format!("{value}: {reason}")),
            other => invalid("imu_rate_hz", other.to_string()),
        })?;
        if !self.foxglove.is_empty() {
            crate::live::FoxgloveConfig::parse_address(&self.foxglove)
                .map_err(|e| invalid("foxglove", e.to_string()))?;
        }
        crate::recording::ChunkCompression::parse(&self.bag_compression)
            .map_err(|e| invalid("bag.compression", e.to_string()))?;
        crate::recording::SplitConfig::from_limits(self.bag_max_duration_s, self.bag_max_size_mib)
            .map_err(|e| invalid("bag", e.to_string()))?;
        // Every growth field is checked, even when a zero duration turns the growth off.
        Scenario {
            crack_growth: Some(self.crack_growth.clone()),
            ..self.scenario()
        }
        .validate()
        .map_err(|e| scenario_error(e, origin))
    }

    /// The run's scenario: the crack growth (when its duration is positive) and the torque
    /// steps.
    pub fn scenario(&self) -> Scenario {
        Scenario {
            crack_growth: (self.crack_growth.duration_s > 0.0).then(|| self.crack_growth.clone()),
            torque_steps: self.torque_steps.clone(),
            speed_ramp: None,
        }
    }

    /// The input schedule of a run: the configured operating point, the crack growth and the
    /// torque steps. The growth's final depth is checked against the severed-tooth limit.
    pub fn schedule(&self, config: &GearboxConfig) -> Result<InputSchedule, NodeParamError> {
        self.schedule_from(config, &ValueSource::Configuration)
    }

    /// [`Self::schedule`], naming `origin` in errors.
    pub fn schedule_from(
        &self,
        config: &GearboxConfig,
        origin: &ValueSource,
    ) -> Result<InputSchedule, NodeParamError> {
        self.scenario()
            .schedule(config, &ValueSource::Configuration)
            .map_err(|e| scenario_error(e, origin))
    }
}

/// A scenario's rejection as the node's: the parameter it names, the scenario's reason.
fn scenario_error(error: ScenarioError, origin: &ValueSource) -> NodeParamError {
    NodeParamError::Invalid {
        name: error
            .input()
            .map_or("crack_growth", ScenarioInput::parameter)
            .to_string(),
        origin: origin.clone(),
        reason: error.to_string(),
    }
}

/// A ros2-client value as a registry value (`NotSet` and byte arrays have no counterpart).
pub fn to_param_value(value: &ParameterValue) -> Option<ParamValue> {
    Some(match value {
        ParameterValue::NotSet | ParameterValue::ByteArray(_) => return None,
        ParameterValue::Boolean(b) => ParamValue::Bool(*b),
        ParameterValue::Integer(i) => ParamValue::Integer(*i),
        ParameterValue::Double(d) => ParamValue::Double(*d),
        ParameterValue::String(s) => ParamValue::String(s.clone()),
        ParameterValue::BooleanArray(v) => ParamValue::BoolArray(v.clone()),
        ParameterValue::IntegerArray(v) => ParamValue::IntegerArray(v.clone()),
        ParameterValue::DoubleArray(v) => ParamValue::DoubleArray(v.clone()),
        ParameterValue::StringArray(v) => ParamValue::StringArray(v.clone()),
    })
}

/// A registry value as a ros2-client value.
pub fn to_ros_value(value: &ParamValue) -> ParameterValue {
    match value {
        ParamValue::Bool(b) => ParameterValue::Boolean(*b),
        ParamValue::Integer(i) => ParameterValue::Integer(*i),
        ParamValue::Double(d) => ParameterValue::Double(*d),
        ParamValue::String(s) => ParameterValue::String(s.clone()),
        ParamValue::BoolArray(v) => ParameterValue::BooleanArray(v.clone()),
        ParamValue::IntegerArray(v) => ParameterValue::IntegerArray(v.clone()),
        ParamValue::DoubleArray(v) => ParameterValue::DoubleArray(v.clone()),
        ParamValue::StringArray(v) => ParameterValue::StringArray(v.clone()),
    }
}

/// The value as its declared type: an integer where a double (array) is declared converts, as
/// the registries' setters accept it; anything else stays as it is.
fn as_declared(kind: ParamKind, value: ParamValue) -> ParamValue {
    match (kind, &value) {
        (ParamKind::Double, ParamValue::Integer(_)) => {
            value.as_f64().map_or(value, ParamValue::Double)
        }
        (ParamKind::DoubleArray, ParamValue::IntegerArray(_)) => {
            value.as_f64_array().map_or(value, ParamValue::DoubleArray)
        }
        _ => value,
    }
}

/// Both configurations of a node.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NodeSetup {
    /// The gearbox.
    pub gearbox: GearboxConfig,
    /// The node itself.
    pub node: NodeParams,
}

impl NodeSetup {
    /// Applies one value to whichever registry declares `name`.
    pub fn apply(
        &mut self,
        name: &str,
        value: &ParamValue,
        origin: &ValueSource,
    ) -> Result<(), NodeParamError> {
        if node_param_spec(name).is_some() {
            self.node.apply(name, value, origin)
        } else {
            Ok(self.gearbox.apply(name, value, origin)?)
        }
    }

    /// Validates both configurations and the schedule.
    pub fn validate(&self, origin: &ValueSource) -> Result<(), NodeParamError> {
        self.gearbox.validate_from(origin)?;
        self.node.validate(origin)?;
        self.node.schedule_from(&self.gearbox, origin)?;
        Ok(())
    }

    /// Reads the start-up values: the defaults, then every `--params-file` (sections for the
    /// node's fully qualified name, in file order), then the `-p` values for the node. Errors
    /// name the parameter and the file (or the command line).
    pub fn from_ros_args(args: &RosArgs) -> Result<Self, NodeParamError> {
        let node_name = args.node_name(NODE_NAME)?;
        let namespace = args.namespace(NODE_NAME, "/")?;
        let fqn = if namespace == "/" {
            format!("/{node_name}")
        } else {
            format!("{namespace}/{node_name}")
        };
        let mut setup = NodeSetup::default();
        let mut last_origin = ValueSource::Configuration;
        for path in &args.params_files {
            let assignments =
                read_params_file(path, &fqn).map_err(|e| NodeParamError::Config(e.into()))?;
            for a in assignments {
                let origin = ValueSource::File {
                    path: path.clone(),
                    section: a.section.clone(),
                };
                setup.apply(&a.name, &a.value, &origin)?;
            }
            last_origin = ValueSource::File {
                path: path.clone(),
                section: "(all sections)".into(),
            };
        }
        for p in args.params_for_node(&node_name) {
            let origin = ValueSource::CommandLine;
            let value = to_param_value(&p.value).ok_or_else(|| NodeParamError::Invalid {
                name: p.name.clone(),
                origin: origin.clone(),
                reason: format!("{:?} is not a supported parameter value", p.value),
            })?;
            setup.apply(&p.name, &value, &origin)?;
            last_origin = origin;
        }
        setup.validate(&last_origin)?;
        Ok(setup)
    }

    /// Every parameter the node declares (the gearbox's, then the node's) with its value;
    /// `use_sim_time` is declared by [`crate::ros::RosNode`] itself.
    pub fn parameter_specs(&self) -> Vec<ParameterSpec> {
        // Start-up-only parameters, and engine parameters the running simulation does not
        // take, are refused by `check_runtime_change` with the node's own reason.
        fn declare<T>(p: &ParamSpec<T>, target: &T, engine: bool) -> ParameterSpec {
            ParameterSpec {
                name: p.name.to_string(),
                initial: to_ros_value(&as_declared(p.kind, p.get(target))),
                read_only: false,
                refused_after_start: p.mutability == Mutability::StartupOnly
                    || (engine && !ENGINE_RUNTIME_PARAMETERS.contains(&p.name)),
                description: p.description.to_string(),
            }
        }
        let gearbox = PARAMETERS
            .iter()
            .filter(|p| p.name != USE_SIM_TIME)
            .map(|p| declare(p, &self.gearbox, true));
        let node = NODE_PARAMETERS
            .iter()
            .map(|p| declare(p, &self.node, false));
        gearbox.chain(node).collect()
    }

    /// The `--record` directory or the `record` parameter.
    pub fn record_dir(&self, flag: Option<&PathBuf>) -> Option<PathBuf> {
        flag.cloned()
            .or_else(|| (!self.node.record.is_empty()).then(|| PathBuf::from(&self.node.record)))
    }
}

/// A run-time change the node must hand to the engine or the topic layer.
#[derive(Debug, Clone, PartialEq)]
pub enum RuntimeChange {
    /// New crack depth, m.
    CrackDepth(f64),
    /// New load torque, N m.
    LoadTorque(f64),
    /// New driver speed, rpm.
    DriverSpeed(f64),
    /// New noise density of a sensor, m/s^2/sqrt(Hz).
    NoiseDensity(GearSide, f64),
    /// New faults beside the crack (a severity of the spall, pitting or chip, or the missing
    /// tooth changed); the whole validated set, which the engine installs at once.
    Faults(FaultsConfig),
    /// New diagnostic thresholds.
    Thresholds(DiagnosticThresholds),
}

/// Checks a run-time set of `name` to `value` against `setup` (the values accepted so far); on
/// success updates `setup` and returns what changed, on error leaves `setup` as it was and
/// returns the reason (for `SetParametersResult.reason`).
pub fn check_runtime_change(
    setup: &mut NodeSetup,
    name: &str,
    value: &ParameterValue,
) -> Result<RuntimeChange, String> {
    let converted = to_param_value(value)
        .ok_or_else(|| format!("{value:?} is not a supported value for `{name}`"))?;
    if let Some(spec) = node_param_spec(name) {
        if spec.mutability == Mutability::StartupOnly {
            return Err(format!(
                "parameter `{name}` cannot be changed at run time (node settings are fixed after start-up; restart the node with a new params file)"
            ));
        }
        let mut next = setup.node.clone();
        next.apply(name, &converted, &ValueSource::Runtime)
            .and_then(|()| next.validate(&ValueSource::Runtime))
            .map_err(|e| e.to_string())?;
        let change = RuntimeChange::Thresholds(next.topics.thresholds.clone());
        setup.node = next;
        return Ok(change);
    }
    let Some(spec) = param_spec(name) else {
        return Err(format!("parameter `{name}` is not declared"));
    };
    if spec.mutability == Mutability::Runtime && !ENGINE_RUNTIME_PARAMETERS.contains(&name) {
        return Err(format!(
            "parameter `{name}` cannot be changed at run time (the running simulation changes only {}; restart the node with a new params file)",
            ENGINE_RUNTIME_PARAMETERS.join(", ")
        ));
    }
    let is_fault = ["spall.", "pitting.", "chip.", "missing_tooth."]
        .iter()
        .any(|prefix| name.starts_with(prefix));
    let mut next = setup.gearbox.clone();
    next.apply_runtime(name, &converted).map_err(|e| {
        // A fault is checked as a whole (the message names the fault): say which value
        // made it fail.
        if is_fault {
            format!("{name} = {converted}: {e}")
        } else {
            e.to_string()
        }
    })?;
    let change = match name {
        "crack_depth_m" => RuntimeChange::CrackDepth(next.crack.depth_m),
        "load_torque_nm" => RuntimeChange::LoadTorque(next.operating.load_torque_nm),
        "driver_speed_rpm" => RuntimeChange::DriverSpeed(next.operating.driver_speed_rpm),
        "sensor.driver.noise_density_mps2_per_sqrt_hz" => RuntimeChange::NoiseDensity(
            GearSide::Driver,
            next.sensors
                .driver
                .accelerometer_config()
                .noise_density_mps2_per_sqrt_hz,
        ),
        "sensor.driven.noise_density_mps2_per_sqrt_hz" => RuntimeChange::NoiseDensity(
            GearSide::Driven,
            next.sensors
                .driven
                .accelerometer_config()
                .noise_density_mps2_per_sqrt_hz,
        ),
        _ if is_fault => RuntimeChange::Faults(next.faults.clone()),
        _ => return Err(format!("parameter `{name}` cannot be changed at run time")),
    };
    setup.gearbox = next;
    Ok(change)
}
