//! The gearbox housing and the band-limiting filter (docs/design/physics.md section 8).
//!
//! **Rigid housing.** One casing mass `m_h` (translations x, y in the frame of the gear
//! centres: y along the line of action, x along the sliding direction; no rotation) on mounts
//! `k_f, c_f` to the ground; each gear's bearing ties it to the housing with
//! `k_b (x_i - x_h) + c_b (x_i' - x_h')` (Luo et al. 2019, MSSP 119):
//!
//! ```text
//! m_h x_h'' = k_b (x_p - x_h) + c_b (x_p' - x_h') + k_b (x_g - x_h) + c_b (x_g' - x_h')
//!             - k_f x_h - c_f x_h'                                     (same in y)
//! ```
//!
//! **Structural modes** (one-way: driven by the bearing forces on the housing, no reaction on
//! the gears). Mode r with natural frequency `w_r`, damping ratio `zeta_r`, modal mass `m_r` and
//! shape values `phi_r` at each [`SensorLocation`] and axis:
//! `q_r'' + 2 zeta_r w_r q_r' + w_r^2 q_r = sum_b phi_rb F_b / m_r`; the housing displacement
//! at location s and axis a is `x_h,a + sum_r phi_r,sa q_r`. This is modal superposition with
//! the accelerance `H_sb(w) = sum_r -w^2 phi_rs phi_rb / (m_r (w_r^2 - w^2 + 2 j zeta_r w_r w))`.
//!
//! **Band-limiting.** A Butterworth low-pass of even order (cascaded second-order sections,
//! unity DC gain) acts on each displacement that is output (gear centres, rigid housing, each
//! mode). Its states join the linear model state, so the split-step RK4 and the fast maps
//! integrate it exactly through the stiffness jumps. With order >= 4 the filtered displacement's
//! second derivative is a function of the filter states alone, and since the filter is linear
//! and time-invariant it equals the filtered acceleration: one filter gives the band-limited
//! displacement, velocity and acceleration of a coordinate.

use super::PhysicsError;

/// Where on the gearbox a quantity is taken (or a sensor sits).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorLocation {
    /// On the housing at the driver's bearing.
    DriverBearing,
    /// On the housing at the driven gear's bearing.
    DrivenBearing,
    /// On the driver's gear body (the seed paper's response; not a place a real sensor sits).
    DriverGearBody,
    /// On the driven gear's body.
    DrivenGearBody,
}

impl SensorLocation {
    /// Every location, in index order.
    pub const ALL: [SensorLocation; 4] = [
        SensorLocation::DriverBearing,
        SensorLocation::DrivenBearing,
        SensorLocation::DriverGearBody,
        SensorLocation::DrivenGearBody,
    ];

    /// The name used in parameters.
    pub fn as_str(self) -> &'static str {
        match self {
            SensorLocation::DriverBearing => "driver_bearing",
            SensorLocation::DrivenBearing => "driven_bearing",
            SensorLocation::DriverGearBody => "driver_gear_body",
            SensorLocation::DrivenGearBody => "driven_gear_body",
        }
    }

    /// Parses `driver_bearing`, `driven_bearing`, `driver_gear_body` or `driven_gear_body`.
    pub fn parse(text: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.as_str() == text)
    }

    /// Whether the location is on the housing.
    pub fn on_housing(self) -> bool {
        matches!(
            self,
            SensorLocation::DriverBearing | SensorLocation::DrivenBearing
        )
    }

    /// Index 0 (driver bearing) or 1 (driven bearing) of a housing location.
    pub fn housing_index(self) -> Option<usize> {
        match self {
            SensorLocation::DriverBearing => Some(0),
            SensorLocation::DrivenBearing => Some(1),
            _ => None,
        }
    }
}

/// One structural mode of the housing.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HousingMode {
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Damping ratio zeta.
    pub damping_ratio: f64,
    /// Modal mass for the shape values below, kg.
    pub modal_mass_kg: f64,
    /// Shape values (dimensionless) at `[driver bearing x, driver bearing y, driven bearing x,
    /// driven bearing y]`: both the participation of each bearing force and the motion at each
    /// sensor location (the sensors sit at the bearings).
    pub shape: [f64; 4],
}

