//! The validated configuration of a simulated gearbox, and how it is loaded.
//!
//! Every field is a ROS 2 parameter (see [`PARAMETERS`]): names carry their unit, values are SI
//! (REP-103) except angles a person types, which are in degrees (`_deg`) — the one exception,
//! decided once. Speeds are in rpm (`_rpm`) for the same reason. The same params file feeds the
//! command line tools and the node: [`GearboxConfig::load`] reads the sections of a ROS 2 params
//! file that apply to a node name, applies them over the defaults, and validates once.

pub mod faults;
pub mod nuisance;
pub mod params_file;
pub mod ros_names;
pub mod value;

use std::path::{Path, PathBuf};

pub use faults::{ChipConfig, FaultsConfig, MissingToothConfig, PittingConfig, SpallConfig};
pub use nuisance::{FluctuationBand, LoadRippleConfig, NuisanceConfig, SensorSpread};
pub use params_file::{ParamAssignment, ParamsFileError, read_params_file};
pub use value::{ParamKind, ParamValue};

use crate::physics::{
    CrackShape, DRIVER_SPEED_RPM, DriverTorqueMode, DynamicsParams, DynamicsSimulator,
    FrictionModel, GearPairParams, GearSide, InputFluctuation, InputSchedule, IntegratorMode,
    LOAD_TORQUE_NM, LumpedModel, MaterialParams, PairGeometry, PhysicsError, RootModel,
    SensorLocation, SimulationParams, ToothCrack,
};
use crate::sensor::{AccelerometerConfig, Axis, Mounting, SensorPreset, SignedAxis};

/// The fully qualified node name the command-line tools read params files for.
pub const DEFAULT_NODE_NAME: &str = "/gearbox_sim";

/// The crack(s) of the gearbox.
#[derive(Debug, Clone, PartialEq)]
pub struct CrackConfig {
    /// Depth q0 of the crack at its deepest point across the face, in metres (default: 0).
    pub depth_m: f64,
    /// Crack inclination to the tooth centre line in degrees (default: 60, the seed's value).
    pub angle_deg: f64,
    /// Gear carrying the crack (default: driven).
    pub gear: GearSide,
    /// Cracked tooth index on that gear (default: 0).
    pub tooth: u32,
    /// Relative crack depth of each face-width strip, each in 0..=1, multiplied by `depth_m`
    /// (default: [1.0], a crack of uniform depth through the face width).
    pub width_profile: Vec<f64>,
    /// Tooth index of an optional second crack, -1 for none (default: -1).
    pub second_tooth: i64,
    /// Gear of the second crack (default: driven).
    pub second_gear: GearSide,
    /// Uniform depth of the second crack in metres (default: 0).
    pub second_depth_m: f64,
    /// Inclination of the second crack in degrees (default: 60).
    pub second_angle_deg: f64,
}

impl Default for CrackConfig {
    fn default() -> Self {
        Self {
            depth_m: 0.0,
            angle_deg: 60.0,
            gear: GearSide::Driven,
            tooth: 0,
            width_profile: vec![1.0],
            second_tooth: -1,
            second_gear: GearSide::Driven,
            second_depth_m: 0.0,
            second_angle_deg: 60.0,
        }
    }
}

impl CrackConfig {
    /// The cracks as the physics sees them; the primary crack is always first (also at depth 0,
    /// so that its tooth stays the reference of revolution tables).
    pub fn to_cracks(&self) -> Vec<ToothCrack> {
        let mut cracks = vec![ToothCrack {
            gear: self.gear,
            tooth: self.tooth,
            angle_deg: self.angle_deg,
            depth_profile_m: self
                .width_profile
                .iter()
                .map(|r| r * self.depth_m)
                .collect(),
        }];
        if self.second_tooth >= 0 {
            cracks.push(ToothCrack::uniform(
                self.second_gear,
                self.second_tooth as u32,
                self.second_depth_m,
                self.second_angle_deg,
            ));
        }
        cracks
    }

    /// The crack shape for a run whose primary depth is an input: the width profile as the
    /// relative depths, the second crack (if any) fixed.
    pub fn to_shape(&self) -> CrackShape {
        let mut cracks = self.to_cracks();
        let mut template = cracks.remove(0);
        template.depth_profile_m = self.width_profile.clone();
        CrackShape {
            template,
            others: cracks,
        }
    }
}

/// The operating point.
#[derive(Debug, Clone, PartialEq)]
pub struct OperatingPoint {
    /// Load torque on the driven gear in N m (default: 60, seed Sec. 3.2).
    pub load_torque_nm: f64,
    /// Driver speed in rpm (default: 2000, seed Table 2; the driven gear then turns at 2400).
    pub driver_speed_rpm: f64,
}

impl Default for OperatingPoint {
    fn default() -> Self {
        Self {
            load_torque_nm: 60.0,
            driver_speed_rpm: 2000.0,
        }
    }
}

impl OperatingPoint {
    /// Driver speed in rad/s.
    pub fn driver_speed_rad_s(&self) -> f64 {
        self.driver_speed_rpm * std::f64::consts::TAU / 60.0
    }

    /// Mesh frequency z1 n1 / 60 in Hz.
    pub fn mesh_frequency_hz(&self, gears: &GearPairParams) -> f64 {
        f64::from(gears.driver_teeth) * self.driver_speed_rpm / 60.0
    }
}

/// One accelerometer on a bearing housing.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorSettings {
    /// Whether the sensor is fitted (default: true at the driver, false at the driven gear).
    pub enabled: bool,
    /// Datasheet preset (default: adxl1002, whose 20 kHz output rate keeps the mesh lines and
    /// sidebands on spectral bins of a whole-revolution window).
    pub preset: SensorPreset,
    /// White-noise density, m/s^2/sqrt(Hz); `None` takes the preset's (default: None).
    pub noise_density_mps2_per_sqrt_hz: Option<f64>,
    /// Sensor axes of the model's x, y, z (default: +x,+y,+z).
    pub mounting: Mounting,
    /// Gravity on the sensor's +z axis, as REP-145 specifies for a sensor whose z points up;
    /// only where the preset senses gravity (default: true).
    pub gravity: bool,
    /// Where the sensor sits; `None` = on the housing at this gear's bearing, or on the gear
    /// body when the housing is off (default: None; see [`GearboxConfig::sensor_location`]).
    pub location: Option<SensorLocation>,
}

impl SensorSettings {
    fn fitted(enabled: bool) -> Self {
        Self {
            enabled,
            preset: SensorPreset::Adxl1002,
            noise_density_mps2_per_sqrt_hz: None,
            mounting: Mounting::default(),
            gravity: true,
            location: None,
        }
    }

    /// The accelerometer model's configuration: the preset's datasheet values with these
    /// settings applied.
    pub fn accelerometer_config(&self) -> AccelerometerConfig {
        let mut config = AccelerometerConfig::from_preset(self.preset);
        config.enabled = self.enabled;
        if let Some(density) = self.noise_density_mps2_per_sqrt_hz {
            config.noise_density_mps2_per_sqrt_hz = density;
        }
        config.mounting = self.mounting;
        config.gravity.enabled &= self.gravity;
        config
    }
}

/// The accelerometers and their random seed.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorsConfig {
    /// At the driver's bearing (`sensor.driver.*`).
    pub driver: SensorSettings,
    /// At the driven gear's bearing (`sensor.driven.*`).
    pub driven: SensorSettings,
    /// Seed of every random draw of the sensors (default: 0): same seed, same samples.
    pub seed: u64,
}

impl Default for SensorsConfig {
    fn default() -> Self {
        Self {
            driver: SensorSettings::fitted(true),
            driven: SensorSettings::fitted(false),
            seed: 0,
        }
    }
}

