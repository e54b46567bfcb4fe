//! The accelerometer configuration.

use super::STANDARD_GRAVITY_MPS2;
use super::axes::{Mounting, SignedAxis};
use super::error::SensorError;
use super::filter::{ButterworthLowPass, MAX_FILTER_ORDER};
use super::noise::white_noise_sigma_mps2;
use super::presets::SensorPreset;

/// Smallest supported resolution, bits.
pub const MIN_RESOLUTION_BITS: u32 = 2;
/// Largest supported resolution, bits.
pub const MAX_RESOLUTION_BITS: u32 = 32;

/// Gravity as the sensor sees it. Following REP-145 the output is specific force: a sensor at
/// rest reads `+magnitude` along the axis that points up (z up: +9.80665 m/s^2 on z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GravityConfig {
    /// Add gravity to the readings (default: true).
    pub enabled: bool,
    /// Magnitude of gravity, m/s^2 (default: 9.80665, standard gravity).
    pub magnitude_mps2: f64,
    /// The signed sensor axis that points up; it reads `+magnitude_mps2` at rest
    /// (default: +z).
    pub up_axis: SignedAxis,
}

impl Default for GravityConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            magnitude_mps2: STANDARD_GRAVITY_MPS2,
            up_axis: SignedAxis::PLUS_Z,
        }
    }
}

impl GravityConfig {
    /// The reading at rest on the sensor axes, m/s^2 (zero when disabled).
    pub fn reading_at_rest_mps2(&self) -> [f64; 3] {
        if !self.enabled {
            return [0.0; 3];
        }
        self.up_axis.unit_vector().map(|u| u * self.magnitude_mps2)
    }
}

/// How one unit differs from the nominal sensor on its nominal mounting: a sensitivity (gain)
/// error and a small rotation of its axes. The reading becomes `gain R(rotation) a` for the
/// acceleration `a` on the nominal sensor axes (gravity included: a tilted sensor sees gravity
/// tilted), before the offsets, noise and the ADC (docs/design/nuisances.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Installation {
    /// Sensitivity relative to the datasheet's, > 0 (default: 1.0).
    pub gain: f64,
    /// Rotation vector (axis x angle) of the sensor's axes from their nominal directions, on the
    /// nominal sensor axes, rad, each component within +-0.5 (default: [0, 0, 0]).
    pub misalignment_rad: [f64; 3],
}

impl Default for Installation {
    fn default() -> Self {
        Self {
            gain: 1.0,
            misalignment_rad: [0.0; 3],
        }
    }
}

impl Installation {
    /// Whether the unit reads exactly as the nominal sensor (then the chain skips this step,
    /// so that the default is bit-identical to a chain without it).
    pub fn is_nominal(&self) -> bool {
        *self == Self::default()
    }

    /// Matrix `gain R` (row = actual sensor axis, column = nominal sensor axis); `R` rotates
    /// vectors by `-misalignment_rad`, which is how a vector fixed in space looks from axes
    /// rotated by `+misalignment_rad`.
    pub fn matrix(&self) -> [[f64; 3]; 3] {
        let [x, y, z] = self.misalignment_rad;
        let axes_rotation = nalgebra::Rotation3::from_scaled_axis(nalgebra::Vector3::new(x, y, z));
        let m = axes_rotation.inverse().into_inner() * self.gain;
        std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
    }

    /// `gain R a`.
    #[inline]
    pub fn apply(matrix: &[[f64; 3]; 3], a: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|r| matrix[r][0] * a[0] + matrix[r][1] * a[1] + matrix[r][2] * a[2])
    }

    /// Checks the gain (finite, positive) and the rotation (finite, each within +-0.5 rad:
    /// a misalignment, not a remounting).
    pub fn validate(&self) -> Result<(), SensorError> {
        positive("installation.gain", self.gain)?;
        if let Some(bad) = self
            .misalignment_rad
            .iter()
            .find(|r| !(r.is_finite() && r.abs() <= 0.5))
        {
            return Err(SensorError::Misalignment {
                field: "installation.misalignment_rad",
                value: *bad,
            });
        }
        Ok(())
    }
}