/// The housing: rigid casing on mounts plus structural modes (module docs).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HousingParams {
    /// Whether the housing is modelled; false ties the bearings to the ground (the seed's
    /// model, exactly) (default: true).
    pub enabled: bool,
    /// Casing mass, kg (default: 18.5, Luo et al. 2019 MSSP 119).
    pub mass_kg: f64,
    /// Mount (bolt) stiffness to the ground, x and y, N/m (default: 2e8, Luo et al. 2019).
    pub mount_stiffness_n_per_m: f64,
    /// Mount damping, N s/m (default: 2000, Luo et al. 2019).
    pub mount_damping_n_s_per_m: f64,
    /// Natural frequency of each structural mode, Hz (default: [1850, 3350, 5450], chosen in
    /// docs/design/physics.md section 8: no sourced panel-mode values exist for a small test
    /// gearbox). All `mode_*` lists have one entry per mode (shapes four); `[]` = no modes.
    pub mode_frequencies_hz: Vec<f64>,
    /// Damping ratio of each mode (default: [0.02, 0.02, 0.025]).
    pub mode_damping_ratios: Vec<f64>,
    /// Modal mass of each mode for its shape values, kg (default: [12, 16, 20]).
    pub mode_masses_kg: Vec<f64>,
    /// Shape values, four per mode: driver bearing x, y, driven bearing x, y (default:
    /// [0.14, 0.45, 0.14, 0.36,  0.45, 0.14, -0.36, -0.14,  0.09, 0.45, -0.09, -0.45]).
    pub mode_shapes: Vec<f64>,
}

impl Default for HousingParams {
    fn default() -> Self {
        Self {
            enabled: true,
            mass_kg: 18.5,
            mount_stiffness_n_per_m: 2e8,
            mount_damping_n_s_per_m: 2000.0,
            mode_frequencies_hz: Vec::new(),
            mode_damping_ratios: Vec::new(),
            mode_masses_kg: Vec::new(),
            mode_shapes: Vec::new(),
        }
        .with_modes(&default_modes())
    }
}

/// The default structural modes (reasoning in docs/design/physics.md section 8).
pub fn default_modes() -> Vec<HousingMode> {
    vec![
        HousingMode {
            frequency_hz: 1850.0,
            damping_ratio: 0.02,
            modal_mass_kg: 12.0,
            shape: [0.14, 0.45, 0.14, 0.36],
        },
        HousingMode {
            frequency_hz: 3350.0,
            damping_ratio: 0.02,
            modal_mass_kg: 16.0,
            shape: [0.45, 0.14, -0.36, -0.14],
        },
        HousingMode {
            frequency_hz: 5450.0,
            damping_ratio: 0.025,
            modal_mass_kg: 20.0,
            shape: [0.09, 0.45, -0.09, -0.45],
        },
    ]
}

/// Most structural modes a housing may have.
pub const MAX_MODES: usize = 16;

impl HousingParams {
    /// These parameters with `modes` as the structural modes.
    pub fn with_modes(mut self, modes: &[HousingMode]) -> Self {
        self.mode_frequencies_hz = modes.iter().map(|m| m.frequency_hz).collect();
        self.mode_damping_ratios = modes.iter().map(|m| m.damping_ratio).collect();
        self.mode_masses_kg = modes.iter().map(|m| m.modal_mass_kg).collect();
        self.mode_shapes = modes.iter().flat_map(|m| m.shape).collect();
        self
    }

    /// The structural modes (call [`Self::validate`] first: the lists must agree in length).
    pub fn modes(&self) -> Vec<HousingMode> {
        (0..self.mode_frequencies_hz.len())
            .map(|r| HousingMode {
                frequency_hz: self.mode_frequencies_hz[r],
                damping_ratio: self.mode_damping_ratios.get(r).copied().unwrap_or(0.0),
                modal_mass_kg: self.mode_masses_kg.get(r).copied().unwrap_or(1.0),
                shape: std::array::from_fn(|k| {
                    self.mode_shapes.get(4 * r + k).copied().unwrap_or(0.0)
                }),
            })
            .collect()
    }

    /// The default housing, modelled (`housing.enabled: true`).
    pub fn modelled() -> Self {
        Self {
            enabled: true,
            ..Self::default()
        }
    }

    /// The seed's model: bearings to the ground, no housing.
    pub fn disabled() -> Self {
        Self {
            enabled: false,
            ..Self::default()
        }
    }