impl SensorsConfig {
    /// One sensor's settings.
    pub fn side(&self, side: GearSide) -> &SensorSettings {
        match side {
            GearSide::Driver => &self.driver,
            GearSide::Driven => &self.driven,
        }
    }
}

/// How the fault features are computed from the sensor signal.
#[derive(Debug, Clone, PartialEq)]
pub struct FeaturesSettings {
    /// Window length in revolutions of the cracked gear, so that mesh lines and sidebands fall
    /// on spectral bins (default: 32, i.e. 0.8 s for the seed pair).
    pub window_revolutions: u32,
    /// The sensor axis the features are computed on (default: y, the line of action with the
    /// default mounting).
    pub axis: Axis,
}

impl Default for FeaturesSettings {
    fn default() -> Self {
        Self {
            window_revolutions: 32,
            axis: Axis::Y,
        }
    }
}

/// ROS-node settings that the offline tools ignore.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NodeSettings {
    /// Take time from `/clock` (default: false). Declared as every ROS 2 node does.
    pub use_sim_time: bool,
}

/// The whole validated configuration.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GearboxConfig {
    /// Gear pair geometry (`gear.*`).
    pub gears: GearPairParams,
    /// Material (`material.*`).
    pub material: MaterialParams,
    /// Crack(s) (`crack_depth_m`, `crack_angle_deg`, `crack.*`).
    pub crack: CrackConfig,
    /// Faults beside the crack (`spall.*`, `pitting.*`, `chip.*`, `missing_tooth.*`,
    /// `eccentricity.*`).
    pub faults: FaultsConfig,
    /// Operating point (`load_torque_nm`, `driver_speed_rpm`).
    pub operating: OperatingPoint,
    /// Dynamic model (`dynamics.*`).
    pub dynamics: DynamicsParams,
    /// Dynamics run settings (`simulation.*`).
    pub simulation: SimulationParams,
    /// Accelerometers (`seed`, `sensor.*`).
    pub sensors: SensorsConfig,
    /// Fault features (`features.*`).
    pub features: FeaturesSettings,
    /// Node settings (`use_sim_time`).
    pub node: NodeSettings,
    /// Seeded nuisances: speed and load fluctuation, sensor spread (`nuisance.*`; all off by
    /// default).
    pub nuisance: NuisanceConfig,
}

/// Where a rejected value came from.
#[derive(Debug, Clone, PartialEq)]
pub enum ValueSource {
    /// A params file and the section of it.
    File {
        /// The file.
        path: PathBuf,
        /// The node key of the section.
        section: String,
    },
    /// A command-line flag or `-p` argument.
    CommandLine,
    /// A ROS parameter set or a topic at run time.
    Runtime,
    /// The built-in defaults or several sources together.
    Configuration,
}

impl std::fmt::Display for ValueSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ValueSource::File { path, section } => {
                write!(f, "{} (section `{section}`)", path.display())
            }
            ValueSource::CommandLine => f.write_str("the command line"),
            ValueSource::Runtime => f.write_str("a run-time update"),
            ValueSource::Configuration => f.write_str("the configuration"),
        }
    }
}

/// A configuration error, naming the parameter and where it came from.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The params file could not be read or has the wrong form.
    #[error(transparent)]
    File(#[from] ParamsFileError),
    /// No such parameter.
    #[error("unknown parameter `{name}` in {origin}{hint}")]
    Unknown {
        /// The name.
        name: String,
        /// Where it came from.
        origin: ValueSource,
        /// A suggestion.
        hint: String,
    },
    /// The value has the wrong type.
    #[error("parameter `{name}` in {origin} must be of type {expected}, got {got}")]
    WrongType {
        /// The name.
        name: String,
        /// Where it came from.
        origin: ValueSource,
        /// The declared type.
        expected: ParamKind,
        /// The value given.
        got: ParamValue,
    },
    /// The value is not acceptable.
    #[error("parameter `{name}` in {origin}: {reason}")]
    Invalid {
        /// The name.
        name: String,
        /// Where it came from.
        origin: ValueSource,
        /// Why.
        reason: String,
    },
    /// The parameter cannot change while the simulation runs.
    #[error("parameter `{name}` cannot be changed at run time ({reason})")]
    ReadOnly {
        /// The name.
        name: String,
        /// Why.
        reason: &'static str,
    },
}

/// When a parameter may change.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mutability {
    /// Operating-point values: may change while the simulation runs.
    Runtime,
    /// Geometry and model values: fixed after start-up.
    StartupOnly,
}

/// Why a registry setter refused a value. The one way every registry (the gearbox's here, the
/// node's in `node::params`) says "wrong type" apart from "right type, bad value".
#[derive(Debug, Clone, PartialEq)]
pub enum SetError {
    /// The value is not of the declared type (the caller names the declared type).
    WrongType,
    /// The value has the right type but is not acceptable.
    Invalid(String),
}

impl From<String> for SetError {
    fn from(reason: String) -> Self {
        SetError::Invalid(reason)
    }
}

/// A declared parameter of a settings struct `T`: name, type, documentation, and access to its
/// field. One type for every registry: the gearbox's ([`PARAMETERS`], `T` =
/// [`GearboxConfig`]) and the node's own (`node::NODE_PARAMETERS`), built by the same macros.
pub struct ParamSpec<T: 'static = GearboxConfig> {
    /// Dotted name.
    pub name: &'static str,
    /// Declared type.
    pub kind: ParamKind,
    /// One-line description with unit and default (shown by `ros2 param describe`).
    pub description: &'static str,
    /// Whether it may change at run time.
    pub mutability: Mutability,
    /// Reads the field.
    pub get: fn(&T) -> ParamValue,
    /// Type-checks and writes the field (ranges across fields are the struct's `validate`).
    pub set: fn(&mut T, &ParamValue) -> Result<(), SetError>,
}

impl<T> std::fmt::Debug for ParamSpec<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParamSpec")
            .field("name", &self.name)
            .field("kind", &self.kind)
            .finish()
    }
}

impl<T> ParamSpec<T> {
    /// The parameter's current value in `target`.
    pub fn get(&self, target: &T) -> ParamValue {
        (self.get)(target)
    }

    /// Sets the parameter in `target` (type-checked; see [`SetError`]).
    pub fn set(&self, target: &mut T, value: &ParamValue) -> Result<(), SetError> {
        (self.set)(target, value)
    }
}

fn type_error() -> SetError {
    SetError::WrongType
}

fn parse_enum<T>(
    value: &ParamValue,
    parse: fn(&str) -> Option<T>,
    names: &str,
) -> Result<T, SetError> {
    let text = value.as_str().ok_or_else(type_error)?;
    parse(text).ok_or_else(|| SetError::Invalid(format!("`{text}` is not one of: {names}")))
}

// The entry macros of every registry (this one and the node's): each writes one field's
// accessors, so a parameter's type check is written once per type.

/// A finite double field.
#[macro_export]
#[doc(hidden)]
macro_rules! double_param {
    ($name:literal, $($field:ident).+, $mutability:ident, $doc:literal) => {
        $crate::config::ParamSpec {
            name: $name,
            kind: $crate::config::ParamKind::Double,
            description: $doc,
            mutability: $crate::config::Mutability::$mutability,
            get: |c| $crate::config::ParamValue::Double(c.$($field).+),
            set: |c, v| {
                let x = v.as_f64().ok_or($crate::config::SetError::WrongType)?;
                if !x.is_finite() {
                    return Err(format!("{x} is not a finite number").into());
                }
                c.$($field).+ = x;
                Ok(())
            },
        }
    };
}
pub use double_param;

