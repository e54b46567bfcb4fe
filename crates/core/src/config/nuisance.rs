//! The seeded nuisances as parameters (`nuisance.*`): driver speed drift and jitter, load
//! noise and ripple, and each sensor's gain error and misalignment drawn per run; all off by
//! default (docs/design/nuisances.md).

use rand_distr::{Distribution, StandardNormal};

use crate::physics::{
    BandLimitedNoise, GearSide, InputFluctuation, LoadRipple, NOISE_COMPONENTS, NuisanceStream,
    nuisance_rng,
};
use crate::sensor::Installation;

/// Largest bandwidth of a random fluctuation, Hz: input fluctuations are slow next to the mesh
/// (1000 Hz at the seed's 2000 rpm); faster content is vibration, which the model computes.
pub const MAX_FLUCTUATION_BANDWIDTH_HZ: f64 = 1000.0;

/// Largest sensor gain sigma (relative): a gain of `1 + sigma z` stays positive for any
/// practical draw (`z > 10` never happens).
pub const MAX_GAIN_SIGMA: f64 = 0.1;

/// Largest misalignment sigma, rad (2.9 deg): a misalignment, not a remounting (a component
/// reaches the sensor chain's 0.5 rad limit only at 10 sigma).
pub const MAX_MISALIGNMENT_SIGMA_RAD: f64 = 0.05;

/// Largest load ripple order (cycles per shaft revolution).
pub const MAX_RIPPLE_ORDER: f64 = 1000.0;

/// One band-limited random fluctuation, relative to the scheduled value.
#[derive(Debug, Clone, PartialEq)]
pub struct FluctuationBand {
    /// RMS as a fraction of the scheduled value; 0 is off.
    pub rms_fraction: f64,
    /// Bandwidth: the spectrum is flat on (0, bandwidth_hz] and zero above, Hz.
    pub bandwidth_hz: f64,
}

/// Load ripple at orders of one shaft.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadRippleConfig {
    /// The shaft whose angle the ripple follows (default: driven, the load side).
    pub shaft: GearSide,
    /// Orders, cycles per revolution of that shaft (default: []).
    pub orders: Vec<f64>,
    /// Amplitude of each order as a fraction of the load torque (default: []).
    pub amplitudes_fraction: Vec<f64>,
    /// Phase of each order, deg (default: [], all 0 when empty).
    pub phases_deg: Vec<f64>,
}

impl Default for LoadRippleConfig {
    fn default() -> Self {
        Self {
            shaft: GearSide::Driven,
            orders: Vec::new(),
            amplitudes_fraction: Vec::new(),
            phases_deg: Vec::new(),
        }
    }
}

/// Spread of one sensor's installation between runs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SensorSpread {
    /// Standard deviation of the gain error, relative: gain = 1 + sigma z (default: 0.0).
    pub gain_sigma: f64,
    /// Standard deviation of each component of the misalignment rotation vector, rad
    /// (default: 0.0).
    pub misalignment_sigma_rad: f64,
}

/// Every nuisance of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct NuisanceConfig {
    /// Seed of every nuisance draw (default: 0); datasets derive it from the run seed.
    pub seed: u64,
    /// Slow driver speed drift (default: rms 0, bandwidth 0.5 Hz).
    pub speed_drift: FluctuationBand,
    /// Driver speed jitter (default: rms 0, bandwidth 20 Hz).
    pub speed_jitter: FluctuationBand,
    /// Load-torque noise (default: rms 0, bandwidth 10 Hz).
    pub load_noise: FluctuationBand,
    /// Load ripple (default: none).
    pub load_ripple: LoadRippleConfig,
    /// The driver-side sensor's spread (default: none).
    pub driver_sensor: SensorSpread,
    /// The driven-side sensor's spread (default: none).
    pub driven_sensor: SensorSpread,
}

impl Default for NuisanceConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            speed_drift: FluctuationBand {
                rms_fraction: 0.0,
                bandwidth_hz: 0.5,
            },
            speed_jitter: FluctuationBand {
                rms_fraction: 0.0,
                bandwidth_hz: 20.0,
            },
            load_noise: FluctuationBand {
                rms_fraction: 0.0,
                bandwidth_hz: 10.0,
            },
            load_ripple: LoadRippleConfig::default(),
            driver_sensor: SensorSpread::default(),
            driven_sensor: SensorSpread::default(),
        }
    }
}

