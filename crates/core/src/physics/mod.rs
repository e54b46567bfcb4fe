//! The pure physics core: involute geometry, tooth compliances, the time-varying mesh
//! stiffness of a cracked spur gear pair, and the lumped-parameter dynamics.
//!
//! Nothing here reads files, clocks or the network: every function takes its parameters.
//! Formulas and model choices: `docs/design/physics.md` (the seed paper's corrected formula set).

pub mod analog_filter;
pub mod compliance;
pub mod dynamics_params;
pub mod eccentricity;
pub mod fault_label;
pub mod fluctuation;
pub mod housing;
pub mod inputs;
pub mod integrator;
pub mod involute;
pub mod lumped_model;
pub mod mesh_stiffness;
pub mod off_grid;
pub mod params;
pub mod simulator;
pub mod stiffness_table;
pub mod tooth_fault;
pub mod transition;

pub use analog_filter::{MAX_SENSOR_FILTERS, SensorFilterParams, quintic_hermite};
pub use compliance::Quadrature;
pub use dynamics_params::{DriverTorqueMode, DynamicsParams, FrictionModel};
pub use eccentricity::{Eccentricity, TransmissionError};
pub use fault_label::{FAULT_KINDS, FaultLabel, active_fault_labels};
pub use fluctuation::{
    BandLimitedNoise, InputFluctuation, LoadRipple, NOISE_COMPONENTS, NuisanceStream, nuisance_rng,
};
pub use housing::{BandLimitParams, HousingMode, HousingParams, SensorLocation};
pub use inputs::{
    CRACK_DEPTH_M, DRIVER_SPEED_RPM, InputRange, InputSchedule, LOAD_TORQUE_NM, Profile,
};
pub use integrator::{SampleSpan, SplitStepRk4};
pub use involute::{GearGeometry, PairGeometry};
pub use lumped_model::{LumpedModel, MeshCoefficients, State};
pub use mesh_stiffness::{MeshContact, MeshStiffness, PairStiffness, ToothStiffness};
pub use off_grid::{OffGridClock, OffGridSample};
pub use params::{GearPairParams, GearSide, MaterialParams, RootModel, ToothCrack};
pub use simulator::{
    CrackShape, DynamicsSample, DynamicsSimulator, FastModeStatus, IntegratorMode, SimulationParams,
};
pub use tooth_fault::{Chip, FaultKind, Pitting, Spall, ToothFault};
pub use transition::TransitionTable;

/// Errors of the physics layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PhysicsError {
    /// A parameter is outside its valid range.
    #[error("{field} = {value} is out of range (expected {expected})")]
    OutOfRange {
        /// The parameter's name.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// What is accepted.
        expected: &'static str,
    },
    /// The parameters do not describe a working gear pair.
    #[error("invalid gear geometry: {0}")]
    Geometry(String),
    /// A crack specification is invalid.
    #[error("invalid crack: {0}")]
    InvalidCrack(String),
    /// A fault other than a crack (spall, pitting, chip, missing tooth) is invalid.
    #[error("invalid fault: {0}")]
    InvalidFault(String),
    /// A run-time input (profile or setter value) is not acceptable.
    #[error("input {field}: {reason}")]
    InvalidInput {
        /// The input's name.
        field: &'static str,
        /// Why.
        reason: String,
    },
    /// The crack would sever the tooth (the remaining ligament under the tip load vanishes).
    #[error(
        "crack depth {depth_m} m at {angle_deg} deg severs the tooth: the model needs depth < {limit_m:.6} m (remaining ligament under the tip load must stay positive)"
    )]
    CrackTooDeep {
        /// The rejected depth.
        depth_m: f64,
        /// The limit at this angle (exclusive).
        limit_m: f64,
        /// The crack angle.
        angle_deg: f64,
    },
}