/// A start-up-only string field.
#[macro_export]
#[doc(hidden)]
macro_rules! string_param {
    ($name:literal, $($field:ident).+, $doc:literal) => {
        $crate::config::ParamSpec {
            name: $name,
            kind: $crate::config::ParamKind::String,
            description: $doc,
            mutability: $crate::config::Mutability::StartupOnly,
            get: |c| $crate::config::ParamValue::String(c.$($field).+.clone()),
            set: |c, v| {
                c.$($field).+ = v.as_str().ok_or($crate::config::SetError::WrongType)?.to_string();
                Ok(())
            },
        }
    };
}
pub use string_param;

/// A start-up-only array of finite doubles.
#[macro_export]
#[doc(hidden)]
macro_rules! doubles_param {
    ($name:literal, $($field:ident).+, $doc:literal) => {
        $crate::config::ParamSpec {
            name: $name,
            kind: $crate::config::ParamKind::DoubleArray,
            description: $doc,
            mutability: $crate::config::Mutability::StartupOnly,
            get: |c| $crate::config::ParamValue::DoubleArray(c.$($field).+.clone()),
            set: |c, v| {
                let x = v.as_f64_array().ok_or($crate::config::SetError::WrongType)?;
                if let Some(bad) = x.iter().find(|x| !x.is_finite()) {
                    return Err(format!("{bad} is not a finite number").into());
                }
                c.$($field).+ = x;
                Ok(())
            },
        }
    };
}
pub use doubles_param;

macro_rules! count_param {
    ($name:literal, $($field:ident).+, $mutability:ident, $doc:literal) => {
        ParamSpec {
            name: $name,
            kind: ParamKind::Integer,
            description: $doc,
            mutability: Mutability::$mutability,
            get: |c| ParamValue::Integer(i64::from(c.$($field).+)),
            set: |c, v| {
                let x = v.as_i64().ok_or_else(type_error)?;
                c.$($field).+ = u32::try_from(x).map_err(|_| format!("{x} is not a count (0..2^32)"))?;
                Ok(())
            },
        }
    };
}

macro_rules! enum_param {
    ($name:literal, $($field:ident).+, $ty:ty, $names:literal, $mutability:ident, $doc:literal) => {
        ParamSpec {
            name: $name,
            kind: ParamKind::String,
            description: $doc,
            mutability: Mutability::$mutability,
            get: |c| ParamValue::String(c.$($field).+.as_str().to_owned()),
            set: |c, v| {
                c.$($field).+ = parse_enum(v, <$ty>::parse, $names)?;
                Ok(())
            },
        }
    };
}

macro_rules! bool_param {
    ($name:literal, $($field:ident).+, $doc:literal) => {
        ParamSpec {
            name: $name,
            kind: ParamKind::Bool,
            description: $doc,
            mutability: Mutability::StartupOnly,
            get: |c| ParamValue::Bool(c.$($field).+),
            set: |c, v| {
                c.$($field).+ = v.as_bool().ok_or_else(type_error)?;
                Ok(())
            },
        }
    };
}

macro_rules! sensor_enabled_param {
    ($side:ident, $name:literal, $doc:literal) => {
        ParamSpec {
            name: $name,
            kind: ParamKind::Bool,
            description: $doc,
            mutability: Mutability::StartupOnly,
            get: |c| ParamValue::Bool(c.sensors.$side.enabled),
            set: |c, v| {
                c.sensors.$side.enabled = v.as_bool().ok_or_else(type_error)?;
                Ok(())
            },
        }
    };
}

macro_rules! sensor_preset_param {
    ($side:ident, $name:literal) => {
        ParamSpec {
            name: $name,
            kind: ParamKind::String,
            description: "Sensor preset: iis3dwb, adxl1002 or ideal (default: adxl1002)",
            mutability: Mutability::StartupOnly,
            get: |c| ParamValue::String(c.sensors.$side.preset.name().to_owned()),
            set: |c, v| {
                let text = v.as_str().ok_or_else(type_error)?;
                c.sensors.$side.preset = text.parse::<SensorPreset>().map_err(|e| e.to_string())?;
                Ok(())
            },
        }
    };
}

macro_rules! sensor_noise_param {
    ($side:ident, $name:literal) => {
        ParamSpec {
            name: $name,
            kind: ParamKind::Double,
            description: "White-noise density, m/s^2/sqrt(Hz), 0..1 (default: the preset's; adxl1002 2.45e-4)",
            mutability: Mutability::Runtime,
            get: |c| {
                ParamValue::Double(c.sensors.$side.accelerometer_config().noise_density_mps2_per_sqrt_hz)
            },
            set: |c, v| {
                let x = v.as_f64().ok_or_else(type_error)?;
                if !(x.is_finite() && (0.0..=1.0).contains(&x)) {
                    return Err(format!("{x} is outside 0..1 m/s^2/sqrt(Hz)").into());
                }
                c.sensors.$side.noise_density_mps2_per_sqrt_hz = Some(x);
                Ok(())
            },
        }
    };
}

macro_rules! sensor_mounting_param {
    ($side:ident, $name:literal) => {
        ParamSpec {
            name: $name,
            kind: ParamKind::String,
            description: "Sensor axes of the model's x, y, z, e.g. \"+x,+y,+z\" (a rotation: signed permutation, determinant +1) (default: +x,+y,+z)",
            mutability: Mutability::StartupOnly,
            get: |c| ParamValue::String(mounting_text(&c.sensors.$side.mounting)),
            set: |c, v| {
                let text = v.as_str().ok_or_else(type_error)?;
                c.sensors.$side.mounting = parse_mounting(text)?;
                Ok(())
            },
        }
    };
}

/// The names `sensor.*.location` accepts.
const SENSOR_LOCATION_NAMES: &str =
    "driver_bearing, driven_bearing, driver_gear_body, driven_gear_body";

macro_rules! sensor_location_param {
    ($side:ident, $gear:expr, $name:literal, $doc:literal) => {
        ParamSpec {
            name: $name,
            kind: ParamKind::String,
            description: $doc,
            mutability: Mutability::StartupOnly,
            // The location in effect (the housing's bearing by default, see
            // `GearboxConfig::sensor_location`).
            get: |c| ParamValue::String(c.sensor_location($gear).as_str().to_owned()),
            set: |c, v| {
                c.sensors.$side.location =
                    Some(parse_enum(v, SensorLocation::parse, SENSOR_LOCATION_NAMES)?);
                Ok(())
            },
        }
    };
}

macro_rules! sensor_gravity_param {
    ($side:ident, $name:literal) => {
        ParamSpec {
            name: $name,
            kind: ParamKind::Bool,
            description: "Add gravity (+g on sensor z, REP-145) where the preset senses it (default: true)",
            mutability: Mutability::StartupOnly,
            get: |c| ParamValue::Bool(c.sensors.$side.gravity),
            set: |c, v| {
                c.sensors.$side.gravity = v.as_bool().ok_or_else(type_error)?;
                Ok(())
            },
        }
    };
}

