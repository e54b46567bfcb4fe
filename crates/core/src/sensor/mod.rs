//! The accelerometer model: what a MEMS accelerometer on the bearing housing outputs, given the
//! model's accelerations on the integrator's fine grid (pure: no clocks, files or ROS).
//!
//! Conventions:
//! - Input: model-frame accelerations `[x, y, z]`, m/s^2 (docs/design/physics.md section 4: x horizontal,
//!   y along the line of action, z = 0 for the planar model), consecutive samples at
//!   `internal_rate_hz = output_rate_hz x oversampling`, the first at `start_time_s` (default 0).
//! - Output: [`SensorSample`]s on the sensor axes, m/s^2, specific force as REP-145 wants it
//!   (a sensor at rest with z up reads +9.80665 on z; gravity can be disabled, and the `ideal`
//!   preset leaves it out). Sample `n` is at `start_time_s + n / output_rate_hz`, computed from
//!   `n`; its content lags that instant by the anti-alias filter's group delay
//!   ([`Accelerometer::filter_delay_s`], 66 us for the IIS3DWB preset), as a real sensor's does.
//! - Why filter: the mesh stiffness jumps, so point-sampling the model's acceleration at the
//!   output rate makes RMS depend on where the samples fall (~14 % for the seed pair). The
//!   sensor low-passes the fine-grid signal at its bandwidth edge and resamples at its own ODR
//!   ([`resample`] explains the integer and non-integer ratios).
//! - Randomness: every draw comes from `ChaCha8Rng` seeded with the run seed, one stream per
//!   sensor and error component ([`noise::sensor_rng`]): same seed, same bytes; adding a sensor
//!   does not change another's noise.
//! - Noise model (Gazebo `GaussianNoiseModel` style): white noise with
//!   sigma = density x sqrt(bandwidth), a constant bias drawn once, a Gauss-Markov bias, then
//!   saturation at full scale and quantisation at the LSB of the range.
//!
//! [`DecimatingLowPass`] is the same filter-and-resample stage on its own, for going from the
//! sensor rate to a slower topic rate (e.g. 1 kHz IMU messages) without aliasing.

pub mod accelerometer;
pub mod adc;
pub mod axes;
pub mod config;
pub mod error;
pub mod filter;
pub mod noise;
pub mod presets;
pub mod resample;
pub mod sample;

pub use accelerometer::Accelerometer;
pub use adc::Digitiser;
pub use axes::{Axis, Mounting, SignedAxis};
pub use config::{AccelerometerConfig, GravityConfig, Installation};
pub use error::SensorError;
pub use filter::{AxisFilter, Biquad, ButterworthLowPass};
pub use noise::{GaussMarkovBias, NoiseStream, sensor_rng};
pub use presets::{PRESET_NAMES, PresetDatasheet, SensorPreset};
pub use resample::{DecimatingLowPass, DecimatingLowPassConfig};
pub use sample::{SaturatedSample, SensorSample};

/// Standard gravity, m/s^2 (CGPM 1901; the value REP-145 readings use).
pub const STANDARD_GRAVITY_MPS2: f64 = 9.80665;
