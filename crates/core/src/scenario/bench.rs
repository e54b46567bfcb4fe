//! The test bench's scenario file (`gearbox_sim scenario run FILE`): a timeline of the gear's
//! condition and operating point, the watched outputs of the node under test and how to read
//! them, and the pass criteria ([docs/scenarios.md](../../../docs/scenarios.md)).
//!
//! Pure: [`BenchScenario::parse`] takes the file's text (the edge reads the file), and
//! [`Timeline::schedule`] builds the engine's [`InputSchedule`] the way [`super::Scenario`]
//! does for the node's parameters and `simulate`'s flags. Every error names the key at fault
//! (`timeline.crack_depth_m[2].at_s`).
//!
//! ```yaml
//! name: sudden_crack
//! duration_s: 120
//! realtime_factor: 4
//! params: {sensor.driven.enabled: false}
//! timeline:
//!   crack_depth_m:
//!     - {at_s: 0, value: 0.0}
//!     - {at_s: 60, value: 0.0015, change: step}
//! watch:
//!   - {topic: /diagnostics, type: diagnostics, status: "gear_monitor: gear mesh"}
//! criteria:
//!   stale_timeout_s: 5
//!   severities:
//!     - {depth_m: 0.001, level: warn, max_delay_s: 10}
//! ```

use yaml_rust2::{Yaml, YamlLoader};

use super::{CRACK_DEPTH_M, DRIVER_SPEED_RPM, LOAD_TORQUE_NM, MAX_RUN_DURATION_S};
use crate::config::{GearboxConfig, ParamValue, ValueSource};
use crate::physics::{InputSchedule, Profile};

/// A bad scenario file: the key at fault (dotted, with list indices) and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("scenario key `{key}`: {reason}")]
pub struct ScenarioFileError {
    /// The key, e.g. `timeline.crack_depth_m[2].at_s` (`""` for the whole file).
    pub key: String,
    /// What is wrong with it.
    pub reason: String,
}

fn bad(key: impl Into<String>, reason: impl Into<String>) -> ScenarioFileError {
    ScenarioFileError {
        key: key.into(),
        reason: reason.into(),
    }
}

/// How a timeline point's value is reached from the previous point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Change {
    /// Linearly from the previous point's time and value (default).
    #[default]
    Linear,
    /// The previous value holds until `at_s`, then the value jumps.
    Step,
}

/// One point of an input's timeline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimelinePoint {
    /// Time of the point, s of simulated time (default: required).
    pub at_s: f64,
    /// Value from then on, in the input's unit (default: required).
    pub value: f64,
    /// How the value is reached (default: linear).
    pub change: Change,
}

/// The timeline of a run: each input as points in time; an input without points keeps its
/// configured value. Before its first point an input holds the first value, after its last
/// point the last value.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Timeline {
    /// Depth of the crack, m (default: the configured `crack_depth_m` throughout).
    pub crack_depth_m: Vec<TimelinePoint>,
    /// Load torque on the driven gear, N m (default: the configured `load_torque_nm`).
    pub load_torque_nm: Vec<TimelinePoint>,
    /// Driver speed, rpm (default: the configured `driver_speed_rpm`).
    pub driver_speed_rpm: Vec<TimelinePoint>,
    /// Factor on every fitted sensor's configured noise density, applied at the node's chunk
    /// boundaries (a quarter batch, 2.5 ms at the defaults) (default: 1 throughout).
    pub noise_scale: Vec<TimelinePoint>,
}

/// Largest noise factor a timeline may set.
pub const MAX_NOISE_SCALE: f64 = 1000.0;

