//! Sensor samples between the model's samples: a sensor clock commensurate with the model grid
//! (the IIS3DWB's 80/3 kHz against 20 kHz: 4 sensor samples every 3 model samples).
//!
//! Sensor sample `n` falls at model position `n p / q` (`p / q` model samples per sensor sample,
//! in lowest terms): in model sample `k = floor(n p / q)`, a fraction `j / q` of the sample
//! period `H` after it (`j = n p mod q`). For `j = 0` the value is the model sample's own. For
//! `j > 0` it is the sensor filter's output of the state advanced from the model sample over
//! `[t_k, t_k + tau]`, `tau = j H / q`, by the split-step RK4 with
//! `ceil(steps_per_sample j / q)` steps ([`partial_steps`]; at 80/3 kHz with 16 steps per
//! sample these are the model step's own regular nodes), the output taken with the coefficients
//! at `t_k + tau` (right-hand limit) as at a model sample. The reference mode (and the general
//! RK4 off the fast path) integrates that partial span from the state; the fast mode applies an
//! output map to the state, the same RK4 applied to the identity (`TransitionTable`), so both
//! give the same values to rounding. No finer dynamics grid and no interpolation.

use super::MAX_SENSOR_FILTERS;
use super::integrator::{SampleSpan, SplitStepRk4};
use super::lumped_model::Layout;
use super::mesh_stiffness::gcd;

/// Largest `q` a clock may have: each of the `q - 1` fractions of a sample needs output maps
/// for every sample of the fast mode's table.
pub const MAX_CLOCK_DENOMINATOR: u64 = 16;

/// A sensor clock commensurate with the model grid (not on it: `q > 1`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OffGridClock {
    /// `p`: model samples per `q` sensor samples.
    pub model_samples: u64,
    /// `q`: sensor samples per `p` model samples (> 1).
    pub sensor_samples: u64,
    /// The sensor filters (slots of `DynamicsParams::sensor_filters`) sampled on this clock.
    pub slots: Vec<usize>,
}

impl OffGridClock {
    /// The clock of a sensor at `sensor_rate_hz` against a model at `model_rate_hz`, when the
    /// ratio is `p / q` within 1e-12 with `1 < q <= MAX_CLOCK_DENOMINATOR`; else `None` (on
    /// the grid, or not commensurate).
    pub fn from_rates(model_rate_hz: f64, sensor_rate_hz: f64, slots: Vec<usize>) -> Option<Self> {
        let ratio = model_rate_hz / sensor_rate_hz;
        if !(ratio.is_finite() && ratio > 0.0) {
            return None;
        }
        (2..=MAX_CLOCK_DENOMINATOR).find_map(|q| {
            let p = (ratio * q as f64).round();
            let commensurate = p >= 1.0 && (p / q as f64 - ratio).abs() <= 1e-12 * ratio;
            (commensurate && gcd(p as u64, q) == 1).then(|| Self {
                model_samples: p as u64,
                sensor_samples: q,
                slots: slots.clone(),
            })
        })
    }

    /// The sensor samples in model sample `k` (`t_k <= t < t_{k+1}`), as `(n, j)`: sensor
    /// sample `n` at `j / q` of the sample period after `t_k`. None before `t = 0`.
    pub fn instants_in(&self, k: i64) -> impl Iterator<Item = (u64, u64)> + use<> {
        let (p, q) = (self.model_samples, self.sensor_samples);
        // n p in [k q, (k + 1) q): n from ceil(k q / p) to ceil((k + 1) q / p), exclusive.
        let k = u64::try_from(k).ok();
        let (first, end) = k.map_or((0, 0), |k| ((k * q).div_ceil(p), ((k + 1) * q).div_ceil(p)));
        let base = k.map_or(0, |k| k * q);
        (first..end).map(move |n| (n, n * p - base))
    }
}

/// Steps of the split-step RK4 over `j / q` of a sample with `steps_per_sample` steps.
pub fn partial_steps(steps_per_sample: u32, j: u64, q: u64) -> u32 {
    (u64::from(steps_per_sample) * j).div_ceil(q).max(1) as u32
}