/// Every parameter of the gearbox, in `ros2 param list` order.
pub static PARAMETERS: &[ParamSpec] = &[
    double_param!(
        "crack_depth_m",
        crack.depth_m,
        Runtime,
        "Crack depth q0 at its deepest point, m (default: 0.0; must stay below the severed-tooth limit, 2.94e-3 at 60 deg for the seed gears)"
    ),
    double_param!(
        "crack_angle_deg",
        crack.angle_deg,
        StartupOnly,
        "Crack inclination to the tooth centre line, deg, in (0, 90) (default: 60.0)"
    ),
    double_param!(
        "load_torque_nm",
        operating.load_torque_nm,
        Runtime,
        "Load torque on the driven gear, N m, 0..10000 (default: 60.0)"
    ),
    double_param!(
        "driver_speed_rpm",
        operating.driver_speed_rpm,
        Runtime,
        "Driver (gear 1) speed, rpm, 1..30000 (default: 2000.0)"
    ),
    enum_param!(
        "crack.gear",
        crack.gear,
        GearSide,
        "driver, driven",
        StartupOnly,
        "Gear carrying the crack: driver or driven (default: driven)"
    ),
    count_param!(
        "crack.tooth",
        crack.tooth,
        StartupOnly,
        "Index of the cracked tooth on that gear (default: 0)"
    ),
    ParamSpec {
        name: "crack.width_profile",
        kind: ParamKind::DoubleArray,
        description: "Relative crack depth (0..1) of each of N equal face-width strips, times crack_depth_m; 1..64 strips (default: [1.0], uniform)",
        mutability: Mutability::StartupOnly,
        get: |c| ParamValue::DoubleArray(c.crack.width_profile.clone()),
        set: |c, v| {
            c.crack.width_profile = v.as_f64_array().ok_or_else(type_error)?;
            Ok(())
        },
    },
    ParamSpec {
        name: "crack.second_tooth",
        kind: ParamKind::Integer,
        description: "Tooth index of an optional second crack, -1 for none (default: -1)",
        mutability: Mutability::StartupOnly,
        get: |c| ParamValue::Integer(c.crack.second_tooth),
        set: |c, v| {
            c.crack.second_tooth = v.as_i64().ok_or_else(type_error)?;
            Ok(())
        },
    },
    enum_param!(
        "crack.second_gear",
        crack.second_gear,
        GearSide,
        "driver, driven",
        StartupOnly,
        "Gear of the second crack (default: driven)"
    ),
    double_param!(
        "crack.second_depth_m",
        crack.second_depth_m,
        StartupOnly,
        "Depth of the second crack, m (default: 0.0)"
    ),
    double_param!(
        "crack.second_angle_deg",
        crack.second_angle_deg,
        StartupOnly,
        "Inclination of the second crack, deg (default: 60.0)"
    ),
    enum_param!(
        "spall.gear",
        faults.spall.gear,
        GearSide,
        "driver, driven",
        StartupOnly,
        "Gear carrying the spall: driver or driven (default: driven)"
    ),
    count_param!(
        "spall.tooth",
        faults.spall.tooth,
        StartupOnly,
        "Index of the spalled tooth on that gear (default: 0)"
    ),
    double_param!(
        "spall.depth_m",
        faults.spall.depth_m,
        Runtime,
        "Spall depth below the loaded flank, m; 0 is healthy, below the tip half thickness (default: 0.0)"
    ),
    double_param!(
        "spall.length_m",
        faults.spall.length_m,
        Runtime,
        "Spall extent along the profile (involute arc length), m (default: 0.001)"
    ),
    double_param!(
        "spall.width_m",
        faults.spall.width_m,
        Runtime,
        "Spall extent across the face width, m (default: 0.005)"
    ),
    double_param!(
        "spall.center_offset_m",
        faults.spall.center_offset_m,
        Runtime,
        "Radial offset of the spall centre from the pitch circle, m, + toward the tip (default: 0.0)"
    ),
    double_param!(
        "spall.face_offset_m",
        faults.spall.face_offset_m,
        Runtime,
        "Offset of the spall centre from mid-face across the face, m (default: 0.0)"
    ),
    enum_param!(
        "pitting.gear",
        faults.pitting.gear,
        GearSide,
        "driver, driven",
        StartupOnly,
        "Gear carrying the pits: driver or driven (default: driven)"
    ),
    count_param!(
        "pitting.tooth",
        faults.pitting.tooth,
        StartupOnly,
        "Index of the pitted tooth on that gear (default: 0)"
    ),
    count_param!(
        "pitting.count",
        faults.pitting.count,
        Runtime,
        "Number of pits, 0..10000; 0 is healthy (default: 0)"
    ),
    double_param!(
        "pitting.min_radius_m",
        faults.pitting.min_radius_m,
        Runtime,
        "Smallest pit radius on the flank, m (default: 0.0002)"
    ),
    double_param!(
        "pitting.max_radius_m",
        faults.pitting.max_radius_m,
        Runtime,
        "Largest pit radius on the flank, m (default: 0.0005)"
    ),
    double_param!(
        "pitting.depth_m",
        faults.pitting.depth_m,
        Runtime,
        "Depth of every pit, m (default: 0.0001)"
    ),
    double_param!(
        "pitting.region_from_offset_m",
        faults.pitting.region_from_offset_m,
        StartupOnly,
        "Lower edge of the band of pit centres, radial offset from the pitch circle, m (default: -0.001)"
    ),
    double_param!(
        "pitting.region_to_offset_m",
        faults.pitting.region_to_offset_m,
        StartupOnly,
        "Upper edge of the band of pit centres, radial offset from the pitch circle, m (default: 0.001)"
    ),
    count_param!(
        "pitting.seed",
        faults.pitting.seed,
        StartupOnly,
        "Seed of the pit field (default: 1)"
    ),
    enum_param!(
        "chip.gear",
        faults.chip.gear,
        GearSide,
        "driver, driven",
        StartupOnly,
        "Gear carrying the chip: driver or driven (default: driven)"
    ),
    count_param!(
        "chip.tooth",
        faults.chip.tooth,
        StartupOnly,
        "Index of the chipped tooth on that gear (default: 0)"
    ),
    double_param!(
        "chip.length_m",
        faults.chip.length_m,
        Runtime,
        "Chip extent radially down from the tip circle, m; 0 is healthy, above the base circle (default: 0.0)"
    ),
    double_param!(
        "chip.width_m",
        faults.chip.width_m,
        Runtime,
        "Face width removed at the tip, m, up to the face width (tip broken off) (default: 0.01)"
    ),
    enum_param!(
        "missing_tooth.gear",
        faults.missing_tooth.gear,
        GearSide,
        "driver, driven",
        StartupOnly,
        "Gear missing a tooth: driver or driven (default: driven)"
    ),
    ParamSpec {
        name: "missing_tooth.tooth",
        kind: ParamKind::Integer,
        description: "Index of the missing tooth, -1 for none (default: -1)",
        mutability: Mutability::Runtime,
        get: |c| ParamValue::Integer(c.faults.missing_tooth.tooth),
        set: |c, v| {
            c.faults.missing_tooth.tooth = v.as_i64().ok_or_else(type_error)?;
            Ok(())
        },
    },
    double_param!(
        "eccentricity.driver_m",
        faults.eccentricity.driver_m,
        StartupOnly,
        "Run-out (eccentricity) of the driver, m: transmission error e_p sin(theta_p + phase) along the line of action; 0 is healthy, below a tenth of the module (default: 0.0)"
    ),
    double_param!(
        "eccentricity.driver_phase_rad",
        faults.eccentricity.driver_phase_rad,
        StartupOnly,
        "Phase of the driver's run-out, rad (theta_p = 0 when driver tooth 0 enters contact) (default: 0.0)"
    ),
    double_param!(
        "eccentricity.driven_m",
        faults.eccentricity.driven_m,
        StartupOnly,
        "Run-out (eccentricity) of the driven gear, m: e_g sin(theta_g + phase); 0 is healthy, below a tenth of the module (default: 0.0)"
    ),
    double_param!(
        "eccentricity.driven_phase_rad",
        faults.eccentricity.driven_phase_rad,
        StartupOnly,
        "Phase of the driven gear's run-out, rad (theta_g = 0 when driven tooth 0 enters contact) (default: 0.0)"
    ),
    count_param!(
        "gear.driver_teeth",
        gears.driver_teeth,
        StartupOnly,
        "Teeth of the driver, gear 1 (default: 30)"
    ),
    count_param!(
        "gear.driven_teeth",
        gears.driven_teeth,
        StartupOnly,
        "Teeth of the driven gear, gear 2 (default: 25)"
    ),
    double_param!(
        "gear.module_m",
        gears.module_m,
        StartupOnly,
        "Module, m (default: 0.002)"
    ),
    double_param!(
        "gear.face_width_m",
        gears.face_width_m,
        StartupOnly,
        "Face width, m (default: 0.02)"
    ),
    double_param!(
        "gear.pressure_angle_deg",
        gears.pressure_angle_deg,
        StartupOnly,
        "Pressure angle, deg (default: 20.0)"
    ),
    double_param!(
        "gear.addendum_coefficient",
        gears.addendum_coefficient,
        StartupOnly,
        "Addendum coefficient h_a (default: 1.0)"
    ),
    double_param!(
        "gear.clearance_coefficient",
        gears.clearance_coefficient,
        StartupOnly,
        "Tip clearance coefficient c (default: 0.25)"
    ),
    double_param!(
        "gear.fillet_radius_coefficient",
        gears.fillet_radius_coefficient,
        StartupOnly,
        "Rack fillet radius coefficient rho_f, ISO 53 A (default: 0.38)"
    ),
    double_param!(
        "gear.driver_bore_radius_m",
        gears.driver_bore_radius_m,
        StartupOnly,
        "Driver bore radius for the fillet foundation, m (default: 0.01)"
    ),
    double_param!(
        "gear.driven_bore_radius_m",
        gears.driven_bore_radius_m,
        StartupOnly,
        "Driven gear bore radius for the fillet foundation, m (default: 0.01)"
    ),
    enum_param!(
        "gear.root_model",
        gears.root_model,
        RootModel,
        "fillet_foundation, clamped_at_base",
        StartupOnly,
        "Tooth root model: fillet_foundation (Sainsot 2004) or clamped_at_base (Tian 2004) (default: fillet_foundation)"
    ),
    double_param!(
        "material.youngs_modulus_pa",
        material.youngs_modulus_pa,
        StartupOnly,
        "Young's modulus, Pa (default: 2e11)"
    ),
    double_param!(
        "material.poisson_ratio",
        material.poisson_ratio,
        StartupOnly,
        "Poisson's ratio (default: 0.3)"
    ),
    double_param!(
        "dynamics.driver_mass_kg",
        dynamics.driver_mass_kg,
        StartupOnly,
        "Driver mass, kg (default: 0.4439)"
    ),
    double_param!(
        "dynamics.driven_mass_kg",
        dynamics.driven_mass_kg,
        StartupOnly,
        "Driven gear mass, kg (default: 0.3083)"
    ),
    double_param!(
        "dynamics.driver_inertia_kg_m2",
        dynamics.driver_inertia_kg_m2,
        StartupOnly,
        "Driver polar moment of inertia, kg m^2 (default: 2e-3 as printed in the seed)"
    ),
    double_param!(
        "dynamics.driven_inertia_kg_m2",
        dynamics.driven_inertia_kg_m2,
        StartupOnly,
        "Driven polar moment of inertia, kg m^2 (default: 9.6e-5)"
    ),
    double_param!(
        "dynamics.bearing_stiffness_n_per_m",
        dynamics.bearing_stiffness_n_per_m,
        StartupOnly,
        "Radial bearing stiffness, N/m (default: 6.56e8)"
    ),
    double_param!(
        "dynamics.bearing_damping_n_s_per_m",
        dynamics.bearing_damping_n_s_per_m,
        StartupOnly,
        "Bearing damping, N s/m (default: 1800.0)"
    ),
    double_param!(
        "dynamics.friction_coefficient",
        dynamics.friction_coefficient,
        StartupOnly,
        "Coefficient of friction (default: 0.06)"
    ),
    enum_param!(
        "dynamics.friction_model",
        dynamics.friction_model,
        FrictionModel,
        "per_pair, lumped, none",
        StartupOnly,
        "Friction model: per_pair, lumped or none (default: per_pair)"
    ),
    double_param!(
        "dynamics.mesh_damping_ratio",
        dynamics.mesh_damping_ratio,
        StartupOnly,
        "Mesh damping ratio xi (default: 0.03)"
    ),
    enum_param!(
        "dynamics.driver_torque_mode",
        dynamics.driver_torque_mode,
        DriverTorqueMode,
        "balanced, ideal",
        StartupOnly,
        "Driver torque: balanced (mean torques balance with friction) or ideal (default: balanced)"
    ),
    bool_param!(
        "housing.enabled",
        dynamics.housing.enabled,
        "Model the housing: a rigid casing on mounts with structural modes; false ties the bearings to the ground as in the seed (default: true)"
    ),
    double_param!(
        "housing.mass_kg",
        dynamics.housing.mass_kg,
        StartupOnly,
        "Rigid casing mass, kg (default: 18.5, Luo et al. 2019)"
    ),
    double_param!(
        "housing.mount_stiffness_n_per_m",
        dynamics.housing.mount_stiffness_n_per_m,
        StartupOnly,
        "Mount (bolt) stiffness to the ground, x and y, N/m (default: 2e8, Luo et al. 2019)"
    ),
    double_param!(
        "housing.mount_damping_n_s_per_m",
        dynamics.housing.mount_damping_n_s_per_m,
        StartupOnly,
        "Mount damping, N s/m (default: 2000.0, Luo et al. 2019)"
    ),
    doubles_param!(
        "housing.mode_frequencies_hz",
        dynamics.housing.mode_frequencies_hz,
        "Natural frequency of each housing structural mode, Hz; [] for none (default: [1850.0, 3350.0, 5450.0])"
    ),
    doubles_param!(
        "housing.mode_damping_ratios",
        dynamics.housing.mode_damping_ratios,
        "Damping ratio of each structural mode (default: [0.02, 0.02, 0.025])"
    ),
    doubles_param!(
        "housing.mode_masses_kg",
        dynamics.housing.mode_masses_kg,
        "Modal mass of each structural mode, kg (default: [12.0, 16.0, 20.0])"
    ),
    doubles_param!(
        "housing.mode_shapes",
        dynamics.housing.mode_shapes,
        "Shape values, four per mode: driver bearing x, y, driven bearing x, y (default: [0.14, 0.45, 0.14, 0.36, 0.45, 0.14, -0.36, -0.14, 0.09, 0.45, -0.09, -0.45])"
    ),
    bool_param!(
        "band_limit.enabled",
        dynamics.band_limit.enabled,
        "Band-limited model outputs (simulate's CSV): a Butterworth low-pass integrated with the model; the sensors band-limit their inputs with their own analog filters either way (default: true)"
    ),
    double_param!(
        "band_limit.cutoff_hz",
        dynamics.band_limit.cutoff_hz,
        StartupOnly,
        "Cut-off (-3 dB) of the band-limiting Butterworth low-pass, Hz (default: 5000.0)"
    ),
    count_param!(
        "band_limit.order",
        dynamics.band_limit.order,
        StartupOnly,
        "Order of the band-limiting Butterworth low-pass: 4, 6 or 8 (default: 8)"
    ),
    double_param!(
        "simulation.sample_rate_hz",
        simulation.sample_rate_hz,
        StartupOnly,
        "Output sample rate of the dynamics, Hz, 100..1e8 (default: 20000.0)"
    ),
    double_param!(
        "simulation.settling_time_s",
        simulation.settling_time_s,
        StartupOnly,
        "Simulated time before the first output sample, dropped, s (default: 0.2)"
    ),
    double_param!(
        "simulation.mesh_phase_s",
        simulation.mesh_phase_s,
        StartupOnly,
        "Time after an output instant at which the cracked pair enters contact, s (default: 2.5e-5)"
    ),
    enum_param!(
        "simulation.integrator",
        simulation.integrator,
        IntegratorMode,
        "fast, reference",
        StartupOnly,
        "Integrator: fast (precomputed transition maps) or reference (live split-step RK4) (default: fast)"
    ),
    count_param!(
        "simulation.oversampling",
        simulation.oversampling,
        StartupOnly,
        "RK4 steps per output sample, 1..4096; step = 1/(sample_rate_hz * oversampling) (default: 16)"
    ),
    double_param!(
        "simulation.crack_depth_resolution_m",
        simulation.crack_depth_resolution_m,
        StartupOnly,
        "A scheduled crack depth is applied once it moved this far, m (default: 1e-6)"
    ),
    ParamSpec {
        name: "seed",
        kind: ParamKind::Integer,
        description: "Seed of the sensors' random draws; same seed, same samples (default: 0)",
        mutability: Mutability::StartupOnly,
        get: |c| ParamValue::Integer(c.sensors.seed as i64),
        set: |c, v| {
            let x = v.as_i64().ok_or_else(type_error)?;
            c.sensors.seed = u64::try_from(x).map_err(|_| format!("{x} is negative"))?;
            Ok(())
        },
    },
    sensor_enabled_param!(
        driver,
        "sensor.driver.enabled",
        "The driver-side accelerometer is fitted, at sensor.driver.location (default: true)"
    ),
    sensor_location_param!(
        driver,
        GearSide::Driver,
        "sensor.driver.location",
        "Where the driver-side sensor sits: driver_bearing or driven_bearing (on the housing), driver_gear_body or driven_gear_body (the seed's response) (default: driver_bearing; driver_gear_body with housing.enabled false)"
    ),
    sensor_preset_param!(driver, "sensor.driver.preset"),
    sensor_noise_param!(driver, "sensor.driver.noise_density_mps2_per_sqrt_hz"),
    sensor_mounting_param!(driver, "sensor.driver.mounting"),
    sensor_gravity_param!(driver, "sensor.driver.gravity"),
    sensor_enabled_param!(
        driven,
        "sensor.driven.enabled",
        "The driven-side accelerometer is fitted, at sensor.driven.location (default: false)"
    ),
    sensor_location_param!(
        driven,
        GearSide::Driven,
        "sensor.driven.location",
        "Where the driven-side sensor sits: driver_bearing or driven_bearing (on the housing), driver_gear_body or driven_gear_body (the seed's response) (default: driven_bearing; driven_gear_body with housing.enabled false)"
    ),
    sensor_preset_param!(driven, "sensor.driven.preset"),
    sensor_noise_param!(driven, "sensor.driven.noise_density_mps2_per_sqrt_hz"),
    sensor_mounting_param!(driven, "sensor.driven.mounting"),
    sensor_gravity_param!(driven, "sensor.driven.gravity"),
    count_param!(
        "features.window_revolutions",
        features.window_revolutions,
        StartupOnly,
        "Feature window in revolutions of the cracked gear (default: 32)"
    ),
    ParamSpec {
        name: "features.axis",
        kind: ParamKind::String,
        description: "Sensor axis the features are computed on: x, y or z (default: y)",
        mutability: Mutability::StartupOnly,
        get: |c| ParamValue::String(axis_name(c.features.axis).to_owned()),
        set: |c, v| {
            let text = v.as_str().ok_or_else(type_error)?;
            c.features.axis = match text {
                "x" => Axis::X,
                "y" => Axis::Y,
                "z" => Axis::Z,
                other => return Err(format!("`{other}` is not one of: x, y, z").into()),
            };
            Ok(())
        },
    },
    // Nuisances (docs/design/nuisances.md): seeded, all off by default.
    ParamSpec {
        name: "nuisance.seed",
        kind: ParamKind::Integer,
        description: "Seed of the nuisance draws (speed and load fluctuation, sensor gain and misalignment); datasets derive it from the run seed (default: 0)",
        mutability: Mutability::StartupOnly,
        get: |c| ParamValue::Integer(c.nuisance.seed as i64),
        set: |c, v| {
            let x = v.as_i64().ok_or_else(type_error)?;
            c.nuisance.seed = u64::try_from(x).map_err(|_| format!("{x} is negative"))?;
            Ok(())
        },
    },
    double_param!(
        "nuisance.speed_drift.rms_fraction",
        nuisance.speed_drift.rms_fraction,
        StartupOnly,
        "RMS of the slow driver speed drift, fraction of the scheduled speed; drift + jitter below 0.044 (default: 0.0, off)"
    ),
    double_param!(
        "nuisance.speed_drift.bandwidth_hz",
        nuisance.speed_drift.bandwidth_hz,
        StartupOnly,
        "Bandwidth of the speed drift (flat spectrum up to it), Hz, (0, 1000] (default: 0.5)"
    ),
    double_param!(
        "nuisance.speed_jitter.rms_fraction",
        nuisance.speed_jitter.rms_fraction,
        StartupOnly,
        "RMS of the driver speed jitter, fraction of the scheduled speed (default: 0.0, off)"
    ),
    double_param!(
        "nuisance.speed_jitter.bandwidth_hz",
        nuisance.speed_jitter.bandwidth_hz,
        StartupOnly,
        "Bandwidth of the speed jitter, Hz, (0, 1000] (default: 20.0)"
    ),
    double_param!(
        "nuisance.load_noise.rms_fraction",
        nuisance.load_noise.rms_fraction,
        StartupOnly,
        "RMS of the band-limited load torque noise, fraction of the scheduled load (default: 0.0, off)"
    ),
    double_param!(
        "nuisance.load_noise.bandwidth_hz",
        nuisance.load_noise.bandwidth_hz,
        StartupOnly,
        "Bandwidth of the load noise, Hz, (0, 1000] (default: 10.0)"
    ),
    enum_param!(
        "nuisance.load_ripple.shaft",
        nuisance.load_ripple.shaft,
        GearSide,
        "driver, driven",
        StartupOnly,
        "Shaft whose orders the load ripple follows: driver or driven (default: driven)"
    ),
    doubles_param!(
        "nuisance.load_ripple.orders",
        nuisance.load_ripple.orders,
        "Load ripple orders, cycles per revolution of that shaft, each in (0, 1000] (default: [])"
    ),
    doubles_param!(
        "nuisance.load_ripple.amplitudes_fraction",
        nuisance.load_ripple.amplitudes_fraction,
        "Amplitude of each ripple order, fraction of the load torque (default: [])"
    ),
    doubles_param!(
        "nuisance.load_ripple.phases_deg",
        nuisance.load_ripple.phases_deg,
        "Phase of each ripple order, deg; [] for all 0 (default: [])"
    ),
    double_param!(
        "nuisance.sensor.driver.gain_sigma",
        nuisance.driver_sensor.gain_sigma,
        StartupOnly,
        "Sigma of the driver-side sensor's gain error drawn per run, relative, 0..0.1 (default: 0.0)"
    ),
    double_param!(
        "nuisance.sensor.driver.misalignment_sigma_rad",
        nuisance.driver_sensor.misalignment_sigma_rad,
        StartupOnly,
        "Sigma of each component of the driver-side sensor's misalignment rotation drawn per run, rad, 0..0.05 (default: 0.0)"
    ),
    double_param!(
        "nuisance.sensor.driven.gain_sigma",
        nuisance.driven_sensor.gain_sigma,
        StartupOnly,
        "Sigma of the driven-side sensor's gain error drawn per run, relative, 0..0.1 (default: 0.0)"
    ),
    double_param!(
        "nuisance.sensor.driven.misalignment_sigma_rad",
        nuisance.driven_sensor.misalignment_sigma_rad,
        StartupOnly,
        "Sigma of each component of the driven-side sensor's misalignment rotation drawn per run, rad, 0..0.05 (default: 0.0)"
    ),
    ParamSpec {
        name: "use_sim_time",
        kind: ParamKind::Bool,
        description: "Take time from /clock (default: false)",
        mutability: Mutability::StartupOnly,
        get: |c| ParamValue::Bool(c.node.use_sim_time),
        set: |c, v| {
            c.node.use_sim_time = v.as_bool().ok_or_else(type_error)?;
            Ok(())
        },
    },
];