impl Timeline {
    /// The inputs with their keys and the accepted range.
    fn inputs(&self) -> [(&'static str, &[TimelinePoint], f64, f64); 4] {
        [
            (
                "crack_depth_m",
                &self.crack_depth_m,
                CRACK_DEPTH_M.min,
                CRACK_DEPTH_M.max,
            ),
            (
                "load_torque_nm",
                &self.load_torque_nm,
                LOAD_TORQUE_NM.min,
                LOAD_TORQUE_NM.max,
            ),
            (
                "driver_speed_rpm",
                &self.driver_speed_rpm,
                DRIVER_SPEED_RPM.min,
                DRIVER_SPEED_RPM.max,
            ),
            ("noise_scale", &self.noise_scale, 0.0, MAX_NOISE_SCALE),
        ]
    }

    /// Checks every point: finite non-negative times that do not decrease, values in range.
    pub fn validate(&self) -> Result<(), ScenarioFileError> {
        for (name, points, min, max) in self.inputs() {
            let mut previous = 0.0;
            for (i, p) in points.iter().enumerate() {
                let key = |field: &str| format!("timeline.{name}[{i}].{field}");
                if !(p.at_s.is_finite() && p.at_s >= 0.0) {
                    return Err(bad(key("at_s"), format!("{} s is not a time >= 0", p.at_s)));
                }
                if p.at_s < previous {
                    return Err(bad(
                        key("at_s"),
                        format!(
                            "{} s comes before the previous point ({previous} s)",
                            p.at_s
                        ),
                    ));
                }
                previous = p.at_s;
                if !(p.value.is_finite() && (min..=max).contains(&p.value)) {
                    return Err(bad(
                        key("value"),
                        format!("{} is outside {min}..{max}", p.value),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The profile of `points`, or a constant `configured` without points.
    fn profile(points: &[TimelinePoint], configured: f64) -> Profile {
        let Some(first) = points.first() else {
            return Profile::constant(configured);
        };
        let mut knots = vec![(first.at_s, first.value)];
        for pair in points.windows(2) {
            let (before, p) = (pair[0], pair[1]);
            if p.change == Change::Step {
                knots.push((p.at_s, before.value));
            }
            knots.push((p.at_s, p.value));
        }
        Profile::from_knots("timeline", knots).expect("validated points make valid knots")
    }

    /// The engine's input schedule on `config`: validated, and the deepest crack checked
    /// against the severed-tooth limit of the configured gear (naming `origin`).
    pub fn schedule(
        &self,
        config: &GearboxConfig,
        origin: &ValueSource,
    ) -> Result<InputSchedule, ScenarioFileError> {
        self.validate()?;
        let crack_depth_m = Self::profile(&self.crack_depth_m, config.crack.depth_m);
        let (_, deepest_m) = crack_depth_m.range();
        let mut deepest = config.clone();
        deepest.crack.depth_m = deepest_m;
        deepest
            .validate_from(origin)
            .map_err(|e| bad("timeline.crack_depth_m", e.to_string()))?;
        Ok(InputSchedule {
            load_torque_nm: Self::profile(&self.load_torque_nm, config.operating.load_torque_nm),
            crack_depth_m,
            driver_speed_rpm: Self::profile(
                &self.driver_speed_rpm,
                config.operating.driver_speed_rpm,
            ),
        })
    }

    /// The noise factor over time (1 without points).
    pub fn noise_scale_profile(&self) -> Profile {
        Self::profile(&self.noise_scale, 1.0)
    }
}

/// A diagnostic level (REP-107), ordered OK < WARN < ERROR < STALE.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Level {
    /// 0.
    Ok,
    /// 1.
    Warn,
    /// 2.
    Error,
    /// 3: no recent update.
    Stale,
}

impl Level {
    /// From the `byte` of `diagnostic_msgs/DiagnosticStatus` (None past 3).
    pub fn from_byte(level: u8) -> Option<Self> {
        Some(match level {
            0 => Level::Ok,
            1 => Level::Warn,
            2 => Level::Error,
            3 => Level::Stale,
            _ => return None,
        })
    }

    /// The name as written in scenario files and reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Level::Ok => "ok",
            Level::Warn => "warn",
            Level::Error => "error",
            Level::Stale => "stale",
        }
    }

    /// The REP-107 byte.
    pub fn as_byte(self) -> u8 {
        self as u8
    }

    /// Whether this level raises an alarm (WARN or ERROR; STALE is not a verdict).
    pub fn is_alarm(self) -> bool {
        matches!(self, Level::Warn | Level::Error)
    }

    fn parse(key: &str, text: &str) -> Result<Self, ScenarioFileError> {
        match text.to_ascii_lowercase().as_str() {
            "warn" => Ok(Level::Warn),
            "error" => Ok(Level::Error),
            _ => Err(bad(key, format!("`{text}` is not warn or error"))),
        }
    }
}

/// How a watched topic's messages turn into a level.
#[derive(Debug, Clone, PartialEq)]
pub enum WatchKind {
    /// `diagnostic_msgs/msg/DiagnosticArray`: the status named `status`, or the worst status
    /// of each message (the bench's own statuses excluded) when None.
    Diagnostics {
        /// Name of the status to follow (default: None, the worst).
        status: Option<String>,
    },
    /// `std_msgs/msg/Bool`: `true` is `alarm_level`, `false` is OK.
    Bool {
        /// The level of `true` (default: error).
        alarm_level: Level,
    },
    /// `std_msgs/msg/Float64`: WARN from `warn`, ERROR from `error` (values at or above).
    Float64 {
        /// WARN threshold (default: required).
        warn: f64,
        /// ERROR threshold (default: none, never ERROR).
        error: Option<f64>,
    },
    /// `gearbox_sim/msg/GearFaultFeatures`: one indicator field against thresholds.
    Features {
        /// The field, e.g. `fm4` (default: required).
        field: String,
        /// WARN threshold (default: required).
        warn: f64,
        /// ERROR threshold (default: none).
        error: Option<f64>,
    },
}

/// The indicator fields of `gearbox_sim/msg/GearFaultFeatures` a watch may follow.
pub const FEATURE_FIELDS: &[&str] = &[
    "rms_mps2",
    "kurtosis",
    "crest_factor",
    "peak_to_peak_mps2",
    "skewness",
    "sideband_energy_ratio",
    "fm0",
    "fm4",
    "m6a",
    "m8a",
    "na4",
    "nb4",
    "energy_ratio",
    "sideband_level_factor",
    "sideband_index",
    "envelope_tracked_shaft_amplitude_mps2",
];

impl WatchKind {
    /// The ROS type of the topic.
    pub fn type_name(&self) -> &'static str {
        match self {
            WatchKind::Diagnostics { .. } => "diagnostic_msgs/msg/DiagnosticArray",
            WatchKind::Bool { .. } => "std_msgs/msg/Bool",
            WatchKind::Float64 { .. } => "std_msgs/msg/Float64",
            WatchKind::Features { .. } => "gearbox_sim/msg/GearFaultFeatures",
        }
    }

    /// The level of a value against `warn`/`error` thresholds.
    pub fn threshold_level(value: f64, warn: f64, error: Option<f64>) -> Level {
        if error.is_some_and(|e| value >= e) {
            Level::Error
        } else if value >= warn {
            Level::Warn
        } else {
            Level::Ok
        }
    }
}

/// One output of the node under test that the bench records and scores.
#[derive(Debug, Clone, PartialEq)]
pub struct Watch {
    /// Absolute topic name (default: required).
    pub topic: String,
    /// How its messages read as levels (default: diagnostics, the worst status).
    pub kind: WatchKind,
}

impl Watch {
    /// Parses a `--watch` argument: `TOPIC` (a diagnostics topic, worst status) or
    /// `TOPIC=KIND[,key=value...]` with KIND `diagnostics` (key `status`), `bool` (key
    /// `alarm_level`), `float64` (keys `warn`, `error`) or `features` (keys `field`, `warn`,
    /// `error`).
    pub fn parse_arg(text: &str) -> Result<Self, ScenarioFileError> {
        let (topic, rest) = text.split_once('=').unwrap_or((text, ""));
        let mut map = yaml_rust2::yaml::Hash::new();
        map.insert(Yaml::String("topic".into()), Yaml::String(topic.into()));
        let mut parts = rest.split(',').filter(|p| !p.is_empty());
        if let Some(kind) = parts.next() {
            map.insert(Yaml::String("type".into()), Yaml::String(kind.into()));
        }
        for part in parts {
            let (key, value) = part.split_once('=').ok_or_else(|| {
                bad(
                    format!("--watch {text}"),
                    format!("`{part}` is not key=value"),
                )
            })?;
            let value = match value.parse::<f64>() {
                Ok(v) => Yaml::Real(v.to_string()),
                Err(_) => Yaml::String(value.into()),
            };
            map.insert(Yaml::String(key.into()), value);
        }
        Self::from_yaml(&Yaml::Hash(map), "--watch")
    }

    fn from_yaml(node: &Yaml, key: &str) -> Result<Self, ScenarioFileError> {
        let map = Map::new(node, key)?;
        let topic = map.string("topic")?.ok_or_else(|| map.missing("topic"))?;
        crate::config::ros_names::validate_full_topic_name(&topic)
            .map_err(|e| bad(map.key("topic"), format!("`{topic}`: {e}")))?;
        let kind = map.string("type")?.unwrap_or_else(|| "diagnostics".into());
        let kind = match kind.as_str() {
            "diagnostics" | "diagnostic_msgs/msg/DiagnosticArray" => {
                map.allow(&["topic", "type", "status"])?;
                WatchKind::Diagnostics {
                    status: map.string("status")?,
                }
            }
            "bool" | "std_msgs/msg/Bool" => {
                map.allow(&["topic", "type", "alarm_level"])?;
                WatchKind::Bool {
                    alarm_level: match map.string("alarm_level")? {
                        Some(text) => Level::parse(&map.key("alarm_level"), &text)?,
                        None => Level::Error,
                    },
                }
            }
            "float64" | "std_msgs/msg/Float64" => {
                map.allow(&["topic", "type", "warn", "error"])?;
                let (warn, error) = thresholds(&map)?;
                WatchKind::Float64 { warn, error }
            }
            "features" | "gearbox_sim/msg/GearFaultFeatures" => {
                map.allow(&["topic", "type", "field", "warn", "error"])?;
                let field = map.string("field")?.ok_or_else(|| map.missing("field"))?;
                if !FEATURE_FIELDS.contains(&field.as_str()) {
                    return Err(bad(
                        map.key("field"),
                        format!("`{field}` is not one of {}", FEATURE_FIELDS.join(", ")),
                    ));
                }
                let (warn, error) = thresholds(&map)?;
                WatchKind::Features { field, warn, error }
            }
            other => {
                return Err(bad(
                    map.key("type"),
                    format!("`{other}` is not diagnostics, bool, float64 or features"),
                ));
            }
        };
        Ok(Self { topic, kind })
    }
}

fn thresholds(map: &Map<'_>) -> Result<(f64, Option<f64>), ScenarioFileError> {
    let warn = map.number("warn")?.ok_or_else(|| map.missing("warn"))?;
    let error = map.number("error")?;
    if let Some(e) = error
        && e < warn
    {
        return Err(bad(map.key("error"), format!("{e} is below warn ({warn})")));
    }
    Ok((warn, error))
}

/// One severity threshold of the truth's crack depth and what the node must do about it.
#[derive(Debug, Clone, PartialEq)]
pub struct Severity {
    /// Name in reports (default: the depth, e.g. "1.5 mm").
    pub name: String,
    /// Crack depth from which the gear counts as this severe, m (default: required).
    pub depth_m: f64,
    /// Level the node must report from that depth on; a report of this level or above while
    /// the truth is below the depth is a false alarm (default: warn).
    pub level: Level,
    /// Whether a crossing the node never answers with `level` fails the run (default: true).
    pub required: bool,
    /// Longest accepted delay from the crossing to the first report at `level`, s (default:
    /// none, any delay within the run).
    pub max_delay_s: Option<f64>,
    /// Most false alarms accepted per hour of truth below the depth (default: 0).
    pub max_false_alarms_per_hour: f64,
}

/// What must hold for the run to pass.
#[derive(Debug, Clone, PartialEq)]
pub struct PassCriteria {
    /// A watched output silent for longer than this is STALE, s (default: 5.0, the
    /// diagnostic aggregator's timeout).
    pub stale_timeout_s: f64,
    /// Time after t = 0 in which the first message may still be missing, s (default: 5.0).
    pub startup_grace_s: f64,
    /// Silent periods accepted (default: 0).
    pub max_silent_periods: usize,
    /// A level change that is undone within this time is a flap, s (default: 10.0).
    pub flap_window_s: f64,
    /// Flaps accepted per hour of run (default: none, not checked).
    pub max_flaps_per_hour: Option<f64>,
    /// The severity thresholds (default: none).
    pub severities: Vec<Severity>,
}

impl Default for PassCriteria {
    fn default() -> Self {
        Self {
            stale_timeout_s: 5.0,
            startup_grace_s: 5.0,
            max_silent_periods: 0,
            flap_window_s: 10.0,
            max_flaps_per_hour: None,
            severities: Vec::new(),
        }
    }
}

/// A scenario file.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchScenario {
    /// Name in reports (default: required).
    pub name: String,
    /// Free text (default: "").
    pub description: String,
    /// Simulated time of the run after the settling time, s (default: required).
    pub duration_s: f64,
    /// Simulated seconds per wall second; other than 1 the bench publishes `/clock` (default:
    /// 1.0).
    pub realtime_factor: f64,
    /// Params files of the node, relative to the scenario file (default: none).
    pub params_files: Vec<String>,
    /// Node parameters (`gearbox_sim params` names), applied after the files (default: none).
    pub params: Vec<(String, ParamValue)>,
    /// The inputs over time (default: constant inputs).
    pub timeline: Timeline,
    /// The outputs of the node under test (default: none; `--watch` adds them).
    pub watch: Vec<Watch>,
    /// The pass criteria (default: [`PassCriteria::default`]).
    pub criteria: PassCriteria,
}

/// Node parameters a scenario may not set: the timeline, the bench's options and the
/// recording are the bench's.
const BENCH_OWNED_PARAMS: &[&str] = &[
    "crack_growth.",
    "torque_steps.",
    "realtime_factor",
    "record",
    "bag.",
];

impl BenchScenario {
    /// Parses and validates a scenario file's text.
    pub fn parse(text: &str) -> Result<Self, ScenarioFileError> {
        let docs = YamlLoader::load_from_str(text).map_err(|e| bad("", e.to_string()))?;
        let root = docs.first().ok_or_else(|| bad("", "the file is empty"))?;
        let map = Map::new(root, "")?;
        map.allow(&[
            "name",
            "description",
            "duration_s",
            "realtime_factor",
            "params_files",
            "params",
            "timeline",
            "watch",
            "criteria",
        ])?;
        let name = map.string("name")?.ok_or_else(|| map.missing("name"))?;
        let duration_s = map
            .number("duration_s")?
            .ok_or_else(|| map.missing("duration_s"))?;
        if !(duration_s > 0.0 && duration_s <= MAX_RUN_DURATION_S) {
            return Err(bad(
                "duration_s",
                format!("{duration_s} s is outside (0, {MAX_RUN_DURATION_S:e}] s"),
            ));
        }
        let realtime_factor = map.number("realtime_factor")?.unwrap_or(1.0);
        if !(realtime_factor.is_finite() && realtime_factor >= 0.0) {
            return Err(bad(
                "realtime_factor",
                format!("{realtime_factor} is not >= 0 (0 = as fast as possible)"),
            ));
        }
        let params_files = match map.get("params_files") {
            None => Vec::new(),
            Some(node) => list(node, "params_files")?
                .iter()
                .enumerate()
                .map(|(i, item)| {
                    item.as_str()
                        .map(str::to_string)
                        .ok_or_else(|| bad(format!("params_files[{i}]"), "must be a path"))
                })
                .collect::<Result<_, _>>()?,
        };
        let mut params = Vec::new();
        if let Some(node) = map.get("params") {
            flatten_params(node, "", &mut params)?;
        }
        for (name, _) in &params {
            if BENCH_OWNED_PARAMS
                .iter()
                .any(|owned| name == owned.trim_end_matches('.') || name.starts_with(owned))
            {
                return Err(bad(
                    format!("params.{name}"),
                    "set by the bench: use the timeline, realtime_factor or the run's flags",
                ));
            }
        }
        let timeline = match map.get("timeline") {
            None => Timeline::default(),
            Some(node) => parse_timeline(node)?,
        };
        timeline.validate()?;
        let watch = parse_watches(&map)?;
        let criteria = match map.get("criteria") {
            None => PassCriteria::default(),
            Some(node) => parse_criteria(node)?,
        };
        Ok(Self {
            name,
            description: map.string("description")?.unwrap_or_default(),
            duration_s,
            realtime_factor,
            params_files,
            params,
            timeline,
            watch,
            criteria,
        })
    }
}

/// The `watch` list of `map` (empty when absent).
fn parse_watches(map: &Map<'_>) -> Result<Vec<Watch>, ScenarioFileError> {
    match map.get("watch") {
        None => Ok(Vec::new()),
        Some(node) => list(node, "watch")?
            .iter()
            .enumerate()
            .map(|(i, item)| Watch::from_yaml(item, &format!("watch[{i}]")))
            .collect(),
    }
}

fn parse_timeline(node: &Yaml) -> Result<Timeline, ScenarioFileError> {
    let map = Map::new(node, "timeline")?;
    map.allow(&[
        "crack_depth_m",
        "load_torque_nm",
        "driver_speed_rpm",
        "noise_scale",
    ])?;
    let points = |name: &str| -> Result<Vec<TimelinePoint>, ScenarioFileError> {
        let Some(node) = map.get(name) else {
            return Ok(Vec::new());
        };
        let key = format!("timeline.{name}");
        list(node, &key)?
            .iter()
            .enumerate()
            .map(|(i, item)| {
                let point = Map::new(item, &format!("{key}[{i}]"))?;
                point.allow(&["at_s", "value", "change"])?;
                let change = match point.string("change")?.as_deref() {
                    None | Some("linear") => Change::Linear,
                    Some("step") => Change::Step,
                    Some(other) => {
                        return Err(bad(
                            point.key("change"),
                            format!("`{other}` is not linear or step"),
                        ));
                    }
                };
                Ok(TimelinePoint {
                    at_s: point.number("at_s")?.ok_or_else(|| point.missing("at_s"))?,
                    value: point
                        .number("value")?
                        .ok_or_else(|| point.missing("value"))?,
                    change,
                })
            })
            .collect()
    };
    Ok(Timeline {
        crack_depth_m: points("crack_depth_m")?,
        load_torque_nm: points("load_torque_nm")?,
        driver_speed_rpm: points("driver_speed_rpm")?,
        noise_scale: points("noise_scale")?,
    })
}

fn parse_criteria(node: &Yaml) -> Result<PassCriteria, ScenarioFileError> {
    let map = Map::new(node, "criteria")?;
    map.allow(&[
        "stale_timeout_s",
        "startup_grace_s",
        "max_silent_periods",
        "flap_window_s",
        "max_flaps_per_hour",
        "severities",
    ])?;
    let defaults = PassCriteria::default();
    let positive = |name: &str, default: f64| -> Result<f64, ScenarioFileError> {
        let value = map.number(name)?.unwrap_or(default);
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(bad(map.key(name), format!("{value} is not > 0")))
        }
    };
    let non_negative = |name: &str| -> Result<Option<f64>, ScenarioFileError> {
        match map.number(name)? {
            Some(v) if !(v.is_finite() && v >= 0.0) => {
                Err(bad(map.key(name), format!("{v} is not >= 0")))
            }
            other => Ok(other),
        }
    };
    let max_silent_periods = match non_negative("max_silent_periods")? {
        None => defaults.max_silent_periods,
        Some(v) if v.fract() == 0.0 => v as usize,
        Some(v) => {
            return Err(bad(
                map.key("max_silent_periods"),
                format!("{v} is not a count"),
            ));
        }
    };
    let mut severities = Vec::new();
    if let Some(node) = map.get("severities") {
        for (i, item) in list(node, "criteria.severities")?.iter().enumerate() {
            let s = Map::new(item, &format!("criteria.severities[{i}]"))?;
            s.allow(&[
                "name",
                "depth_m",
                "level",
                "required",
                "max_delay_s",
                "max_false_alarms_per_hour",
            ])?;
            let depth_m = s.number("depth_m")?.ok_or_else(|| s.missing("depth_m"))?;
            if !(depth_m.is_finite() && depth_m > 0.0 && depth_m <= CRACK_DEPTH_M.max) {
                return Err(bad(
                    s.key("depth_m"),
                    format!("{depth_m} m is not in (0, 1] m"),
                ));
            }
            let level = match s.string("level")? {
                Some(text) => Level::parse(&s.key("level"), &text)?,
                None => Level::Warn,
            };
            let max_delay_s = s.number("max_delay_s")?;
            if let Some(d) = max_delay_s
                && !(d.is_finite() && d >= 0.0)
            {
                return Err(bad(s.key("max_delay_s"), format!("{d} s is not >= 0")));
            }
            let max_false = s.number("max_false_alarms_per_hour")?.unwrap_or(0.0);
            if !(max_false.is_finite() && max_false >= 0.0) {
                return Err(bad(
                    s.key("max_false_alarms_per_hour"),
                    format!("{max_false} is not >= 0"),
                ));
            }
            severities.push(Severity {
                name: s
                    .string("name")?
                    .unwrap_or_else(|| format!("{} mm", depth_m * 1e3)),
                depth_m,
                level,
                required: s.boolean("required")?.unwrap_or(true),
                max_delay_s,
                max_false_alarms_per_hour: max_false,
            });
        }
    }
    Ok(PassCriteria {
        stale_timeout_s: positive("stale_timeout_s", defaults.stale_timeout_s)?,
        startup_grace_s: non_negative("startup_grace_s")?.unwrap_or(defaults.startup_grace_s),
        max_silent_periods,
        flap_window_s: positive("flap_window_s", defaults.flap_window_s)?,
        max_flaps_per_hour: non_negative("max_flaps_per_hour")?,
        severities,
    })
}

/// `params:` as (dotted name, value); nested maps join their keys with dots.
fn flatten_params(
    node: &Yaml,
    prefix: &str,
    out: &mut Vec<(String, ParamValue)>,
) -> Result<(), ScenarioFileError> {
    let key = if prefix.is_empty() {
        "params".to_string()
    } else {
        format!("params.{prefix}")
    };
    let Yaml::Hash(map) = node else {
        return Err(bad(key, "must be a map of parameter names to values"));
    };
    for (k, v) in map {
        let name = match k {
            Yaml::String(s) => s.clone(),
            other => return Err(bad(&key, format!("{other:?} is not a parameter name"))),
        };
        let full = if prefix.is_empty() {
            name
        } else {
            format!("{prefix}.{name}")
        };
        if matches!(v, Yaml::Hash(_)) {
            flatten_params(v, &full, out)?;
        } else {
            let value =
                ParamValue::from_yaml(v).map_err(|reason| bad(format!("params.{full}"), reason))?;
            out.push((full, value));
        }
    }
    Ok(())
}

fn list<'a>(node: &'a Yaml, key: &str) -> Result<&'a [Yaml], ScenarioFileError> {
    match node {
        Yaml::Array(items) => Ok(items),
        _ => Err(bad(key, "must be a list")),
    }
}

