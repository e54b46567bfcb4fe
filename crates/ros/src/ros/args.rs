//! The standard ROS 2 command-line arguments (`--ros-args ... [--]`), parsed as rcl does.
//!
//! ros2-client parses none of them, so this module follows `rcl/src/rcl/arguments.c`
//! (ros2/rcl, Jazzy): every `--ros-args` opens a ROS section, a bare `--` closes it, and
//! there may be several sections. Arguments outside the sections are returned untouched (for
//! clap); the closing `--` tokens are consumed. Inside a section an unknown flag is an error,
//! as in rclcpp (`UnknownROSArgsError`).
//!
//! Name handling follows rcl as well: node names and namespaces are validated like
//! `rmw_validate_node_name` / `rmw_validate_namespace`, topic names are expanded like
//! `rcl_expand_topic_name` (relative names go under the namespace, `~` is the node's private
//! namespace, `{node}`/`{ns}`/`{namespace}` substitutions), and remap rules are matched on the
//! expanded names, first matching rule wins (`rcl_remap.c`).

use std::path::PathBuf;

use ros2_client::ParameterValue;

use gearbox_sim_core::config::ros_names;
use gearbox_sim_core::config::value::{ParamValue, rcl_scalar};
use thiserror::Error;
use yaml_rust2::parser::{Event, Parser, Tag};
use yaml_rust2::scanner::TScalarStyle;

/// Errors from parsing `--ros-args` or validating ROS names. Each names the offending argument.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RosArgsError {
    /// A flag that takes a value was the last argument of its section.
    #[error("ROS argument `{flag}` needs a value")]
    MissingValue { flag: String },
    /// A flag inside a `--ros-args` section that rcl does not know.
    #[error("unknown ROS argument `{argument}`")]
    UnknownArgument { argument: String },
    /// A remap rule that is not `[node:]from:=to`.
    #[error("remap rule `{rule}` is malformed: {reason}")]
    BadRemap { rule: String, reason: String },
    /// A parameter rule that is not `[node:]name:=value`, or whose value does not parse.
    #[error("parameter rule `{rule}` is malformed: {reason}")]
    BadParam { rule: String, reason: String },
    /// A log level that is not one of unset/debug/info/warn/error/fatal.
    #[error("log level `{value}` is not one of unset, debug, info, warn, error, fatal")]
    BadLogLevel { value: String },
    /// A node name that fails rmw's node name rules.
    #[error("node name `{name}` is invalid: {reason}")]
    BadNodeName { name: String, reason: String },
    /// A namespace that fails rmw's namespace rules.
    #[error("namespace `{namespace}` is invalid: {reason}")]
    BadNamespace { namespace: String, reason: String },
    /// An enclave name that fails rcl's enclave name rules (those of a namespace).
    #[error("enclave name `{name}` is invalid: {reason}")]
    BadEnclave { name: String, reason: String },
    /// A topic name that fails rcl's topic name rules.
    #[error("topic name `{name}` is invalid: {reason}")]
    BadTopicName { name: String, reason: String },
}

/// Severity levels of rcutils logging, with their numeric values as in `rcl_interfaces/msg/Log`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum LogLevel {
    /// Level 0: inherit the default (rcutils `UNSET`).
    Unset = 0,
    /// Level 10.
    Debug = 10,
    /// Level 20 (rcutils' default).
    Info = 20,
    /// Level 30.
    Warn = 30,
    /// Level 40.
    Error = 40,
    /// Level 50.
    Fatal = 50,
}

impl LogLevel {
    /// Parses a level name case-insensitively, as `rcutils_logging_severity_level_from_string`.
    pub fn parse(text: &str) -> Result<Self, RosArgsError> {
        match text.to_ascii_lowercase().as_str() {
            "unset" => Ok(Self::Unset),
            "debug" => Ok(Self::Debug),
            "info" => Ok(Self::Info),
            "warn" | "warning" => Ok(Self::Warn),
            "error" => Ok(Self::Error),
            "fatal" => Ok(Self::Fatal),
            _ => Err(RosArgsError::BadLogLevel {
                value: text.to_string(),
            }),
        }
    }
}

/// What a remap rule applies to: `rostopic://`, `rosservice://`, or both when unprefixed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RemapKind {
    /// No prefix: topics and services.
    TopicOrService,
    /// `rostopic://` prefix.
    Topic,
    /// `rosservice://` prefix.
    Service,
}

/// One `-r` rule.
#[derive(Debug, Clone, PartialEq)]
pub enum RemapRule {
    /// `[node:]__node:=NAME` (also `__name`).
    NodeName {
        node: Option<String>,
        replacement: String,
    },
    /// `[node:]__ns:=/NS`.
    Namespace {
        node: Option<String>,
        replacement: String,
    },
    /// `[node:][rostopic://|rosservice://]from:=to`.
    Name {
        node: Option<String>,
        kind: RemapKind,
        from: String,
        to: String,
    },
}

