//! Seeded nuisances on the inputs (docs/design/nuisances.md): band-limited random fluctuation
//! of the driver speed (a slow drift and a faster jitter) and of the load torque, and load
//! ripple at orders of a shaft.
//!
//! Each random fluctuation is a band-limited Gaussian process realised by the spectral
//! representation method (Shinozuka and Deodatis 1991, "Simulation of stochastic processes by
//! spectral representation", Appl. Mech. Rev. 44(4) 191-204): a sum of `N` cosines of equal
//! amplitude `rms sqrt(2 / N)`, one frequency drawn uniformly inside each of `N` equal sub-bands
//! of `(0, bandwidth]`, each with a uniform random phase. Why this and not filtered white
//! noise: it is a closed-form function of time (no state), so it is smooth (infinitely
//! differentiable: the integrator sees no kinks), continuous across any block or chunk
//! boundary and identical whatever the block sizes, its spectrum is flat up to the bandwidth
//! and exactly zero above it, and its mean square over a long draw is exactly `rms^2`. The
//! frequencies drawn inside the sub-bands (rather than on a grid) keep it from repeating with
//! period `N / bandwidth`. Its marginal is Gaussian in the limit of many cosines (central limit
//! theorem; the excess kurtosis of N random-phase cosines is -1.5 / N, -0.023 for 64).
//!
//! All fluctuations are relative: the speed is `scheduled (1 + drift(t) + jitter(t))` and the
//! load `scheduled (1 + noise(t) + sum_k a_k cos(order_k theta_shaft + phase_k))`, so the same
//! settings mean the same thing at every operating point of a dataset sweep.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::params::GearSide;

/// Cosines per band-limited fluctuation: enough for a Gaussian-looking marginal and a flat
/// spectrum, few enough to cost little per sample (docs/design/nuisances.md).
pub const NOISE_COMPONENTS: usize = 64;

/// One cosine `amplitude cos(omega t + phase)`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cosine {
    amplitude: f64,
    omega_rad_s: f64,
    phase_rad: f64,
}

/// A band-limited Gaussian process as a sum of random-phase cosines (see the module docs).
/// The default is zero everywhere.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BandLimitedNoise {
    components: Vec<Cosine>,
}

impl BandLimitedNoise {
    /// A process of RMS `rms` with a flat spectrum on `(0, bandwidth_hz]`, drawn from `rng`.
    /// `rms == 0` gives the zero process and draws nothing.
    pub fn new(rms: f64, bandwidth_hz: f64, rng: &mut ChaCha8Rng) -> Self {
        if rms == 0.0 {
            return Self::default();
        }
        let n = NOISE_COMPONENTS;
        let amplitude = rms * (2.0 / n as f64).sqrt();
        let sub_band_hz = bandwidth_hz / n as f64;
        let components = (0..n)
            .map(|i| {
                let offset: f64 = rng.random();
                let frequency_hz = (i as f64 + offset) * sub_band_hz;
                Cosine {
                    amplitude,
                    omega_rad_s: std::f64::consts::TAU * frequency_hz,
                    phase_rad: std::f64::consts::TAU * rng.random::<f64>(),
                }
            })
            .collect();
        Self { components }
    }

    /// The value at `time_s`.
    #[inline]
    pub fn value_at(&self, time_s: f64) -> f64 {
        self.components
            .iter()
            .map(|c| c.amplitude * (c.omega_rad_s * time_s + c.phase_rad).cos())
            .sum()
    }

    /// The RMS over an infinitely long draw: `sqrt(sum a^2 / 2)`.
    pub fn rms(&self) -> f64 {
        (self
            .components
            .iter()
            .map(|c| c.amplitude * c.amplitude)
            .sum::<f64>()
            / 2.0)
            .sqrt()
    }

    /// An upper bound of `|value|` at any time: the sum of the amplitudes.
    pub fn peak_bound(&self) -> f64 {
        self.components.iter().map(|c| c.amplitude.abs()).sum()
    }

    /// Whether the process is zero everywhere.
    pub fn is_zero(&self) -> bool {
        self.components.is_empty()
    }
}

/// Load ripple at an order of a shaft: `amplitude_fraction cos(order theta + phase_rad)` of
/// the scheduled load, `theta` the shaft's angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadRipple {
    /// The shaft whose angle the ripple follows.
    pub shaft: GearSide,
    /// Order: cycles per revolution of that shaft.
    pub order: f64,
    /// Amplitude as a fraction of the scheduled load torque.
    pub amplitude_fraction: f64,
    /// Phase at angle 0, rad.
    pub phase_rad: f64,
}