/// Configuration of one accelerometer. [`AccelerometerConfig::from_preset`] fills every field
/// from a datasheet preset; the defaults are those of the IIS3DWB preset.
#[derive(Debug, Clone, PartialEq)]
pub struct AccelerometerConfig {
    /// Whether this sensor produces output; a disabled sensor emits nothing (default: true).
    pub enabled: bool,
    /// The preset the other fields were filled from; it also limits `full_scale_g` to the
    /// part's selectable ranges. Changing it alone changes no other field (default: iis3dwb).
    pub preset: SensorPreset,
    /// Output data rate, Hz (default: 80000 / 3, the IIS3DWB ODR of 26.667 kHz).
    pub output_rate_hz: f64,
    /// -3 dB bandwidth, Hz: the corner of the anti-alias Butterworth and the bandwidth of the
    /// white noise (default: 6300.0).
    pub bandwidth_hz: f64,
    /// White-noise density, m/s^2/sqrt(Hz) (default: 75e-6 x 9.80665, i.e. 75 ug/sqrt(Hz)).
    pub noise_density_mps2_per_sqrt_hz: f64,
    /// Full-scale range, +-g; readings beyond are clamped and counted; `None` = no saturation
    /// (default: Some(16.0)).
    pub full_scale_g: Option<f64>,
    /// Output resolution over the full-scale range, bits; `LSB = 2 x full scale / 2^bits`;
    /// `None` = no quantisation (default: Some(16)).
    pub resolution_bits: Option<u32>,
    /// Standard deviation of the constant bias, drawn once per run and axis, m/s^2
    /// (default: 0.196 = 20 mg, an assumption).
    pub constant_bias_sigma_mps2: f64,
    /// Stationary standard deviation of the Gauss-Markov bias, m/s^2
    /// (default: 0.0049 = 0.5 mg, an assumption).
    pub dynamic_bias_sigma_mps2: f64,
    /// Correlation time of the Gauss-Markov bias, s; `phi = exp(-dt / tau)` with
    /// `dt = 1 / output_rate_hz` (default: 100.0).
    pub dynamic_bias_tau_s: f64,
    /// Gravity on the up axis (default: enabled, 9.80665 m/s^2 on +z).
    pub gravity: GravityConfig,
    /// Mapping of model axes to sensor axes (default: identity).
    pub mounting: Mounting,
    /// This unit's sensitivity error and its small misalignment on the pad, applied after
    /// `mounting` (default: gain 1, no misalignment).
    pub installation: Installation,
    /// Order of the anti-alias Butterworth, 1..=16 (default: 4; the ideal preset uses 8).
    pub filter_order: usize,
}

impl Default for AccelerometerConfig {
    fn default() -> Self {
        Self::from_preset(SensorPreset::default())
    }
}

impl AccelerometerConfig {
    /// All fields from `preset`'s datasheet numbers; gravity on +z if the part senses it,
    /// identity mounting.
    pub fn from_preset(preset: SensorPreset) -> Self {
        let sheet = preset.datasheet();
        let mg = 1e-3 * STANDARD_GRAVITY_MPS2;
        Self {
            enabled: true,
            preset,
            output_rate_hz: sheet.output_rate_hz,
            bandwidth_hz: sheet.bandwidth_hz,
            noise_density_mps2_per_sqrt_hz: sheet.noise_density_ug_per_sqrt_hz
                * 1e-6
                * STANDARD_GRAVITY_MPS2,
            full_scale_g: sheet.full_scale_g,
            resolution_bits: sheet.resolution_bits,
            constant_bias_sigma_mps2: sheet.constant_bias_sigma_mg * mg,
            dynamic_bias_sigma_mps2: sheet.dynamic_bias_sigma_mg * mg,
            dynamic_bias_tau_s: sheet.dynamic_bias_tau_s,
            gravity: GravityConfig {
                enabled: sheet.senses_gravity,
                ..GravityConfig::default()
            },
            mounting: Mounting::default(),
            installation: Installation::default(),
            filter_order: sheet.filter_order,
        }
    }

    /// Per-sample white-noise sigma, m/s^2: noise density x sqrt(bandwidth)
    /// (IIS3DWB: 75 ug x sqrt(6300 Hz) = 6 mg = 0.058 m/s^2). Its square goes on the IMU
    /// covariance diagonal.
    pub fn noise_sigma_mps2(&self) -> f64 {
        white_noise_sigma_mps2(self.noise_density_mps2_per_sqrt_hz, self.bandwidth_hz)
    }

    /// Full scale, m/s^2, if saturating.
    pub fn full_scale_mps2(&self) -> Option<f64> {
        self.full_scale_g.map(|g| g * STANDARD_GRAVITY_MPS2)
    }

    /// Quantisation step, m/s^2, if quantising.
    pub fn lsb_mps2(&self) -> Option<f64> {
        match (self.full_scale_mps2(), self.resolution_bits) {
            (Some(fs), Some(bits)) => Some(2.0 * fs / 2f64.powi(bits as i32)),
            _ => None,
        }
    }

    /// Checks every field on its own (the internal rate is checked by
    /// [`Accelerometer::new`](super::Accelerometer::new)).
    pub fn validate(&self) -> Result<(), SensorError> {
        positive("output_rate_hz", self.output_rate_hz)?;
        positive("bandwidth_hz", self.bandwidth_hz)?;
        non_negative(
            "noise_density_mps2_per_sqrt_hz",
            self.noise_density_mps2_per_sqrt_hz,
        )?;
        if let Some(full_scale_g) = self.full_scale_g {
            positive("full_scale_g", full_scale_g)?;
            let allowed_g = self.preset.datasheet().selectable_full_scales_g;
            if !allowed_g.is_empty() && !allowed_g.contains(&full_scale_g) {
                return Err(SensorError::FullScaleNotSelectable {
                    preset: self.preset.name(),
                    full_scale_g,
                    allowed_g,
                });
            }
        }
        if let Some(bits) = self.resolution_bits {
            if !(MIN_RESOLUTION_BITS..=MAX_RESOLUTION_BITS).contains(&bits) {
                return Err(SensorError::ResolutionBits {
                    bits,
                    min: MIN_RESOLUTION_BITS,
                    max: MAX_RESOLUTION_BITS,
                });
            }
            if self.full_scale_g.is_none() {
                return Err(SensorError::QuantisationWithoutRange { bits });
            }
        }
        non_negative("constant_bias_sigma_mps2", self.constant_bias_sigma_mps2)?;
        non_negative("dynamic_bias_sigma_mps2", self.dynamic_bias_sigma_mps2)?;
        positive("dynamic_bias_tau_s", self.dynamic_bias_tau_s)?;
        non_negative("gravity.magnitude_mps2", self.gravity.magnitude_mps2)?;
        self.mounting.validate()?;
        self.installation.validate()?;
        if self.filter_order == 0 || self.filter_order > MAX_FILTER_ORDER {
            return Err(SensorError::FilterOrder {
                field: "filter_order",
                order: self.filter_order,
                max: MAX_FILTER_ORDER,
            });
        }
        Ok(())
    }