/// One `-p` rule: `[node:]name:=value`.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamOverride {
    /// Node the rule is restricted to, if it had a `node:` prefix.
    pub node: Option<String>,
    /// Parameter name (dotted for nested names).
    pub name: String,
    /// The value, typed by rcl's YAML rules.
    pub value: ParameterValue,
}

/// The ROS arguments of one process, parsed but not yet applied.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RosArgs {
    /// `-r` rules in command-line order.
    pub remaps: Vec<RemapRule>,
    /// `-p` rules in command-line order (later ones win).
    pub params: Vec<ParamOverride>,
    /// `--params-file` paths in command-line order; parsed by the config layer.
    pub params_files: Vec<PathBuf>,
    /// `--log-level LEVEL`, the default level of all loggers.
    pub log_level: Option<LogLevel>,
    /// `--log-level name:=LEVEL` rules.
    pub logger_levels: Vec<(String, LogLevel)>,
    /// `--enable-rosout-logs` / `--disable-rosout-logs` (last wins).
    pub rosout_logs: Option<bool>,
    /// `--enable-stdout-logs` / `--disable-stdout-logs` (last wins).
    pub stdout_logs: Option<bool>,
    /// `-e` / `--enclave` value: the SROS2 enclave (an absolute path, e.g. `/gearbox/sim`)
    /// whose keys the node uses when `ROS_SECURITY_ENABLE=true` (see `ros::security`).
    pub enclave: Option<String>,
    /// Notes about accepted but unsupported arguments, for the caller to log.
    pub warnings: Vec<String>,
}

/// Result of [`RosArgs::parse`]: the ROS arguments and the rest, in order, for clap.
#[derive(Debug, Clone, PartialEq)]
pub struct ParsedArgs {
    /// The ROS arguments.
    pub ros: RosArgs,
    /// Every argument outside the `--ros-args` sections (including `argv[0]` if given).
    pub remaining: Vec<String>,
}

const ROS_ARGS_FLAG: &str = "--ros-args";
const ROS_ARGS_END: &str = "--";