    /// Checks ranges (names as in the parameter registry, after `housing.`).
    pub fn validate(&self) -> Result<(), PhysicsError> {
        let checks: [(&'static str, f64, f64, f64, &'static str); 3] = [
            ("mass_kg", self.mass_kg, 1e-3, 1e9, "1e-3..1e9 kg"),
            (
                "mount_stiffness_n_per_m",
                self.mount_stiffness_n_per_m,
                0.0,
                1e14,
                "0..1e14 N/m",
            ),
            (
                "mount_damping_n_s_per_m",
                self.mount_damping_n_s_per_m,
                0.0,
                1e9,
                "0..1e9 N s/m",
            ),
        ];
        range_checks(&checks)?;
        let count = self.mode_frequencies_hz.len();
        if count > MAX_MODES {
            return Err(PhysicsError::OutOfRange {
                field: "mode_frequencies_hz",
                value: count as f64,
                expected: "at most 16 modes",
            });
        }
        for (field, len, per_mode) in [
            ("mode_damping_ratios", self.mode_damping_ratios.len(), 1),
            ("mode_masses_kg", self.mode_masses_kg.len(), 1),
            ("mode_shapes", self.mode_shapes.len(), 4),
        ] {
            if len != per_mode * count {
                return Err(PhysicsError::InvalidInput {
                    field,
                    reason: format!(
                        "{len} values for {count} modes (housing.mode_frequencies_hz has {count} entries; give {} values)",
                        per_mode * count
                    ),
                });
            }
        }
        for mode in &self.modes() {
            range_checks(&[
                (
                    "mode_frequencies_hz",
                    mode.frequency_hz,
                    1.0,
                    1e6,
                    "1..1e6 Hz",
                ),
                ("mode_damping_ratios", mode.damping_ratio, 0.0, 1.0, "0..1"),
                (
                    "mode_masses_kg",
                    mode.modal_mass_kg,
                    1e-4,
                    1e9,
                    "1e-4..1e9 kg",
                ),
            ])?;
            for value in mode.shape {
                range_checks(&[("mode_shapes", value, -1e3, 1e3, "-1e3..1e3")])?;
            }
        }
        Ok(())
    }
}

/// The band-limiting low-pass of the model's outputs (module docs).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BandLimitParams {
    /// Whether band-limited model outputs are computed (their filter states join the model
    /// state); the sensors band-limit their own inputs with their analog anti-alias filters
    /// either way (default: true).
    pub enabled: bool,
    /// -3 dB cut-off of the Butterworth low-pass, Hz (default: 5000: a quarter of the default
    /// 20 kHz output rate, so that content folding onto the band from near the output rate is
    /// attenuated by the filter's stopband; reasoning in docs/design/physics.md section 8).
    pub cutoff_hz: f64,
    /// Filter order, even, 4..=8 (default: 8).
    pub order: u32,
}

impl Default for BandLimitParams {
    fn default() -> Self {
        Self {
            enabled: true,
            cutoff_hz: 5000.0,
            order: 8,
        }
    }
}

impl BandLimitParams {
    /// The default band-limiting filter, on (`band_limit.enabled: true`).
    pub fn modelled() -> Self {
        Self {
            enabled: true,
            ..Self::default()
        }
    }

    /// No band-limited outputs.
    pub fn disabled() -> Self {
        Self {
            enabled: false,
            ..Self::default()
        }
    }

    /// Checks ranges (names as in the parameter registry, after `band_limit.`).
    pub fn validate(&self) -> Result<(), PhysicsError> {
        range_checks(&[("cutoff_hz", self.cutoff_hz, 1.0, 1e7, "1..1e7 Hz")])?;
        if !matches!(self.order, 4 | 6 | 8) {
            return Err(PhysicsError::OutOfRange {
                field: "order",
                value: f64::from(self.order),
                expected: "4, 6 or 8",
            });
        }
        Ok(())
    }

    /// Damping ratios of the second-order sections of the Butterworth filter:
    /// `cos(pi (2k - 1) / (2n))`, k = 1..n/2.
    pub fn section_damping_ratios(&self) -> Vec<f64> {
        let n = self.order as usize;
        (1..=n / 2)
            .map(|k| (std::f64::consts::PI * (2 * k - 1) as f64 / (2 * n) as f64).cos())
            .collect()
    }

    /// The filter's gain |H(j w)| at `frequency_hz`: `1 / sqrt(1 + (f / f_c)^(2n))`.
    pub fn gain_at(&self, frequency_hz: f64) -> f64 {
        1.0 / (1.0 + (frequency_hz / self.cutoff_hz).powi(2 * self.order as i32)).sqrt()
    }
}

fn range_checks(
    checks: &[(&'static str, f64, f64, f64, &'static str)],
) -> Result<(), PhysicsError> {
    for &(field, value, min, max, expected) in checks {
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