/// The split-step RK4 of each fraction `j / q` of a sample (index `j - 1`).
pub fn partial_integrators(steps_per_sample: u32, q: u64) -> Vec<SplitStepRk4> {
    (1..q)
        .map(|j| SplitStepRk4::new(partial_steps(steps_per_sample, j, q)))
        .collect()
}

/// For fraction `j / q` of the sample `span`: the partial span `[0, tau]` the state is advanced
/// over, and a span starting at `tau` (whose start coefficients the output takes).
pub fn partial_spans(span: &SampleSpan, j: u64, q: u64) -> (SampleSpan, SampleSpan) {
    let h = span.duration_s;
    let tau_s = j as f64 * h / q as f64;
    let partial = SampleSpan {
        duration_s: tau_s,
        speed_end_rad_s: span.speed_at(tau_s),
        ..*span
    };
    let at_instant = SampleSpan {
        phase_rad: span.phase_at(tau_s),
        speed_start_rad_s: span.speed_at(tau_s),
        duration_s: h - tau_s,
        ..*span
    };
    (partial, at_instant)
}

/// The clock's filtered values of state `z` with derivative `d`: `out[2 s + axis]` for the
/// clock's slot `s` (x, y).
pub fn clock_outputs(layout: &Layout, slots: &[usize], z: &[f64], d: &[f64], out: &mut [f64]) {
    for (s, &slot) in slots.iter().enumerate() {
        for axis in 0..2 {
            out[2 * s + axis] = layout.sensor_kinematics(slot, axis, z, d)[0];
        }
    }
}

/// One sensor sample of an [`OffGridClock`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OffGridSample {
    /// Sensor sample index `n` (sample 0 at `t = 0`).
    pub sensor_index: u64,
    /// Per sensor filter slot, the (x, y) acceleration through it, m/s^2 (zero for slots not
    /// on the clock).
    pub filtered_mps2: [[f64; 2]; MAX_SENSOR_FILTERS],
    /// Driver angle at the instant, rad.
    pub driver_angle_rad: f64,
    /// Driven gear angle at the instant, rad.
    pub driven_angle_rad: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_iis3dwb_clock_is_four_samples_every_three_model_samples() {
        let clock = OffGridClock::from_rates(20_000.0, 80_000.0 / 3.0, vec![0]).unwrap();
        assert_eq!((clock.model_samples, clock.sensor_samples), (3, 4));
        let instants: Vec<Vec<(u64, u64)>> =
            (0..4).map(|k| clock.instants_in(k).collect()).collect();
        // t = 0, 37.5, 75, 112.5, 150 us against 0, 50, 100, 150 us.
        assert_eq!(instants[0], vec![(0, 0), (1, 3)]);
        assert_eq!(instants[1], vec![(2, 2)]);
        assert_eq!(instants[2], vec![(3, 1)]);
        assert_eq!(instants[3], vec![(4, 0), (5, 3)]);
        assert_eq!(clock.instants_in(-1).count(), 0);
        // 12 of a sample's 16 steps are 37.5 us.
        assert_eq!(partial_steps(16, 3, 4), 12);
        assert_eq!(partial_steps(16, 1, 3), 6);
    }

    #[test]
    fn clocks_on_the_grid_or_not_commensurate_have_none() {
        assert!(OffGridClock::from_rates(20_000.0, 20_000.0, vec![0]).is_none());
        assert!(OffGridClock::from_rates(20_000.0, 10_000.0, vec![0]).is_none());
        // 26 667 Hz: 20000/26667 is no ratio of small numbers.
        assert!(OffGridClock::from_rates(20_000.0, 26_667.0, vec![0]).is_none());
        let slower = OffGridClock::from_rates(20_000.0, 8_000.0, vec![1]).unwrap();
        assert_eq!((slower.model_samples, slower.sensor_samples), (5, 2));
        let all: Vec<(u64, u64)> = (0..5).flat_map(|k| slower.instants_in(k)).collect();
        assert_eq!(all, vec![(0, 0), (1, 1)]);
    }
}