impl RosArgs {
    /// Splits `args` into ROS arguments and the others (rcl_parse_arguments).
    pub fn parse<I, S>(args: I) -> Result<ParsedArgs, RosArgsError>
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        let mut ros = RosArgs::default();
        let mut remaining = Vec::new();
        let mut in_ros_section = false;
        let mut iter = args.into_iter().map(Into::into);
        while let Some(arg) = iter.next() {
            if !in_ros_section {
                if arg == ROS_ARGS_FLAG {
                    in_ros_section = true;
                } else {
                    remaining.push(arg);
                }
                continue;
            }
            let mut value_of = |flag: &str| {
                iter.next().ok_or_else(|| RosArgsError::MissingValue {
                    flag: flag.to_string(),
                })
            };
            match arg.as_str() {
                ROS_ARGS_END => in_ros_section = false,
                // A repeated --ros-args inside a section just continues it, as in rcl.
                ROS_ARGS_FLAG => {}
                "-r" | "--remap" => {
                    let rule = value_of(&arg)?;
                    ros.remaps.push(parse_remap(&rule)?);
                }
                "-p" | "--param" => {
                    let rule = value_of(&arg)?;
                    ros.params.push(parse_param_rule(&rule)?);
                }
                "--params-file" => ros.params_files.push(PathBuf::from(value_of(&arg)?)),
                "--log-level" => {
                    let rule = value_of(&arg)?;
                    match rule.split_once(":=") {
                        Some((logger, level)) => {
                            if logger.is_empty() {
                                return Err(RosArgsError::BadLogLevel { value: rule });
                            }
                            ros.logger_levels
                                .push((logger.to_string(), LogLevel::parse(level)?));
                        }
                        None => ros.log_level = Some(LogLevel::parse(&rule)?),
                    }
                }
                "-e" | "--enclave" => {
                    let enclave = value_of(&arg)?;
                    validate_enclave_name(&enclave)?;
                    ros.enclave = Some(enclave);
                }
                "--log-config-file" | "--log-file-name" => {
                    let value = value_of(&arg)?;
                    ros.warnings
                        .push(format!("{arg} {value}: not supported, ignored"));
                }
                "--enable-rosout-logs" => ros.rosout_logs = Some(true),
                "--disable-rosout-logs" => ros.rosout_logs = Some(false),
                "--enable-stdout-logs" => ros.stdout_logs = Some(true),
                "--disable-stdout-logs" => ros.stdout_logs = Some(false),
                "--enable-external-lib-logs" | "--disable-external-lib-logs" => {
                    ros.warnings.push(format!("{arg}: not supported, ignored"))
                }
                _ => return Err(RosArgsError::UnknownArgument { argument: arg }),
            }
        }
        Ok(ParsedArgs { ros, remaining })
    }

    /// The node name after `__node` remaps (first matching rule wins, as in rcl).
    pub fn node_name(&self, default_name: &str) -> Result<String, RosArgsError> {
        let name = self
            .remaps
            .iter()
            .find_map(|rule| match rule {
                RemapRule::NodeName { node, replacement } if applies(node, default_name) => {
                    Some(replacement.clone())
                }
                _ => None,
            })
            .unwrap_or_else(|| default_name.to_string());
        validate_node_name(&name)?;
        Ok(name)
    }

    /// The namespace after `__ns` remaps; rules are matched against the original node name.
    pub fn namespace(
        &self,
        default_node_name: &str,
        default_namespace: &str,
    ) -> Result<String, RosArgsError> {
        let namespace = self
            .remaps
            .iter()
            .find_map(|rule| match rule {
                RemapRule::Namespace { node, replacement } if applies(node, default_node_name) => {
                    Some(replacement.clone())
                }
                _ => None,
            })
            .unwrap_or_else(|| default_namespace.to_string());
        validate_namespace(&namespace)?;
        Ok(namespace)
    }

    /// Resolves a topic name for a node: expand, validate, then apply the first matching remap.
    pub fn resolve_topic_name(
        &self,
        name: &str,
        node_name: &str,
        namespace: &str,
    ) -> Result<String, RosArgsError> {
        self.resolve(name, node_name, namespace, RemapKind::Topic)
    }

    /// Resolves a service name like [`Self::resolve_topic_name`], with service remaps.
    pub fn resolve_service_name(
        &self,
        name: &str,
        node_name: &str,
        namespace: &str,
    ) -> Result<String, RosArgsError> {
        self.resolve(name, node_name, namespace, RemapKind::Service)
    }

    fn resolve(
        &self,
        name: &str,
        node_name: &str,
        namespace: &str,
        wanted: RemapKind,
    ) -> Result<String, RosArgsError> {
        let expanded = expand_topic_name(name, node_name, namespace)?;
        for rule in &self.remaps {
            let RemapRule::Name {
                node,
                kind,
                from,
                to,
            } = rule
            else {
                continue;
            };
            if !applies(node, node_name) || !(*kind == RemapKind::TopicOrService || *kind == wanted)
            {
                continue;
            }
            if expand_topic_name(from, node_name, namespace)? == expanded {
                return expand_topic_name(to, node_name, namespace);
            }
        }
        Ok(expanded)
    }

    /// The `-p` values that apply to the node `node_name`, in order (later entries win).
    pub fn params_for_node<'a>(
        &'a self,
        node_name: &'a str,
    ) -> impl Iterator<Item = &'a ParamOverride> + 'a {
        self.params
            .iter()
            .filter(move |p| applies(&p.node, node_name))
    }

    /// The effective log level of logger `logger_name`: its own rule, else the default, else info.
    pub fn effective_log_level(&self, logger_name: &str) -> LogLevel {
        let own = self
            .logger_levels
            .iter()
            .rev()
            .find(|(name, _)| name == logger_name)
            .map(|(_, level)| *level);
        match own.or(self.log_level) {
            Some(LogLevel::Unset) | None => LogLevel::Info,
            Some(level) => level,
        }
    }
}

fn applies(rule_node: &Option<String>, node_name: &str) -> bool {
    rule_node.as_deref().is_none_or(|n| n == node_name)
}

/// Splits an optional `node:` prefix off the left side of a rule; `://` is not a prefix colon.
fn split_node_prefix(lhs: &str) -> (Option<String>, &str) {
    match lhs.find(':') {
        Some(idx) if !lhs[idx..].starts_with("://") => {
            (Some(lhs[..idx].to_string()), &lhs[idx + 1..])
        }
        _ => (None, lhs),
    }
}