/// The peak of a fluctuation of RMS 1: its cosines' amplitudes add up to `sqrt(2 N)`.
fn peak_per_rms() -> f64 {
    (2.0 * NOISE_COMPONENTS as f64).sqrt()
}

impl NuisanceConfig {
    /// Whether any nuisance is on (a non-zero amplitude or sigma).
    pub fn any_on(&self) -> bool {
        self.speed_drift.rms_fraction != 0.0
            || self.speed_jitter.rms_fraction != 0.0
            || self.load_noise.rms_fraction != 0.0
            || self
                .load_ripple
                .amplitudes_fraction
                .iter()
                .any(|a| *a != 0.0)
            || *self.sensor(GearSide::Driver) != SensorSpread::default()
            || *self.sensor(GearSide::Driven) != SensorSpread::default()
    }

    /// One sensor's spread.
    pub fn sensor(&self, side: GearSide) -> &SensorSpread {
        match side {
            GearSide::Driver => &self.driver_sensor,
            GearSide::Driven => &self.driven_sensor,
        }
    }

    /// Checks every field; the error is (parameter name, reason).
    pub fn validate(&self) -> Result<(), (String, String)> {
        let bad = |name: &str, reason: String| Err((format!("nuisance.{name}"), reason));
        let bands = [
            ("speed_drift", &self.speed_drift),
            ("speed_jitter", &self.speed_jitter),
            ("load_noise", &self.load_noise),
        ];
        for (name, band) in bands {
            let rms = band.rms_fraction;
            if !(rms.is_finite() && rms >= 0.0) {
                return bad(
                    &format!("{name}.rms_fraction"),
                    format!("{rms} is not a non-negative fraction"),
                );
            }
            let b = band.bandwidth_hz;
            if !(b.is_finite() && b > 0.0 && b <= MAX_FLUCTUATION_BANDWIDTH_HZ) {
                return bad(
                    &format!("{name}.bandwidth_hz"),
                    format!("{b} Hz is outside (0, {MAX_FLUCTUATION_BANDWIDTH_HZ}] Hz"),
                );
            }
        }
        // Bounds that hold at every instant of every draw: the speed never falls below half
        // the scheduled speed, the load never reverses.
        let speed_rms = self.speed_drift.rms_fraction + self.speed_jitter.rms_fraction;
        let speed_limit = 0.5 / peak_per_rms();
        if speed_rms >= speed_limit {
            return bad(
                if self.speed_jitter.rms_fraction > self.speed_drift.rms_fraction {
                    "speed_jitter.rms_fraction"
                } else {
                    "speed_drift.rms_fraction"
                },
                format!(
                    "drift + jitter RMS {speed_rms} must stay below {speed_limit:.4} (their peak, {:.1} x RMS, below half the speed)",
                    peak_per_rms()
                ),
            );
        }
        let ripple = &self.load_ripple;
        let n = ripple.orders.len();
        if ripple.amplitudes_fraction.len() != n {
            return bad(
                "load_ripple.amplitudes_fraction",
                format!(
                    "{} amplitudes for {n} orders in nuisance.load_ripple.orders",
                    ripple.amplitudes_fraction.len()
                ),
            );
        }
        if !(ripple.phases_deg.is_empty() || ripple.phases_deg.len() == n) {
            return bad(
                "load_ripple.phases_deg",
                format!(
                    "{} phases for {n} orders (give one per order, or none for all 0)",
                    ripple.phases_deg.len()
                ),
            );
        }
        if let Some(o) = ripple
            .orders
            .iter()
            .find(|o| !(o.is_finite() && **o > 0.0 && **o <= MAX_RIPPLE_ORDER))
        {
            return bad(
                "load_ripple.orders",
                format!("order {o} is outside (0, {MAX_RIPPLE_ORDER}]"),
            );
        }
        if let Some(a) = ripple
            .amplitudes_fraction
            .iter()
            .find(|a| !(a.is_finite() && **a >= 0.0))
        {
            return bad(
                "load_ripple.amplitudes_fraction",
                format!("{a} is not a non-negative fraction"),
            );
        }
        let load_peak = self.load_noise.rms_fraction * peak_per_rms()
            + ripple.amplitudes_fraction.iter().sum::<f64>();
        if load_peak >= 1.0 {
            return bad(
                if self.load_noise.rms_fraction > 0.0 {
                    "load_noise.rms_fraction"
                } else {
                    "load_ripple.amplitudes_fraction"
                },
                format!(
                    "the load could reverse: ripple amplitudes + {:.1} x noise RMS = {load_peak:.3}, must stay below 1",
                    peak_per_rms()
                ),
            );
        }
        for side in [GearSide::Driver, GearSide::Driven] {
            let spread = self.sensor(side);
            let g = spread.gain_sigma;
            if !(g.is_finite() && (0.0..=MAX_GAIN_SIGMA).contains(&g)) {
                return bad(
                    &format!("sensor.{}.gain_sigma", side.as_str()),
                    format!("{g} is outside 0..{MAX_GAIN_SIGMA}"),
                );
            }
            let m = spread.misalignment_sigma_rad;
            if !(m.is_finite() && (0.0..=MAX_MISALIGNMENT_SIGMA_RAD).contains(&m)) {
                return bad(
                    &format!("sensor.{}.misalignment_sigma_rad", side.as_str()),
                    format!("{m} rad is outside 0..{MAX_MISALIGNMENT_SIGMA_RAD} rad"),
                );
            }
        }
        Ok(())
    }