/// Which nuisance a random stream belongs to (the ChaCha8 stream number; adding a source
/// never changes the draws of the others).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NuisanceStream {
    /// The slow speed drift.
    SpeedDrift = 0,
    /// The speed jitter.
    SpeedJitter = 1,
    /// The load-torque noise.
    LoadNoise = 2,
    /// The driver-side sensor's gain and misalignment.
    DriverSensor = 3,
    /// The driven-side sensor's gain and misalignment.
    DrivenSensor = 4,
}

/// First ChaCha8 stream of the nuisances: far above the sensors' streams (`4 sensor + c`), so
/// that a nuisance seed equal to the sensors' seed still gives independent draws.
pub const NUISANCE_STREAM_BASE: u64 = 1 << 40;

/// The seeded generator of one nuisance source: ChaCha8(`seed`), stream
/// [`NUISANCE_STREAM_BASE`] + the source.
pub fn nuisance_rng(seed: u64, stream: NuisanceStream) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(NUISANCE_STREAM_BASE + stream as u64);
    rng
}

/// The fluctuations applied on top of the scheduled inputs. The default is none: the inputs
/// are exactly the schedule's.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct InputFluctuation {
    /// Slow relative drift of the driver speed.
    pub speed_drift: BandLimitedNoise,
    /// Faster relative jitter of the driver speed.
    pub speed_jitter: BandLimitedNoise,
    /// Relative band-limited noise of the load torque.
    pub load_noise: BandLimitedNoise,
    /// Load ripple components.
    pub load_ripple: Vec<LoadRipple>,
}

impl InputFluctuation {
    /// Whether the speed fluctuates.
    pub fn speed_varies(&self) -> bool {
        !(self.speed_drift.is_zero() && self.speed_jitter.is_zero())
    }

    /// Whether the load fluctuates.
    pub fn load_varies(&self) -> bool {
        !self.load_noise.is_zero() || self.load_ripple.iter().any(|r| r.amplitude_fraction != 0.0)
    }

    /// The relative speed deviation at `time_s` (speed = scheduled x (1 + this)).
    #[inline]
    pub fn speed_deviation_at(&self, time_s: f64) -> f64 {
        self.speed_drift.value_at(time_s) + self.speed_jitter.value_at(time_s)
    }

    /// The relative load deviation at `time_s`, the driver at `driver_angle_rad` and the driven
    /// gear at `driver_angle_rad x gear_ratio` (load = scheduled x (1 + this)).
    #[inline]
    pub fn load_deviation_at(&self, time_s: f64, driver_angle_rad: f64, gear_ratio: f64) -> f64 {
        let ripple: f64 = self
            .load_ripple
            .iter()
            .map(|r| {
                let theta = match r.shaft {
                    GearSide::Driver => driver_angle_rad,
                    GearSide::Driven => driver_angle_rad * gear_ratio,
                };
                r.amplitude_fraction * (r.order * theta + r.phase_rad).cos()
            })
            .sum();
        self.load_noise.value_at(time_s) + ripple
    }

    /// Upper bound of `|speed deviation|`.
    pub fn speed_peak_bound(&self) -> f64 {
        self.speed_drift.peak_bound() + self.speed_jitter.peak_bound()
    }

    /// Upper bound of `|load deviation|`.
    pub fn load_peak_bound(&self) -> f64 {
        self.load_noise.peak_bound()
            + self
                .load_ripple
                .iter()
                .map(|r| r.amplitude_fraction.abs())
                .sum::<f64>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_rms_draws_nothing_and_is_zero() {
        let mut rng = nuisance_rng(3, NuisanceStream::SpeedDrift);
        let before = rng.clone();
        let noise = BandLimitedNoise::new(0.0, 5.0, &mut rng);
        assert!(noise.is_zero());
        assert_eq!(noise.value_at(1.234), 0.0);
        assert_eq!(rng, before);
    }

    #[test]
    fn the_amplitudes_give_the_rms() {
        let mut rng = nuisance_rng(3, NuisanceStream::SpeedJitter);
        let noise = BandLimitedNoise::new(0.02, 10.0, &mut rng);
        assert!((noise.rms() - 0.02).abs() < 1e-15);
        assert!(noise.peak_bound() > noise.rms());
    }
}