fn parse_remap(rule: &str) -> Result<RemapRule, RosArgsError> {
    let bad = |reason: &str| RosArgsError::BadRemap {
        rule: rule.to_string(),
        reason: reason.to_string(),
    };
    let (lhs, rhs) = rule
        .split_once(":=")
        .ok_or_else(|| bad("expected `from:=to`"))?;
    let (node, from) = split_node_prefix(lhs);
    if let Some(node) = &node {
        validate_node_name(node).map_err(|e| bad(&e.to_string()))?;
    }
    if rhs.is_empty() {
        return Err(bad("empty replacement"));
    }
    match from {
        "__node" | "__name" => {
            validate_node_name(rhs).map_err(|e| bad(&e.to_string()))?;
            Ok(RemapRule::NodeName {
                node,
                replacement: rhs.to_string(),
            })
        }
        "__ns" => {
            validate_namespace(rhs).map_err(|e| bad(&e.to_string()))?;
            Ok(RemapRule::Namespace {
                node,
                replacement: rhs.to_string(),
            })
        }
        _ => {
            let (kind, from) = if let Some(rest) = from.strip_prefix("rostopic://") {
                (RemapKind::Topic, rest)
            } else if let Some(rest) = from.strip_prefix("rosservice://") {
                (RemapKind::Service, rest)
            } else {
                (RemapKind::TopicOrService, from)
            };
            validate_topic_name(from).map_err(|e| bad(&e.to_string()))?;
            validate_topic_name(rhs).map_err(|e| bad(&e.to_string()))?;
            Ok(RemapRule::Name {
                node,
                kind,
                from: from.to_string(),
                to: rhs.to_string(),
            })
        }
    }
}

fn parse_param_rule(rule: &str) -> Result<ParamOverride, RosArgsError> {
    let bad = |reason: String| RosArgsError::BadParam {
        rule: rule.to_string(),
        reason,
    };
    let (lhs, value_text) = rule
        .split_once(":=")
        .ok_or_else(|| bad("expected `name:=value`".to_string()))?;
    let (node, name) = split_node_prefix(lhs);
    if let Some(node) = &node {
        validate_node_name(node).map_err(|e| bad(e.to_string()))?;
    }
    validate_param_name(name).map_err(bad)?;
    let value = parse_param_value(value_text).map_err(bad)?;
    Ok(ParamOverride {
        node,
        name: name.to_string(),
        value,
    })
}

/// Parameter names are dot-separated tokens `[A-Za-z_][A-Za-z0-9_]*` (rcl's lexer tokens).
fn validate_param_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("empty parameter name".to_string());
    }
    for token in name.split('.') {
        if !is_token(token) {
            return Err(format!(
                "parameter name `{name}` must be dot-separated tokens of [A-Za-z0-9_] not starting with a digit"
            ));
        }
    }
    Ok(())
}