    /// The input fluctuations drawn from `seed` (none when every amplitude is 0).
    pub fn fluctuation(&self) -> InputFluctuation {
        let band = |b: &FluctuationBand, stream| {
            BandLimitedNoise::new(
                b.rms_fraction,
                b.bandwidth_hz,
                &mut nuisance_rng(self.seed, stream),
            )
        };
        let ripple = &self.load_ripple;
        InputFluctuation {
            speed_drift: band(&self.speed_drift, NuisanceStream::SpeedDrift),
            speed_jitter: band(&self.speed_jitter, NuisanceStream::SpeedJitter),
            load_noise: band(&self.load_noise, NuisanceStream::LoadNoise),
            load_ripple: ripple
                .orders
                .iter()
                .zip(&ripple.amplitudes_fraction)
                .enumerate()
                .filter(|(_, (_, a))| **a != 0.0)
                .map(|(i, (&order, &amplitude_fraction))| LoadRipple {
                    shaft: ripple.shaft,
                    order,
                    amplitude_fraction,
                    phase_rad: ripple
                        .phases_deg
                        .get(i)
                        .copied()
                        .unwrap_or(0.0)
                        .to_radians(),
                })
                .collect(),
        }
    }

    /// The installation of the sensor at `side` drawn from `seed`: gain `1 + gain_sigma z0`,
    /// misalignment `misalignment_sigma_rad (z1, z2, z3)`, the z standard normal from that
    /// sensor's stream (always four draws, so that one sigma does not move the other's draw).
    pub fn installation(&self, side: GearSide) -> Installation {
        let spread = self.sensor(side);
        let stream = match side {
            GearSide::Driver => NuisanceStream::DriverSensor,
            GearSide::Driven => NuisanceStream::DrivenSensor,
        };
        let mut rng = nuisance_rng(self.seed, stream);
        let z: [f64; 4] = std::array::from_fn(|_| StandardNormal.sample(&mut rng));
        let scaled = |sigma: f64, z: f64| if sigma == 0.0 { 0.0 } else { sigma * z };
        Installation {
            gain: 1.0 + scaled(spread.gain_sigma, z[0]),
            misalignment_rad: std::array::from_fn(|i| {
                scaled(spread.misalignment_sigma_rad, z[i + 1])
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_off_and_valid() {
        let config = NuisanceConfig::default();
        assert!(!config.any_on());
        config.validate().unwrap();
        assert_eq!(config.fluctuation(), InputFluctuation::default());
        assert!(config.installation(GearSide::Driver).is_nominal());
    }

    #[test]
    fn a_speed_fluctuation_that_could_halve_the_speed_is_rejected() {
        let mut config = NuisanceConfig::default();
        config.speed_jitter.rms_fraction = 0.05;
        let (name, reason) = config.validate().unwrap_err();
        assert_eq!(name, "nuisance.speed_jitter.rms_fraction", "{reason}");
    }
}