    /// The anti-alias filter this config gives on a grid of `internal_rate_hz`.
    pub fn anti_alias_filter(
        &self,
        internal_rate_hz: f64,
    ) -> Result<ButterworthLowPass, SensorError> {
        ButterworthLowPass::design(
            self.filter_order,
            self.bandwidth_hz,
            internal_rate_hz,
            "bandwidth_hz",
        )
    }
}

fn positive(field: &'static str, value: f64) -> Result<(), SensorError> {
    super::resample::positive(field, value)
}

fn non_negative(field: &'static str, value: f64) -> Result<(), SensorError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(SensorError::NegativeOrNotFinite { field, value })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate() {
        for preset in SensorPreset::ALL {
            AccelerometerConfig::from_preset(preset).validate().unwrap();
        }
        AccelerometerConfig::default().validate().unwrap();
    }

    #[test]
    fn iis3dwb_noise_sigma_matches_signal_md() {
        // docs/design/signal.md: 75 ug x sqrt(6300) = 6 mg = 0.058 m/s^2.
        let sigma = AccelerometerConfig::default().noise_sigma_mps2();
        assert!((sigma - 0.0584).abs() < 0.0005, "{sigma}");
    }

    #[test]
    fn iis3dwb_lsb_matches_datasheet_sensitivity() {
        // IIS3DWB datasheet sensitivity: 0.061, 0.122, 0.244, 0.488 mg/LSB at +-2/4/8/16 g.
        for (range_g, mg_per_lsb) in [(2.0, 0.061), (4.0, 0.122), (8.0, 0.244), (16.0, 0.488)] {
            let config = AccelerometerConfig {
                full_scale_g: Some(range_g),
                ..AccelerometerConfig::default()
            };
            config.validate().unwrap();
            let lsb_mg = config.lsb_mps2().unwrap() / (1e-3 * STANDARD_GRAVITY_MPS2);
            assert!(
                (lsb_mg - mg_per_lsb).abs() < 0.0005,
                "{range_g} g: {lsb_mg}"
            );
        }
    }

    #[test]
    fn errors_name_the_field() {
        let cases: Vec<(AccelerometerConfig, &str)> = vec![
            (
                AccelerometerConfig {
                    output_rate_hz: -1.0,
                    ..Default::default()
                },
                "output_rate_hz",
            ),
            (
                AccelerometerConfig {
                    bandwidth_hz: f64::NAN,
                    ..Default::default()
                },
                "bandwidth_hz",
            ),
            (
                AccelerometerConfig {
                    full_scale_g: Some(3.0),
                    ..Default::default()
                },
                "full_scale_g",
            ),
            (
                AccelerometerConfig {
                    resolution_bits: Some(1),
                    ..Default::default()
                },
                "resolution_bits",
            ),
            (
                AccelerometerConfig {
                    full_scale_g: None,
                    ..Default::default()
                },
                "full_scale_g",
            ),
            (
                AccelerometerConfig {
                    dynamic_bias_tau_s: 0.0,
                    ..Default::default()
                },
                "dynamic_bias_tau_s",
            ),
            (
                AccelerometerConfig {
                    constant_bias_sigma_mps2: -0.1,
                    ..Default::default()
                },
                "constant_bias_sigma_mps2",
            ),
            (
                AccelerometerConfig {
                    filter_order: 17,
                    ..Default::default()
                },
                "filter_order",
            ),
        ];
        for (config, field) in cases {
            let message = config.validate().unwrap_err().to_string();
            assert!(message.contains(field), "{field}: {message}");
        }
    }

    #[test]
    fn gravity_reads_plus_g_on_the_up_axis() {
        // REP-145: at rest with z up the sensor reads +9.80665 m/s^2 on z.
        assert_eq!(
            GravityConfig::default().reading_at_rest_mps2(),
            [0.0, 0.0, STANDARD_GRAVITY_MPS2]
        );
        let y_down = GravityConfig {
            up_axis: SignedAxis::MINUS_Y,
            ..GravityConfig::default()
        };
        assert_eq!(
            y_down.reading_at_rest_mps2(),
            [0.0, -STANDARD_GRAVITY_MPS2, 0.0]
        );
    }
}