fn is_token(token: &str) -> bool {
    let mut chars = token.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Parses a `-p` value: one YAML scalar or a flow sequence of scalars of one type, typed by rcl's
/// rules (see [`yaml_scalar_to_parameter_value`]).
pub fn parse_param_value(text: &str) -> Result<ParameterValue, String> {
    let mut parser = Parser::new_from_str(text);
    let mut scalars: Vec<ParameterValue> = Vec::new();
    let mut in_sequence = false;
    let mut saw_sequence = false;
    loop {
        let (event, _) = parser
            .next_token()
            .map_err(|e| format!("not valid YAML: {e}"))?;
        match event {
            Event::StreamStart | Event::DocumentStart | Event::DocumentEnd | Event::Nothing => {}
            Event::StreamEnd => break,
            Event::Scalar(value, style, _, tag) => {
                if !in_sequence && (saw_sequence || !scalars.is_empty()) {
                    return Err("more than one value".to_string());
                }
                if style == TScalarStyle::Plain && value.is_empty() && tag.is_none() {
                    // rcl: "No value" for an empty unquoted scalar.
                    return Err("no value".to_string());
                }
                scalars.push(yaml_scalar_to_parameter_value(&value, style, tag.as_ref()));
            }
            Event::SequenceStart(..) => {
                if in_sequence {
                    return Err("nested sequences are not parameter values".to_string());
                }
                if saw_sequence || !scalars.is_empty() {
                    return Err("more than one value".to_string());
                }
                in_sequence = true;
                saw_sequence = true;
            }
            Event::SequenceEnd => in_sequence = false,
            Event::MappingStart(..) | Event::MappingEnd => {
                return Err("maps are not parameter values".to_string());
            }
            Event::Alias(_) => return Err("aliases are not supported".to_string()),
        }
    }
    if !saw_sequence {
        return scalars.pop().ok_or_else(|| "no value".to_string());
    }
    sequence_value(scalars)
}

/// Builds an array value; rcl requires all elements of one type ("Sequence should be of same
/// type"). An empty sequence has no type, so it is rejected.
fn sequence_value(items: Vec<ParameterValue>) -> Result<ParameterValue, String> {
    let first = items
        .first()
        .ok_or_else(|| "empty sequence has no type".to_string())?;
    let same_type = |v: &ParameterValue| std::mem::discriminant(v) == std::mem::discriminant(first);
    if !items.iter().all(same_type) {
        return Err("sequence elements must all be of one type".to_string());
    }
    Ok(match first {
        ParameterValue::Boolean(_) => ParameterValue::BooleanArray(
            items
                .into_iter()
                .filter_map(|v| match v {
                    ParameterValue::Boolean(b) => Some(b),
                    _ => None,
                })
                .collect(),
        ),
        ParameterValue::Integer(_) => ParameterValue::IntegerArray(
            items
                .into_iter()
                .filter_map(|v| match v {
                    ParameterValue::Integer(i) => Some(i),
                    _ => None,
                })
                .collect(),
        ),
        ParameterValue::Double(_) => ParameterValue::DoubleArray(
            items
                .into_iter()
                .filter_map(|v| match v {
                    ParameterValue::Double(d) => Some(d),
                    _ => None,
                })
                .collect(),
        ),
        _ => ParameterValue::StringArray(
            items
                .into_iter()
                .filter_map(|v| match v {
                    ParameterValue::String(s) => Some(s),
                    _ => None,
                })
                .collect(),
        ),
    })
}

/// [`gearbox_sim_core::config::value::rcl_scalar`] (rcl's `get_value` rules) as a ros2-client value: one
/// typing path for `-p` arguments and params files.
pub fn yaml_scalar_to_parameter_value(
    value: &str,
    style: TScalarStyle,
    tag: Option<&Tag>,
) -> ParameterValue {
    match rcl_scalar(value, style, tag) {
        ParamValue::Bool(b) => ParameterValue::Boolean(b),
        ParamValue::Integer(i) => ParameterValue::Integer(i),
        ParamValue::Double(d) => ParameterValue::Double(d),
        _ => ParameterValue::String(value.to_string()),
    }
}

/// Node names (`rmw_validate_node_name`; the rule is [`ros_names::validate_node_name`]).
pub fn validate_node_name(name: &str) -> Result<(), RosArgsError> {
    ros_names::validate_node_name(name).map_err(|e| RosArgsError::BadNodeName {
        name: name.to_string(),
        reason: e.reason.to_string(),
    })
}

/// Namespaces (`rmw_validate_namespace`; the rule is [`ros_names::validate_namespace`]).
pub fn validate_namespace(namespace: &str) -> Result<(), RosArgsError> {
    ros_names::validate_namespace(namespace).map_err(|e| RosArgsError::BadNamespace {
        namespace: namespace.to_string(),
        reason: e.reason.to_string(),
    })
}

/// Enclave names (`rcl_validate_enclave_name`: the rules of an absolute namespace).
pub fn validate_enclave_name(name: &str) -> Result<(), RosArgsError> {
    ros_names::validate_namespace(name).map_err(|e| RosArgsError::BadEnclave {
        name: name.to_string(),
        reason: e.reason.to_string(),
    })
}

/// Topic names before expansion (`rcl_validate_topic_name`; the rule is
/// [`ros_names::validate_topic_name`]).
pub fn validate_topic_name(name: &str) -> Result<(), RosArgsError> {
    ros_names::validate_topic_name(name).map_err(|e| RosArgsError::BadTopicName {
        name: name.to_string(),
        reason: e.reason.to_string(),
    })
}

/// Expands a topic name to its fully qualified form (`rcl_expand_topic_name`):
/// `~` becomes `<namespace>/<node>`, `{node}`/`{ns}`/`{namespace}` are substituted, and a
/// relative name goes under the namespace. The result is validated as an absolute name.
pub fn expand_topic_name(
    name: &str,
    node_name: &str,
    namespace: &str,
) -> Result<String, RosArgsError> {
    validate_topic_name(name)?;
    validate_node_name(node_name)?;
    validate_namespace(namespace)?;
    let ns_prefix = if namespace == "/" { "" } else { namespace };
    let private = format!("{ns_prefix}/{node_name}");
    let mut expanded = if let Some(rest) = name.strip_prefix('~') {
        format!("{private}{rest}")
    } else {
        name.to_string()
    };
    for (key, replacement) in [
        ("{node}", node_name),
        ("{ns}", namespace),
        ("{namespace}", namespace),
    ] {
        expanded = expanded.replace(key, replacement);
    }
    if expanded.contains('{') {
        return Err(RosArgsError::BadTopicName {
            name: name.to_string(),
            reason: "unknown substitution".to_string(),
        });
    }
    if !expanded.starts_with('/') {
        expanded = format!("{ns_prefix}/{expanded}");
    }
    // A `{ns}` of "/" at the start can produce "//"; collapse like rcl's result would be.
    while expanded.contains("//") {
        expanded = expanded.replace("//", "/");
    }
    validate_topic_name(&expanded)?;
    Ok(expanded)
}

#[cfg(test)]
mod tests {
    //! Expected behaviour is rcl's (ros2/rcl, `rcl/src/rcl/arguments.c`, `remap.c`,
    //! `expand_topic_name.c`, `rcl_yaml_param_parser/src/parse.c`) and the ROS 2 design article
    //! "Topic and Service name mapping to DDS" / "Remapping Names".
    use super::*;

    fn parse(args: &[&str]) -> ParsedArgs {
        RosArgs::parse(args.iter().copied()).expect("parses")
    }

    #[test]
    fn non_ros_arguments_are_left_in_order_and_the_closing_dashes_consumed() {
        // rcl: `--` ends the ROS section and is not returned as an unparsed argument.
        let parsed = parse(&[
            "prog",
            "--rate",
            "5",
            "--ros-args",
            "-r",
            "__node:=x",
            "--",
            "--verbose",
        ]);
        assert_eq!(parsed.remaining, vec!["prog", "--rate", "5", "--verbose"]);
        assert_eq!(parsed.ros.node_name("orig").unwrap(), "x");
    }

    #[test]
    fn several_sections_accumulate_and_an_unclosed_section_runs_to_the_end() {
        let parsed = parse(&[
            "prog",
            "--ros-args",
            "-p",
            "a:=1",
            "--",
            "middle",
            "--ros-args",
            "--param",
            "b:=2.5",
        ]);
        assert_eq!(parsed.remaining, vec!["prog", "middle"]);
        assert_eq!(parsed.ros.params.len(), 2);
        assert_eq!(parsed.ros.params[1].value, ParameterValue::Double(2.5));
    }

    #[test]
    fn dashes_outside_a_section_are_left_for_clap() {
        let parsed = parse(&["prog", "--", "x"]);
        assert_eq!(parsed.remaining, vec!["prog", "--", "x"]);
    }

    #[test]
    fn unknown_flag_in_section_is_an_error_naming_it() {
        // rclcpp throws UnknownROSArgsError for unparsed ROS arguments.
        let err = RosArgs::parse(["prog", "--ros-args", "--bogus"]).unwrap_err();
        assert_eq!(
            err,
            RosArgsError::UnknownArgument {
                argument: "--bogus".into()
            }
        );
        assert!(err.to_string().contains("--bogus"));
    }

    #[test]
    fn trailing_flag_without_value_is_an_error() {
        // rcl: "Couldn't parse trailing -r flag. No remap rule found."
        for flag in [
            "-r",
            "--remap",
            "-p",
            "--param",
            "--params-file",
            "--log-level",
            "-e",
        ] {
            let err = RosArgs::parse(["--ros-args", flag]).unwrap_err();
            assert_eq!(err, RosArgsError::MissingValue { flag: flag.into() });
        }
    }

    #[test]
    fn params_file_and_enclave_are_recorded() {
        let parsed = parse(&[
            "--ros-args",
            "--params-file",
            "/tmp/a.yaml",
            "--params-file",
            "b.yaml",
            "-e",
            "/enc",
        ]);
        assert_eq!(
            parsed.ros.params_files,
            vec![PathBuf::from("/tmp/a.yaml"), PathBuf::from("b.yaml")]
        );
        assert_eq!(parsed.ros.enclave.as_deref(), Some("/enc"));
        assert!(parsed.ros.warnings.is_empty(), "{:?}", parsed.ros.warnings);
    }

    #[test]
    fn enclave_names_follow_rcl_validate_enclave_name() {
        // rcl_validate_enclave_name: an absolute namespace ("/" is the root enclave).
        for good in ["/", "/gearbox", "/gearbox/sim_1"] {
            let parsed = parse(&["--ros-args", "--enclave", good]);
            assert_eq!(parsed.ros.enclave.as_deref(), Some(good));
        }
        for bad in ["relative", "/trailing/", "/two//slashes", "/bad-char", ""] {
            let err = RosArgs::parse(["--ros-args", "--enclave", bad]).unwrap_err();
            assert!(
                matches!(err, RosArgsError::BadEnclave { ref name, .. } if name == bad),
                "{bad}: {err:?}"
            );
            assert!(err.to_string().contains("enclave"), "{err}");
        }
    }

    #[test]
    fn log_levels_default_and_per_logger_case_insensitive() {
        // rcutils_logging_severity_level_from_string is case-insensitive.
        let parsed = parse(&[
            "--ros-args",
            "--log-level",
            "WARN",
            "--log-level",
            "ns.node:=debug",
        ]);
        assert_eq!(parsed.ros.log_level, Some(LogLevel::Warn));
        assert_eq!(parsed.ros.effective_log_level("ns.node"), LogLevel::Debug);
        assert_eq!(parsed.ros.effective_log_level("other"), LogLevel::Warn);
        assert_eq!(RosArgs::default().effective_log_level("x"), LogLevel::Info);
        assert!(matches!(
            RosArgs::parse(["--ros-args", "--log-level", "loud"]),
            Err(RosArgsError::BadLogLevel { value }) if value == "loud"
        ));
    }

    #[test]
    fn rosout_and_stdout_toggles_last_wins() {
        let parsed = parse(&[
            "--ros-args",
            "--disable-rosout-logs",
            "--enable-rosout-logs",
            "--disable-stdout-logs",
        ]);
        assert_eq!(parsed.ros.rosout_logs, Some(true));
        assert_eq!(parsed.ros.stdout_logs, Some(false));
    }

    #[test]
    fn node_and_namespace_remaps_with_node_prefix() {
        // rcl remap.c: a `node:` prefixed rule applies only to that (original) node name.
        let parsed = parse(&[
            "--ros-args",
            "-r",
            "other:__node:=nope",
            "-r",
            "talker:__node:=renamed",
            "-r",
            "__node:=fallback",
            "-r",
            "__ns:=/gearbox/left",
        ]);
        assert_eq!(parsed.ros.node_name("talker").unwrap(), "renamed");
        assert_eq!(parsed.ros.node_name("listener").unwrap(), "fallback");
        assert_eq!(
            parsed.ros.namespace("talker", "/").unwrap(),
            "/gearbox/left"
        );
        assert_eq!(RosArgs::default().namespace("n", "/x").unwrap(), "/x");
    }

    #[test]
    fn invalid_node_name_and_relative_namespace_are_rejected() {
        // rmw_validate_node_name: no leading digit, only [A-Za-z0-9_];
        // rcl: __ns replacement must be a fully qualified namespace.
        for rule in [
            "__node:=1abc",
            "__node:=a-b",
            "__ns:=relative",
            "__ns:=/a/",
            "__ns:=/a//b",
        ] {
            let err = RosArgs::parse(["--ros-args", "-r", rule]).unwrap_err();
            assert!(
                matches!(&err, RosArgsError::BadRemap { rule: r, .. } if r == rule),
                "{rule}: {err}"
            );
        }
        assert!(validate_namespace("/").is_ok());
        assert!(validate_namespace("/a/b_c").is_ok());
        assert!(validate_namespace("/a/9b").is_err());
        assert!(validate_node_name("_ok9").is_ok());
        assert!(validate_node_name("").is_err());
        assert!(validate_node_name(&"a".repeat(256)).is_err());
    }

    #[test]
    fn remap_rule_needs_separator() {
        let err = RosArgs::parse(["--ros-args", "-r", "foo=bar"]).unwrap_err();
        assert!(matches!(err, RosArgsError::BadRemap { .. }));
        assert!(err.to_string().contains("foo=bar"));
    }

    #[test]
    fn topic_expansion_follows_rcl_expand_topic_name() {
        // Examples from the design article "Topic and Service name mapping to DDS":
        // node `my_node` in `/my_ns`: `ping` -> `/my_ns/ping`, `~/ping` -> `/my_ns/my_node/ping`,
        // `/ping` -> `/ping`, `{node}/ping` -> `/my_ns/my_node/ping`.
        let e = |n: &str| expand_topic_name(n, "my_node", "/my_ns").unwrap();
        assert_eq!(e("ping"), "/my_ns/ping");
        assert_eq!(e("/ping"), "/ping");
        assert_eq!(e("~"), "/my_ns/my_node");
        assert_eq!(e("~/ping"), "/my_ns/my_node/ping");
        assert_eq!(e("{node}/ping"), "/my_ns/my_node/ping");
        assert_eq!(e("{ns}/ping"), "/my_ns/ping");
        assert_eq!(e("imu/data_raw"), "/my_ns/imu/data_raw");
        assert_eq!(expand_topic_name("ping", "n", "/").unwrap(), "/ping");
        assert_eq!(expand_topic_name("~/ping", "n", "/").unwrap(), "/n/ping");
    }

    #[test]
    fn invalid_topic_names_are_rejected() {
        // rcl_validate_topic_name: trailing slash, leading digit token, misplaced tilde,
        // tilde not followed by slash, unbalanced braces, bad characters.
        for bad in [
            "", "a/", "9a", "a/9b", "a~", "~a", "{a", "a}", "a b", "a//b", "a-b",
        ] {
            assert!(
                validate_topic_name(bad).is_err(),
                "{bad:?} should be invalid"
            );
        }
        for good in ["a", "/a/b", "~", "~/a", "{node}/a", "_a/b_2"] {
            assert!(
                validate_topic_name(good).is_ok(),
                "{good:?} should be valid"
            );
        }
    }

    #[test]
    fn topic_remaps_match_after_expansion_first_rule_wins() {
        // rcl remap.c: both the name and the rule's `from` are expanded with the node's
        // name and namespace before comparison; the first matching rule wins.
        let parsed = parse(&[
            "--ros-args",
            "-r",
            "other:counter:=wrong",
            "-r",
            "/ns/counter:=moved",
            "-r",
            "counter:=second",
            "-r",
            "~/private:=/abs/private",
            "-r",
            "rosservice://reset:=svc_reset",
        ]);
        let r = |n: &str| parsed.ros.resolve_topic_name(n, "node", "/ns").unwrap();
        assert_eq!(r("counter"), "/ns/moved");
        assert_eq!(r("/ns/counter"), "/ns/moved");
        assert_eq!(r("~/private"), "/abs/private");
        assert_eq!(r("untouched"), "/ns/untouched");
        // In namespace /x the absolute rule does not match; the relative one does.
        assert_eq!(
            parsed
                .ros
                .resolve_topic_name("counter", "node", "/x")
                .unwrap(),
            "/x/second"
        );
        // A node-specific rule applies to its node only.
        assert_eq!(
            parsed
                .ros
                .resolve_topic_name("counter", "other", "/")
                .unwrap(),
            "/wrong"
        );
        // The rosservice:// rule applies to services only.
        assert_eq!(
            parsed.ros.resolve_service_name("reset", "n", "/q").unwrap(),
            "/q/svc_reset"
        );
        assert_eq!(
            parsed.ros.resolve_topic_name("reset", "n", "/q").unwrap(),
            "/q/reset"
        );
    }

    #[test]
    fn param_values_are_typed_like_rcl() {
        // rcl_yaml_param_parser get_value(): bool words, strtoll base 0, strtod, quoted strings.
        let v = |s: &str| parse_param_value(s).unwrap();
        assert_eq!(v("true"), ParameterValue::Boolean(true));
        assert_eq!(v("Off"), ParameterValue::Boolean(false));
        assert_eq!(v("yes"), ParameterValue::Boolean(true));
        assert_eq!(v("1"), ParameterValue::Integer(1));
        assert_eq!(v("-42"), ParameterValue::Integer(-42));
        assert_eq!(v("0x1F"), ParameterValue::Integer(31));
        assert_eq!(v("017"), ParameterValue::Integer(15));
        assert_eq!(v("-9223372036854775808"), ParameterValue::Integer(i64::MIN));
        // strtoll overflow sets ERANGE, so rcl falls through to strtod.
        assert_eq!(
            v("9223372036854775808"),
            ParameterValue::Double(2f64.powi(63))
        );
        assert_eq!(v("1.0"), ParameterValue::Double(1.0));
        assert_eq!(v("1e-3"), ParameterValue::Double(1e-3));
        assert_eq!(v("-.inf"), ParameterValue::Double(f64::NEG_INFINITY));
        assert!(matches!(v(".nan"), ParameterValue::Double(d) if d.is_nan()));
        assert_eq!(v("'1'"), ParameterValue::String("1".into()));
        assert_eq!(v("\"true\""), ParameterValue::String("true".into()));
        assert_eq!(v("!!str 5"), ParameterValue::String("5".into()));
        assert_eq!(v("hello"), ParameterValue::String("hello".into()));
        assert_eq!(v("imu_link"), ParameterValue::String("imu_link".into()));
    }

    #[test]
    fn param_sequences_must_have_one_type() {
        let v = |s: &str| parse_param_value(s);
        assert_eq!(
            v("[1, 2, 3]").unwrap(),
            ParameterValue::IntegerArray(vec![1, 2, 3])
        );
        assert_eq!(
            v("[1.5, 2.0]").unwrap(),
            ParameterValue::DoubleArray(vec![1.5, 2.0])
        );
        assert_eq!(
            v("[true, off]").unwrap(),
            ParameterValue::BooleanArray(vec![true, false])
        );
        assert_eq!(
            v("[a, 'b']").unwrap(),
            ParameterValue::StringArray(vec!["a".into(), "b".into()])
        );
        // rcl: "Sequence should be of same type".
        assert!(v("[1, 2.0]").is_err());
        assert!(v("[[1]]").is_err());
        assert!(v("{a: 1}").is_err());
        assert!(v("").is_err());
    }

    #[test]
    fn param_rules_with_node_prefix_and_errors() {
        let parsed = parse(&[
            "--ros-args",
            "-p",
            "gear.teeth_driver:=30",
            "-p",
            "other:rate_hz:=5.0",
            "-p",
            "frame_id:=imu_link",
        ]);
        let names: Vec<&str> = parsed
            .ros
            .params_for_node("sim")
            .map(|p| p.name.as_str())
            .collect();
        assert_eq!(names, vec!["gear.teeth_driver", "frame_id"]);
        assert_eq!(parsed.ros.params_for_node("other").count(), 3);
        for rule in ["novalue", "bad name:=1", "a..b:=1", "x:=[1, 2.5]"] {
            let err = RosArgs::parse(["--ros-args", "-p", rule]).unwrap_err();
            assert!(
                matches!(&err, RosArgsError::BadParam { rule: r, .. } if r == rule),
                "{rule}: {err}"
            );
        }
    }
}