fn axis_name(axis: Axis) -> &'static str {
    match axis {
        Axis::X => "x",
        Axis::Y => "y",
        Axis::Z => "z",
    }
}

fn mounting_text(mounting: &Mounting) -> String {
    mounting
        .model_to_sensor
        .iter()
        .map(|a| a.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

fn parse_mounting(text: &str) -> Result<Mounting, String> {
    let axes: Vec<SignedAxis> = text
        .split(',')
        .map(|part| part.parse::<SignedAxis>().map_err(|e| e.to_string()))
        .collect::<Result<_, _>>()?;
    let model_to_sensor: [SignedAxis; 3] = axes
        .try_into()
        .map_err(|_| format!("`{text}` must name three axes, e.g. +x,+y,+z"))?;
    let mounting = Mounting { model_to_sensor };
    mounting.validate().map_err(|e| e.to_string())?;
    Ok(mounting)
}

/// Looks a parameter up by name.
pub fn param_spec(name: &str) -> Option<&'static ParamSpec> {
    PARAMETERS.iter().find(|p| p.name == name)
}

impl GearboxConfig {
    /// Reads `params_file` (if any) for node `fully_qualified_name` over the defaults, then
    /// validates.
    pub fn load(
        params_file: Option<&Path>,
        fully_qualified_name: &str,
    ) -> Result<Self, ConfigError> {
        let mut config = Self::default();
        if let Some(path) = params_file {
            for assignment in read_params_file(path, fully_qualified_name)? {
                let source = ValueSource::File {
                    path: path.to_owned(),
                    section: assignment.section.clone(),
                };
                config.apply(&assignment.name, &assignment.value, &source)?;
            }
            config.validate_from(&ValueSource::File {
                path: path.to_owned(),
                section: "(all sections)".into(),
            })?;
        } else {
            config.validate()?;
        }
        Ok(config)
    }

    /// Sets one parameter (type-checked; cross-field checks happen in [`Self::validate`]).
    pub fn apply(
        &mut self,
        name: &str,
        value: &ParamValue,
        source: &ValueSource,
    ) -> Result<(), ConfigError> {
        let spec = param_spec(name).ok_or_else(|| ConfigError::Unknown {
            name: name.to_owned(),
            origin: source.clone(),
            hint: suggestion(name),
        })?;
        spec.set(self, value).map_err(|e| match e {
            SetError::WrongType => ConfigError::WrongType {
                name: name.to_owned(),
                origin: source.clone(),
                expected: spec.kind,
                got: value.clone(),
            },
            SetError::Invalid(reason) => ConfigError::Invalid {
                name: name.to_owned(),
                origin: source.clone(),
                reason,
            },
        })
    }

    /// Applies a run-time change: rejects start-up-only parameters, and validates the result
    /// before it replaces `self` (on error nothing changes).
    pub fn apply_runtime(&mut self, name: &str, value: &ParamValue) -> Result<(), ConfigError> {
        if let Some(spec) = param_spec(name)
            && spec.mutability == Mutability::StartupOnly
        {
            return Err(ConfigError::ReadOnly {
                name: name.to_owned(),
                reason: "geometry and model parameters are fixed after start-up; restart the node with a new params file",
            });
        }
        let mut next = self.clone();
        next.apply(name, value, &ValueSource::Runtime)?;
        next.validate_from(&ValueSource::Runtime)?;
        *self = next;
        Ok(())
    }

    /// The one validation step: ranges, geometry, crack limits.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validate_from(&ValueSource::Configuration)
    }

    /// [`Self::validate`], naming `source` as the origin of a rejected value.
    pub fn validate_from(&self, source: &ValueSource) -> Result<(), ConfigError> {
        let invalid = |name: &str, reason: String| ConfigError::Invalid {
            name: name.to_owned(),
            origin: source.clone(),
            reason,
        };
        let physics = |prefix: &str, e: PhysicsError| match e {
            PhysicsError::OutOfRange {
                field,
                value,
                expected,
            } => invalid(
                &format!("{prefix}{field}"),
                format!("{value} is out of range (expected {expected})"),
            ),
            other => invalid(prefix.trim_end_matches('.'), other.to_string()),
        };
        self.gears.validate().map_err(|e| physics("gear.", e))?;
        self.material
            .validate()
            .map_err(|e| physics("material.", e))?;
        self.dynamics
            .validate()
            .map_err(|e| physics("dynamics.", e))?;
        let named = |prefix: &str, e: PhysicsError| match e {
            PhysicsError::InvalidInput { field, reason } => {
                invalid(&format!("{prefix}{field}"), reason)
            }
            other => physics(prefix, other),
        };
        self.dynamics
            .housing
            .validate()
            .map_err(|e| named("housing.", e))?;
        self.dynamics
            .band_limit
            .validate()
            .map_err(|e| named("band_limit.", e))?;
        self.simulation
            .validate()
            .map_err(|e| physics("simulation.", e))?;
        let geometry = PairGeometry::new(&self.gears).map_err(|e| physics("gear.", e))?;
        let op = &self.operating;
        if !LOAD_TORQUE_NM.contains(op.load_torque_nm) {
            return Err(invalid(
                "load_torque_nm",
                format!("{} N m is outside {LOAD_TORQUE_NM}", op.load_torque_nm),
            ));
        }
        if !DRIVER_SPEED_RPM.contains(op.driver_speed_rpm) {
            return Err(invalid(
                "driver_speed_rpm",
                format!("{} rpm is outside {DRIVER_SPEED_RPM}", op.driver_speed_rpm),
            ));
        }
        let crack = &self.crack;
        if crack.width_profile.is_empty() || crack.width_profile.len() > 64 {
            return Err(invalid(
                "crack.width_profile",
                format!("{} strips; give 1 to 64", crack.width_profile.len()),
            ));
        }
        if let Some(bad) = crack
            .width_profile
            .iter()
            .find(|r| !(r.is_finite() && (0.0..=1.0).contains(*r)))
        {
            return Err(invalid(
                "crack.width_profile",
                format!("relative depth {bad} is outside 0..1"),
            ));
        }
        let checks = [
            (
                "crack_depth_m",
                "crack_angle_deg",
                "crack.tooth",
                crack.gear,
                i64::from(crack.tooth),
                crack.depth_m,
                crack.angle_deg,
            ),
            (
                "crack.second_depth_m",
                "crack.second_angle_deg",
                "crack.second_tooth",
                crack.second_gear,
                crack.second_tooth,
                crack.second_depth_m,
                crack.second_angle_deg,
            ),
        ];
        for (index, (depth_key, angle_key, tooth_key, gear, tooth, depth, angle)) in
            checks.into_iter().enumerate()
        {
            if index == 1 && tooth < 0 {
                if tooth != -1 {
                    return Err(invalid(
                        tooth_key,
                        format!("{tooth}: use -1 for no second crack"),
                    ));
                }
                continue;
            }
            let teeth = geometry.gear(gear).teeth;
            if tooth >= i64::from(teeth) {
                return Err(invalid(
                    tooth_key,
                    format!(
                        "tooth {tooth} does not exist on the {} gear (0..{})",
                        gear.as_str(),
                        teeth - 1
                    ),
                ));
            }
            if !(angle.is_finite() && angle > 0.0 && angle < 90.0) {
                return Err(invalid(
                    angle_key,
                    format!("{angle} deg is outside (0, 90) deg"),
                ));
            }
            let limit = geometry.gear(gear).severed_depth_limit_m(angle);
            if !(depth.is_finite() && depth >= 0.0) {
                return Err(invalid(
                    depth_key,
                    format!("{depth} m is not a non-negative length"),
                ));
            }
            if depth >= limit {
                return Err(invalid(
                    depth_key,
                    format!(
                        "{depth} m severs the tooth: at {angle} deg the model needs a depth below {limit:.6} m"
                    ),
                ));
            }
        }
        for side in [GearSide::Driver, GearSide::Driven] {
            let settings = self.sensors.side(side);
            let location = self.sensor_location(side);
            if settings.enabled && location.on_housing() && !self.dynamics.housing.enabled {
                return Err(invalid(
                    &format!("sensor.{}.location", side.as_str()),
                    format!(
                        "`{}` is on the housing, but housing.enabled is false: use {} or enable the housing",
                        location.as_str(),
                        match side {
                            GearSide::Driver => "driver_gear_body",
                            GearSide::Driven => "driven_gear_body",
                        }
                    ),
                ));
            }
            if settings.enabled {
                settings
                    .accelerometer_config()
                    .validate()
                    .map_err(|e| invalid(&format!("sensor.{}", side.as_str()), e.to_string()))?;
            }
        }
        if self.features.window_revolutions == 0 || self.features.window_revolutions > 10_000 {
            return Err(invalid(
                "features.window_revolutions",
                format!("{} is outside 1..10000", self.features.window_revolutions),
            ));
        }
        if crack.second_tooth >= 0
            && crack.second_gear == crack.gear
            && crack.second_tooth == i64::from(crack.tooth)
        {
            return Err(invalid(
                "crack.second_tooth",
                "the second crack is on the same tooth as the first".into(),
            ));
        }
        let mut cracked = Vec::new();
        if crack.depth_m > 0.0 {
            cracked.push((crack.gear, crack.tooth));
        }
        if crack.second_depth_m > 0.0
            && let Ok(tooth) = u32::try_from(crack.second_tooth)
        {
            cracked.push((crack.second_gear, tooth));
        }
        self.faults
            .validate(&geometry, &cracked)
            .map_err(|(name, reason)| invalid(&name, reason))?;
        self.nuisance
            .validate()
            .map_err(|(name, reason)| invalid(&name, reason))?;
        Ok(())
    }

    /// The accelerometer of `side` as fitted in this run: its settings, with the unit's
    /// installation (gain error, misalignment) drawn from the nuisance seed.
    pub fn accelerometer_config(&self, side: GearSide) -> AccelerometerConfig {
        let mut config = self.sensors.side(side).accelerometer_config();
        config.installation = self.nuisance.installation(side);
        config
    }

    /// Where the sensor of `side` sits: its configured location, else on the housing at that
    /// gear's bearing when the housing is modelled, else on that gear's body (the seed's
    /// response).
    pub fn sensor_location(&self, side: GearSide) -> SensorLocation {
        if let Some(location) = self.sensors.side(side).location {
            return location;
        }
        match (self.dynamics.housing.enabled, side) {
            (true, GearSide::Driver) => SensorLocation::DriverBearing,
            (true, GearSide::Driven) => SensorLocation::DrivenBearing,
            (false, GearSide::Driver) => SensorLocation::DriverGearBody,
            (false, GearSide::Driven) => SensorLocation::DrivenGearBody,
        }
    }

    /// The feature extractor's configuration for a channel sampled at `sample_rate_hz`: the
    /// cracked gear tracked at its nominal shaft rate, `features.window_revolutions` per window.
    pub fn feature_config(&self, sample_rate_hz: f64) -> crate::signal::FeatureConfig {
        let tracked = self.crack.gear;
        let tracked_teeth = self.gears.teeth(tracked);
        crate::signal::FeatureConfig {
            sample_rate_hz,
            tracked_gear_teeth: tracked_teeth,
            other_gear_teeth: self.gears.teeth(tracked.other()),
            nominal_tracked_shaft_frequency_hz: self.operating.mesh_frequency_hz(&self.gears)
                / f64::from(tracked_teeth),
            window_revolutions: self.features.window_revolutions,
            ..crate::signal::FeatureConfig::default()
        }
    }

    /// The constant inputs of this configuration (load torque, crack depth, driver speed).
    pub fn constant_inputs(&self) -> InputSchedule {
        InputSchedule::constant(
            self.operating.load_torque_nm,
            self.crack.depth_m,
            self.operating.driver_speed_rpm,
        )
    }

    /// The dynamics run of this configuration with `schedule` as its inputs (not yet settled).
    pub fn dynamics_simulator(
        &self,
        schedule: InputSchedule,
    ) -> Result<DynamicsSimulator, PhysicsError> {
        let shape = self.crack.to_shape();
        let mut model = LumpedModel::new(
            &self.gears,
            &self.material,
            &shape.cracks_at(schedule.crack_depth_m.value_at(0.0)),
            &self.dynamics,
        )?;
        model.set_faults(&self.faults.to_faults())?;
        model.set_eccentricity(self.faults.eccentricity)?;
        let mut simulator =
            DynamicsSimulator::new(model, self.simulation.clone(), schedule, shape)?;
        let fluctuation = self.nuisance.fluctuation();
        if fluctuation != InputFluctuation::default() {
            simulator.set_fluctuation(fluctuation)?;
        }
        Ok(simulator)
    }

    /// Every parameter with its current value, in declaration order.
    pub fn parameters(&self) -> Vec<(&'static ParamSpec, ParamValue)> {
        PARAMETERS.iter().map(|p| (p, p.get(self))).collect()
    }
}

