//! Parameters of the lumped-parameter dynamic model (docs/design/physics.md section 4; seed Table 3 with
//! the corrections of docs/design/physics.md section 6).

use super::PhysicsError;
use super::analog_filter::{MAX_SENSOR_FILTERS, SensorFilterParams};
use super::housing::{BandLimitParams, HousingParams};

/// How friction enters the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionModel {
    /// Each pair in contact carries its share `k_i / k_m` of the mesh force, with the friction
    /// sign switching at its own pitch point and its own moment arms (default).
    PerPair,
    /// The seed's single-pair rule at all times: sign and arms of the newest pair.
    Lumped,
    /// No friction.
    None,
}

impl FrictionModel {
    /// The name used in parameters.
    pub fn as_str(self) -> &'static str {
        match self {
            FrictionModel::PerPair => "per_pair",
            FrictionModel::Lumped => "lumped",
            FrictionModel::None => "none",
        }
    }

    /// Parses `per_pair`, `lumped` or `none`.
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "per_pair" => Some(FrictionModel::PerPair),
            "lumped" => Some(FrictionModel::Lumped),
            "none" => Some(FrictionModel::None),
            _ => None,
        }
    }
}

/// How the driver torque is chosen for a given load torque.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DriverTorqueMode {
    /// `T_p = F_bar (R_bp - mu <Xp>)` with `F_bar = T_g / (R_bg - mu <Xg>)`: the mean torques
    /// balance including friction, so the rigid-body rotation does not drift (default).
    Balanced,
    /// `T_p = T_g R_bp / R_bg`, friction ignored.
    Ideal,
}

impl DriverTorqueMode {
    /// The name used in parameters.
    pub fn as_str(self) -> &'static str {
        match self {
            DriverTorqueMode::Balanced => "balanced",
            DriverTorqueMode::Ideal => "ideal",
        }
    }

    /// Parses `balanced` or `ideal`.
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "balanced" => Some(DriverTorqueMode::Balanced),
            "ideal" => Some(DriverTorqueMode::Ideal),
            _ => None,
        }
    }
}

/// Masses, supports, friction and damping of the 6-DOF model.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DynamicsParams {
    /// Driver mass in kg (default: 0.4439, seed Table 3).
    pub driver_mass_kg: f64,
    /// Driven gear mass in kg (default: 0.3083, seed Table 3).
    pub driven_mass_kg: f64,
    /// Driver polar moment of inertia in kg m^2 (default: 2e-3 as printed in seed Table 3,
    /// although a solid steel disc of this size has 1.998e-4; see docs/design/physics.md section 6).
    pub driver_inertia_kg_m2: f64,
    /// Driven gear polar moment of inertia in kg m^2 (default: 0.96e-4, seed Table 3).
    pub driven_inertia_kg_m2: f64,
    /// Radial bearing stiffness in N/m, both gears, x and y (default: 6.56e8, the value of
    /// Wu et al. 2008 / Chen & Shao 2011; the seed prints 6.56e9).
    pub bearing_stiffness_n_per_m: f64,
    /// Bearing damping in N s/m (default: 1.8e3, seed Table 3).
    pub bearing_damping_n_s_per_m: f64,
    /// Coefficient of friction mu (default: 0.06, seed Table 3).
    pub friction_coefficient: f64,
    /// Friction model (default: per_pair).
    pub friction_model: FrictionModel,
    /// Mesh damping ratio xi of the corrected seed Eq. 18 (default: 0.03).
    pub mesh_damping_ratio: f64,
    /// Driver torque rule (default: balanced).
    pub driver_torque_mode: DriverTorqueMode,
    /// The housing the bearings sit in (parameters `housing.*`; default: a Luo et al. 2019
    /// casing with three structural modes, see [`HousingParams`]).
    pub housing: HousingParams,
    /// The band-limiting filter of the model's outputs (parameters `band_limit.*`; default:
    /// 8th-order Butterworth at 5 kHz, see [`BandLimitParams`]).
    pub band_limit: BandLimitParams,
    /// The analog anti-alias filters of the fitted sensors, modelled in the state (not a
    /// parameter of its own: the engine fills it from the sensors' configuration; default
    /// none).
    #[serde(skip)]
    pub sensor_filters: Vec<SensorFilterParams>,
}