/// A YAML map being read, with the key it sits under for errors.
struct Map<'a> {
    map: &'a yaml_rust2::yaml::Hash,
    key: String,
}

impl<'a> Map<'a> {
    fn new(node: &'a Yaml, key: &str) -> Result<Self, ScenarioFileError> {
        match node {
            Yaml::Hash(map) => Ok(Self {
                map,
                key: key.to_string(),
            }),
            _ => Err(bad(key, "must be a map")),
        }
    }

    fn key(&self, name: &str) -> String {
        if self.key.is_empty() {
            name.to_string()
        } else {
            format!("{}.{name}", self.key)
        }
    }

    fn missing(&self, name: &str) -> ScenarioFileError {
        bad(self.key(name), "is required")
    }

    fn get(&self, name: &str) -> Option<&'a Yaml> {
        self.map.get(&Yaml::String(name.to_string()))
    }

    /// Refuses keys outside `allowed`, suggesting the nearest.
    fn allow(&self, allowed: &[&str]) -> Result<(), ScenarioFileError> {
        for k in self.map.keys() {
            let name = match k {
                Yaml::String(s) => s.as_str(),
                other => return Err(bad(&self.key, format!("{other:?} is not a key"))),
            };
            if !allowed.contains(&name) {
                let nearest = allowed
                    .iter()
                    .min_by_key(|a| strsim::levenshtein(name, a))
                    .map(|a| format!(" (did you mean `{a}`?)"))
                    .unwrap_or_default();
                return Err(bad(self.key(name), format!("unknown key{nearest}")));
            }
        }
        Ok(())
    }

    fn number(&self, name: &str) -> Result<Option<f64>, ScenarioFileError> {
        match self.get(name) {
            None => Ok(None),
            Some(Yaml::Integer(i)) => Ok(Some(*i as f64)),
            Some(node @ Yaml::Real(_)) => node
                .as_f64()
                .map(Some)
                .ok_or_else(|| bad(self.key(name), "is not a number")),
            Some(_) => Err(bad(self.key(name), "must be a number")),
        }
    }

    fn string(&self, name: &str) -> Result<Option<String>, ScenarioFileError> {
        match self.get(name) {
            None => Ok(None),
            Some(Yaml::String(s)) => Ok(Some(s.clone())),
            Some(_) => Err(bad(self.key(name), "must be text")),
        }
    }

    fn boolean(&self, name: &str) -> Result<Option<bool>, ScenarioFileError> {
        match self.get(name) {
            None => Ok(None),
            Some(Yaml::Boolean(b)) => Ok(Some(*b)),
            Some(_) => Err(bad(self.key(name), "must be true or false")),
        }
    }
}