fn suggestion(name: &str) -> String {
    let best = PARAMETERS
        .iter()
        .map(|p| (strsim::levenshtein(name, p.name), p.name))
        .min();
    match best {
        Some((distance, candidate)) if distance <= 4 => format!(" (did you mean `{candidate}`?)"),
        _ => " (`gearbox_sim params` lists them all)".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sensor_locations_are_parameters_with_their_defaults() {
        let mut config = GearboxConfig::default();
        let get = |c: &GearboxConfig, name: &str| param_spec(name).unwrap().get(c);
        let text = |s: &str| ParamValue::String(s.into());
        // The housing is on by default: the sensors sit on it at the bearings.
        assert_eq!(
            get(&config, "sensor.driver.location"),
            text("driver_bearing")
        );
        assert_eq!(
            get(&config, "sensor.driven.location"),
            text("driven_bearing")
        );
        config.dynamics.housing.enabled = false;
        assert_eq!(
            get(&config, "sensor.driver.location"),
            text("driver_gear_body")
        );
        config
            .apply(
                "sensor.driven.location",
                &text("driver_gear_body"),
                &ValueSource::CommandLine,
            )
            .unwrap();
        assert_eq!(
            config.sensor_location(GearSide::Driven),
            SensorLocation::DriverGearBody
        );
    }

    #[test]
    fn a_bad_sensor_location_names_the_parameter_and_the_choices() {
        let mut config = GearboxConfig::default();
        let err = config
            .apply(
                "sensor.driver.location",
                &ParamValue::String("shaft".into()),
                &ValueSource::CommandLine,
            )
            .unwrap_err()
            .to_string();
        assert!(err.contains("sensor.driver.location"), "{err}");
        assert!(err.contains(SENSOR_LOCATION_NAMES), "{err}");
    }

    #[test]
    fn a_housing_location_needs_the_housing() {
        let mut config = GearboxConfig::default();
        config.dynamics.housing.enabled = true;
        config
            .apply(
                "sensor.driver.location",
                &ParamValue::String("driven_bearing".into()),
                &ValueSource::CommandLine,
            )
            .unwrap();
        config.validate().unwrap();
        config.dynamics.housing.enabled = false;
        let err = config.validate().unwrap_err().to_string();
        assert!(err.contains("sensor.driver.location"), "{err}");
        assert!(err.contains("housing.enabled"), "{err}");
        // A sensor that is not fitted may name any location.
        config.sensors.driver.enabled = false;
        config.validate().unwrap();
    }
}