impl Default for DynamicsParams {
    fn default() -> Self {
        Self {
            driver_mass_kg: 0.4439,
            driven_mass_kg: 0.3083,
            driver_inertia_kg_m2: 2e-3,
            driven_inertia_kg_m2: 0.96e-4,
            bearing_stiffness_n_per_m: 6.56e8,
            bearing_damping_n_s_per_m: 1.8e3,
            friction_coefficient: 0.06,
            friction_model: FrictionModel::PerPair,
            mesh_damping_ratio: 0.03,
            driver_torque_mode: DriverTorqueMode::Balanced,
            housing: HousingParams::default(),
            band_limit: BandLimitParams::default(),
            sensor_filters: Vec::new(),
        }
    }
}

impl DynamicsParams {
    /// The default model with the housing and the band-limited outputs on (as by default).
    pub fn with_housing() -> Self {
        Self {
            housing: HousingParams::modelled(),
            band_limit: BandLimitParams::modelled(),
            ..Self::default()
        }
    }

    /// The seed's 6-DOF model as it was before the housing: bearings to the ground, no
    /// band-limiting filter states (outputs bit-for-bit those of that model).
    pub fn seed_model() -> Self {
        Self {
            housing: HousingParams::disabled(),
            band_limit: BandLimitParams::disabled(),
            ..Self::default()
        }
    }

    /// Checks the sensor filters: each valid, at most [`MAX_SENSOR_FILTERS`], on the housing
    /// only when there is one.
    pub fn validate_sensor_filters(&self) -> Result<(), PhysicsError> {
        if self.sensor_filters.len() > MAX_SENSOR_FILTERS {
            return Err(PhysicsError::InvalidInput {
                field: "sensor_filters",
                reason: format!(
                    "{} sensor filters; the model carries at most {MAX_SENSOR_FILTERS}",
                    self.sensor_filters.len()
                ),
            });
        }
        for filter in &self.sensor_filters {
            filter.validate()?;
            if filter.location.on_housing() && !self.housing.enabled {
                return Err(PhysicsError::InvalidInput {
                    field: "location",
                    reason: format!(
                        "a sensor at {} needs the housing (housing.enabled is false)",
                        filter.location.as_str()
                    ),
                });
            }
        }
        Ok(())
    }

    /// Checks ranges (the housing and band-limit parameters have their own `validate`).
    pub fn validate(&self) -> Result<(), PhysicsError> {
        let checks: [(&'static str, f64, f64, f64, &'static str); 8] = [
            (
                "driver_mass_kg",
                self.driver_mass_kg,
                1e-4,
                1e4,
                "1e-4..1e4 kg",
            ),
            (
                "driven_mass_kg",
                self.driven_mass_kg,
                1e-4,
                1e4,
                "1e-4..1e4 kg",
            ),
            (
                "driver_inertia_kg_m2",
                self.driver_inertia_kg_m2,
                1e-9,
                1e3,
                "1e-9..1e3 kg m^2",
            ),
            (
                "driven_inertia_kg_m2",
                self.driven_inertia_kg_m2,
                1e-9,
                1e3,
                "1e-9..1e3 kg m^2",
            ),
            (
                "bearing_stiffness_n_per_m",
                self.bearing_stiffness_n_per_m,
                1e3,
                1e13,
                "1e3..1e13 N/m",
            ),
            (
                "bearing_damping_n_s_per_m",
                self.bearing_damping_n_s_per_m,
                0.0,
                1e8,
                "0..1e8 N s/m",
            ),
            (
                "friction_coefficient",
                self.friction_coefficient,
                0.0,
                0.5,
                "0..0.5",
            ),
            (
                "mesh_damping_ratio",
                self.mesh_damping_ratio,
                0.0,
                0.5,
                "0..0.5",
            ),
        ];
        for (field, value, min, max, expected) in checks {
            if !(value.is_finite() && value >= min && value <= max) {
                return Err(PhysicsError::OutOfRange {
                    field,
                    value,
                    expected,
                });
            }
        }
        Ok(())
    }
}