/// What a bench run leaves beside its bag (`bench_run.yaml`), so that the bag can be scored
/// on its own: the watched outputs as run (the file's, or `--watch`), the stamp of simulated
/// t = 0 and how far the run got.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    /// Header stamp / log time of simulated t = 0, ns (0 with sim time).
    pub epoch_ns: i64,
    /// Simulated time the run reached, s.
    pub simulated_s: f64,
    /// Name of the bench's node: its own `/diagnostics` statuses start with `"<name>: "`.
    pub bench_node: String,
    /// The watched outputs.
    pub watch: Vec<Watch>,
}

/// `text` as a double-quoted YAML (and JSON) string.
fn quoted(text: &str) -> String {
    let mut out = String::from("\"");
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

impl Watch {
    /// The watch as a flow map of the scenario file's `watch:` list.
    pub fn to_yaml(&self) -> String {
        let topic = quoted(&self.topic);
        let number = |v: f64| format!("{v:?}");
        match &self.kind {
            WatchKind::Diagnostics { status } => match status {
                Some(s) => format!(
                    "{{topic: {topic}, type: diagnostics, status: {}}}",
                    quoted(s)
                ),
                None => format!("{{topic: {topic}, type: diagnostics}}"),
            },
            WatchKind::Bool { alarm_level } => format!(
                "{{topic: {topic}, type: bool, alarm_level: {}}}",
                alarm_level.as_str()
            ),
            WatchKind::Float64 { warn, error } => format!(
                "{{topic: {topic}, type: float64, warn: {}{}}}",
                number(*warn),
                error.map_or(String::new(), |e| format!(", error: {}", number(e)))
            ),
            WatchKind::Features { field, warn, error } => format!(
                "{{topic: {topic}, type: features, field: {field}, warn: {}{}}}",
                number(*warn),
                error.map_or(String::new(), |e| format!(", error: {}", number(e)))
            ),
        }
    }
}

impl RunRecord {
    /// The record as YAML.
    pub fn to_yaml(&self) -> String {
        let mut out = format!(
            "# written by gearbox_sim scenario run: what `scenario score` needs besides the bag\n\
             epoch_ns: {}\nsimulated_s: {:?}\nbench_node: {}\nwatch:\n",
            self.epoch_ns,
            self.simulated_s,
            quoted(&self.bench_node)
        );
        for w in &self.watch {
            out.push_str(&format!("  - {}\n", w.to_yaml()));
        }
        if self.watch.is_empty() {
            out.push_str("  []\n");
        }
        out
    }

    /// Parses a record written by [`Self::to_yaml`].
    pub fn parse(text: &str) -> Result<Self, ScenarioFileError> {
        let docs = YamlLoader::load_from_str(text).map_err(|e| bad("", e.to_string()))?;
        let root = docs.first().ok_or_else(|| bad("", "the file is empty"))?;
        let map = Map::new(root, "")?;
        map.allow(&["epoch_ns", "simulated_s", "bench_node", "watch"])?;
        let epoch_ns = match map.get("epoch_ns") {
            Some(Yaml::Integer(i)) => *i,
            _ => return Err(map.missing("epoch_ns")),
        };
        let watch = parse_watches(&map)?;
        Ok(Self {
            epoch_ns,
            simulated_s: map
                .number("simulated_s")?
                .ok_or_else(|| map.missing("simulated_s"))?,
            bench_node: map
                .string("bench_node")?
                .ok_or_else(|| map.missing("bench_node"))?,
            watch,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{CrackGrowth, Scenario, SpeedRamp, TorqueSteps};

    const FULL: &str = r#"
name: full
duration_s: 30
realtime_factor: 5
params: {sensor: {driven: {enabled: false}}, load_torque_nm: 50}
timeline:
  crack_depth_m:
    - {at_s: 0, value: 0}
    - {at_s: 10, value: 0}
    - {at_s: 20, value: 0.002}
  load_torque_nm:
    - {at_s: 0, value: 60}
    - {at_s: 1, value: 80, change: step}
  noise_scale:
    - {at_s: 5, value: 1}
    - {at_s: 5, value: 3, change: step}
watch:
  - {topic: /diagnostics, status: "mon: gear"}
  - {topic: /alarm, type: bool}
criteria:
  stale_timeout_s: 2
  severities:
    - {depth_m: 0.001, max_delay_s: 5}
    - {depth_m: 0.0015, level: error, required: false}
"#;

    #[test]
    fn a_full_file_parses() {
        let s = BenchScenario::parse(FULL).unwrap();
        assert_eq!(s.name, "full");
        assert_eq!(s.realtime_factor, 5.0);
        assert_eq!(
            s.params,
            vec![
                ("sensor.driven.enabled".to_string(), ParamValue::Bool(false)),
                ("load_torque_nm".to_string(), ParamValue::Integer(50)),
            ]
        );
        assert_eq!(s.watch.len(), 2);
        assert_eq!(
            s.watch[1].kind,
            WatchKind::Bool {
                alarm_level: Level::Error
            }
        );
        assert_eq!(s.criteria.stale_timeout_s, 2.0);
        assert_eq!(s.criteria.severities[0].name, "1 mm");
        assert_eq!(s.criteria.severities[1].level, Level::Error);
        assert!(!s.criteria.severities[1].required);
        let noise = s.timeline.noise_scale_profile();
        assert_eq!(noise.value_at(4.9), 1.0);
        assert_eq!(noise.value_at(5.0), 3.0);
    }

    /// The timeline builds the same schedule as the node's parameters and `simulate`'s flags
    /// for the same inputs.
    #[test]
    fn the_timeline_builds_the_schedule_of_the_equivalent_scenario() {
        let config = GearboxConfig::default();
        let origin = ValueSource::Configuration;
        let old = Scenario {
            crack_growth: Some(CrackGrowth {
                to_m: 0.002,
                duration_s: 10.0,
                start_s: 5.0,
            }),
            torque_steps: TorqueSteps {
                at_s: vec![1.0, 2.0],
                torque_nm: vec![80.0, 40.0],
            },
            speed_ramp: Some(SpeedRamp {
                to_rpm: 3000.0,
                duration_s: 4.0,
                start_s: 3.0,
            }),
        }
        .schedule(&config, &origin)
        .unwrap();
        let point = |at_s, value, change| TimelinePoint {
            at_s,
            value,
            change,
        };
        let new = Timeline {
            crack_depth_m: vec![
                point(5.0, 0.0, Change::Linear),
                point(15.0, 0.002, Change::Linear),
            ],
            load_torque_nm: vec![
                point(0.0, 60.0, Change::Linear),
                point(1.0, 80.0, Change::Step),
                point(2.0, 40.0, Change::Step),
            ],
            driver_speed_rpm: vec![
                point(3.0, 2000.0, Change::Linear),
                point(7.0, 3000.0, Change::Linear),
            ],
            noise_scale: Vec::new(),
        }
        .schedule(&config, &origin)
        .unwrap();
        for i in 0..400 {
            let t = i as f64 * 0.05;
            for (a, b) in [
                (&old.crack_depth_m, &new.crack_depth_m),
                (&old.load_torque_nm, &new.load_torque_nm),
                (&old.driver_speed_rpm, &new.driver_speed_rpm),
            ] {
                assert!((a.value_at(t) - b.value_at(t)).abs() < 1e-12, "t = {t}");
            }
        }
        // No points: the configured constants.
        assert_eq!(
            Timeline::default().schedule(&config, &origin).unwrap(),
            config.constant_inputs()
        );
    }

    #[test]
    fn bad_files_name_the_key() {
        let cases = [
            ("duration_s: 10", "name"),
            ("name: x", "duration_s"),
            ("name: x\nduration_s: -1", "duration_s"),
            ("name: x\nduration_s: 1\ndurations: 2", "durations"),
            (
                "name: x\nduration_s: 1\ntimeline: {crack_depth_m: [{at_s: 2, value: 0}, {at_s: 1, value: 0.001}]}",
                "timeline.crack_depth_m[1].at_s",
            ),
            (
                "name: x\nduration_s: 1\ntimeline: {load_torque_nm: [{at_s: 0, value: 1e6}]}",
                "timeline.load_torque_nm[0].value",
            ),
            (
                "name: x\nduration_s: 1\ntimeline: {crack_depth_m: [{at_s: 0, value: 0, change: jump}]}",
                "timeline.crack_depth_m[0].change",
            ),
            (
                "name: x\nduration_s: 1\nwatch: [{topic: /d, type: float64}]",
                "watch[0].warn",
            ),
            (
                "name: x\nduration_s: 1\nwatch: [{topic: d}]",
                "watch[0].topic",
            ),
            (
                "name: x\nduration_s: 1\ncriteria: {severities: [{depth_m: 0.001, level: stale}]}",
                "criteria.severities[0].level",
            ),
            (
                "name: x\nduration_s: 1\ncriteria: {stale_timeout_s: 0}",
                "criteria.stale_timeout_s",
            ),
            (
                "name: x\nduration_s: 1\nparams: {crack_growth.to_m: 0.001}",
                "params.crack_growth.to_m",
            ),
        ];
        for (text, key) in cases {
            let err = BenchScenario::parse(text).unwrap_err();
            assert_eq!(err.key, key, "{text}: {err}");
        }
    }

    #[test]
    fn a_crack_that_severs_the_tooth_names_the_timeline() {
        let timeline = Timeline {
            crack_depth_m: vec![TimelinePoint {
                at_s: 0.0,
                value: 0.0035,
                change: Change::Linear,
            }],
            ..Timeline::default()
        };
        let err = timeline
            .schedule(&GearboxConfig::default(), &ValueSource::Configuration)
            .unwrap_err();
        assert_eq!(err.key, "timeline.crack_depth_m");
    }

    #[test]
    fn watch_arguments_parse() {
        assert_eq!(
            Watch::parse_arg("/diagnostics").unwrap().kind,
            WatchKind::Diagnostics { status: None }
        );
        assert_eq!(
            Watch::parse_arg("/score=float64,warn=0.5,error=0.8")
                .unwrap()
                .kind,
            WatchKind::Float64 {
                warn: 0.5,
                error: Some(0.8)
            }
        );
        assert_eq!(
            Watch::parse_arg("/diagnostics=diagnostics,status=mon: gear")
                .unwrap()
                .kind,
            WatchKind::Diagnostics {
                status: Some("mon: gear".into())
            }
        );
        assert!(Watch::parse_arg("/f=features,field=fm9,warn=1").is_err());
        assert!(Watch::parse_arg("/a=bool,alarm_level=warn").is_ok());
    }

    #[test]
    fn a_run_record_reads_back() {
        let record = RunRecord {
            epoch_ns: 1_700_000_000_000_000_000,
            simulated_s: 12.5,
            bench_node: "gearbox_sim".into(),
            watch: vec![
                Watch::parse_arg("/diagnostics=diagnostics,status=a \"b\": c").unwrap(),
                Watch::parse_arg("/alarm=bool,alarm_level=warn").unwrap(),
                Watch::parse_arg("/score=float64,warn=0.5").unwrap(),
                Watch::parse_arg("/f=features,field=fm4,warn=3,error=5").unwrap(),
            ],
        };
        assert_eq!(RunRecord::parse(&record.to_yaml()).unwrap(), record);
        let empty = RunRecord {
            watch: Vec::new(),
            ..record
        };
        assert_eq!(RunRecord::parse(&empty.to_yaml()).unwrap(), empty);
    }
}
