//! Analog Butterworth low-passes realised in the model state (docs/design/physics.md section 8.2).
//!
//! A sensor's anti-alias filter is an analog filter in front of its ADC. Here it is modelled as
//! such: a Butterworth low-pass of order `n` (-3 dB at `w_c`) whose states join the linear
//! model state, so both integrators carry it through the stiffness jumps and the filtered
//! acceleration is available exactly at any instant the dynamics reaches, with no fine grid
//! and no digital approximation of the filter. Realisation (cascade, unity DC gain): for an odd
//! order a first-order section `s' = w_c (u - s)` first, then second-order sections
//! `w'' = w_c^2 (u - w) - 2 zeta_k w_c w'` with `zeta_k = sin((2k - 1) pi / (2n))`, each
//! section's output the next one's input (Butterworth pole angles: Oppenheim & Schafer,
//! *Discrete-Time Signal Processing*, 3rd ed., 2010, eq. 7.15).
//!
//! The filter acts on a displacement; since it is linear and time-invariant, the second
//! derivative of its output is the filtered acceleration. Its time derivatives (jerk, snap)
//! follow from the section equations and the input's own derivatives (all states or
//! derivatives of states), see [`FilterDesign::output_kinematics`]: a sensor whose clock is
//! not on the dynamics' grid is sampled by quintic Hermite interpolation of these.

use super::PhysicsError;
use super::housing::SensorLocation;

/// The analog anti-alias filter of one fitted sensor, modelled in the state.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SensorFilterParams {
    /// Where the sensor sits (its input is the acceleration there, x and y).
    pub location: SensorLocation,
    /// -3 dB corner, Hz.
    pub cutoff_hz: f64,
    /// Butterworth order, 2..=16.
    pub order: u32,
    /// Whether the filtered acceleration's rate and second rate are computed too (a sensor
    /// sampled between the dynamics' samples needs them; one on its grid does not).
    pub rates: bool,
}

/// Most sensor filters a model carries (one per fitted sensor: driver side, driven side).
pub const MAX_SENSOR_FILTERS: usize = 2;

/// Orders the in-state filter supports. Order 1 is excluded: its output's second derivative
/// would need the input's acceleration, which jumps with the mesh stiffness.
pub const SENSOR_FILTER_ORDERS: std::ops::RangeInclusive<u32> = 2..=16;

impl SensorFilterParams {
    /// Checks the corner and the order (`field` prefix names the sensor in messages).
    pub fn validate(&self) -> Result<(), PhysicsError> {
        if !(self.cutoff_hz.is_finite() && (1.0..=1e7).contains(&self.cutoff_hz)) {
            return Err(PhysicsError::OutOfRange {
                field: "bandwidth_hz",
                value: self.cutoff_hz,
                expected: "1..1e7 Hz (the sensor's analog anti-alias corner)",
            });
        }
        if !SENSOR_FILTER_ORDERS.contains(&self.order) {
            return Err(PhysicsError::OutOfRange {
                field: "filter_order",
                value: f64::from(self.order),
                expected: "2..=16 (the analog anti-alias filter in the model state)",
            });
        }
        Ok(())
    }
}

/// The section constants of a Butterworth low-pass in the state.
#[derive(Debug, Clone, PartialEq)]
pub struct FilterDesign {
    omega: f64,
    omega2: f64,
    first_order: bool,
    two_zeta_omega: Vec<f64>,
}

impl FilterDesign {
    /// Order `order` (>= 2 for [`Self::output_kinematics`]) with its -3 dB point at `cutoff_hz`.
    pub fn butterworth(cutoff_hz: f64, order: u32) -> Self {
        let n = order as usize;
        let omega = std::f64::consts::TAU * cutoff_hz;
        let two_zeta_omega = (1..=n / 2)
            .map(|k| {
                let zeta = (std::f64::consts::PI * (2 * k - 1) as f64 / (2 * n) as f64).sin();
                2.0 * zeta * omega
            })
            .collect();
        Self {
            omega,
            omega2: omega * omega,
            first_order: n % 2 == 1,
            two_zeta_omega,
        }
    }

    /// The band-limiting filter's sections, exactly as [`super::BandLimitParams`] defines
    /// them (`cos(pi (2k - 1) / (2n))`, the same set as `sin` in the other order).
    pub fn from_damping_ratios(cutoff_hz: f64, damping_ratios: &[f64]) -> Self {
        let omega = std::f64::consts::TAU * cutoff_hz;
        Self {
            omega,
            omega2: omega * omega,
            first_order: false,
            two_zeta_omega: damping_ratios.iter().map(|z| 2.0 * z * omega).collect(),
        }
    }

    /// States of one filter.
    pub fn len(&self) -> usize {
        usize::from(self.first_order) + 2 * self.two_zeta_omega.len()
    }

    /// Always false: a filter has at least one section.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Index of the filtered displacement (the last section's output) of a filter at `start`.
    pub fn output_index(&self, start: usize) -> usize {
        start + self.len() - 2
    }

    /// DC group delay, s: `1 / w_c` per first-order section, `2 zeta_k / w_c` per second.
    pub fn group_delay_dc_s(&self) -> f64 {
        let first = if self.first_order {
            1.0 / self.omega
        } else {
            0.0
        };
        first + self.two_zeta_omega.iter().sum::<f64>() / self.omega2
    }

    /// Writes the derivative of the filter at `start` driven by `input` into `out`.
    #[inline(always)]
    pub fn derivative(&self, z: &[f64], input: f64, start: usize, out: &mut [f64]) {
        let mut u = input;
        let mut i = start;
        if self.first_order {
            out[i] = self.omega * (u - z[i]);
            u = z[i];
            i += 1;
        }
        for &c in &self.two_zeta_omega {
            out[i] = z[i + 1];
            out[i + 1] = self.omega2 * (u - z[i]) - c * z[i + 1];
            u = z[i];
            i += 2;
        }
    }

    /// Sets the filter at `start` to its steady state for a constant input `value`.
    pub fn settle(&self, z: &mut [f64], start: usize, value: f64) {
        let len = self.len();
        let mut i = start;
        while i < start + len {
            z[i] = value;
            i += 1;
        }
        // Rates are zero: the second-order sections' odd slots.
        let mut k = start + usize::from(self.first_order);
        while k < start + len {
            z[k + 1] = 0.0;
            k += 2;
        }
    }

    /// The filtered acceleration of the filter at `start`, from the state's derivative `d`.
    #[inline]
    pub fn output_accel(&self, start: usize, d: &[f64]) -> f64 {
        d[self.output_index(start) + 1]
    }

    /// The filtered acceleration and its first two time derivatives
    /// `[w'', w''', w'''']` of the filter at `start`, whose input is state `input` with rate
    /// state `input_rate` (`z[input_rate]` = input', `d[input_rate]` = input''), from the
    /// state `z` and its derivative `d`.
    #[inline(always)]
    pub fn output_kinematics(
        &self,
        start: usize,
        input: usize,
        input_rate: usize,
        z: &[f64],
        d: &[f64],
    ) -> [f64; 3] {
        // (u, u', u'') of the current section's input.
        let mut u = [z[input], z[input_rate], d[input_rate]];
        let mut i = start;
        if self.first_order {
            let s1 = d[i];
            u = [z[i], s1, self.omega * (u[1] - s1)];
            i += 1;
        }
        let sections = self.two_zeta_omega.len();
        for (k, &c) in self.two_zeta_omega.iter().enumerate() {
            let (w1, w2) = (z[i + 1], d[i + 1]);
            if k + 1 == sections {
                let w3 = self.omega2 * (u[1] - w1) - c * w2;
                let w4 = self.omega2 * (u[2] - w2) - c * w3;
                return [w2, w3, w4];
            }
            u = [z[i], w1, w2];
            i += 2;
        }
        // Order >= 2 always has a second-order section.
        [0.0; 3]
    }
}

/// Quintic Hermite interpolation at `t` in [0, 1] of a signal known at both ends of a step of
/// `step_s`: `[value, first derivative, second derivative]` at each end. Exact for polynomials
/// of degree 5; for a sine of angular frequency `w` the error is about
/// `(w step)^6 / 46080` of its amplitude.
#[inline]
pub fn quintic_hermite(start: [f64; 3], end: [f64; 3], step_s: f64, t: f64) -> f64 {
    let t2 = t * t;
    let t3 = t2 * t;
    let t4 = t3 * t;
    let t5 = t4 * t;
    let h00 = 1.0 - 10.0 * t3 + 15.0 * t4 - 6.0 * t5;
    let h10 = t - 6.0 * t3 + 8.0 * t4 - 3.0 * t5;
    let h20 = 0.5 * (t2 - 3.0 * t3 + 3.0 * t4 - t5);
    let h01 = 10.0 * t3 - 15.0 * t4 + 6.0 * t5;
    let h11 = -4.0 * t3 + 7.0 * t4 - 3.0 * t5;
    let h21 = 0.5 * (t3 - 2.0 * t4 + t5);
    let h2 = step_s * step_s;
    start[0] * h00
        + step_s * start[1] * h10
        + h2 * start[2] * h20
        + end[0] * h01
        + step_s * end[1] * h11
        + h2 * end[2] * h21
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_is_exact_for_quintics() {
        let p = |t: f64| {
            0.3 - 1.2 * t + 0.7 * t.powi(2) + 2.0 * t.powi(3) - t.powi(4) + 0.5 * t.powi(5)
        };
        let dp = |t: f64| -1.2 + 1.4 * t + 6.0 * t.powi(2) - 4.0 * t.powi(3) + 2.5 * t.powi(4);
        let ddp = |t: f64| 1.4 + 12.0 * t - 12.0 * t.powi(2) + 10.0 * t.powi(3);
        let (a, h) = (0.4, 0.25);
        for k in 0..=10 {
            let t = k as f64 / 10.0;
            let got = quintic_hermite(
                [p(a), dp(a), ddp(a)],
                [p(a + h), dp(a + h), ddp(a + h)],
                h,
                t,
            );
            assert!(
                (got - p(a + t * h)).abs() < 1e-14,
                "t {t}: {got} vs {}",
                p(a + t * h)
            );
        }
    }

    #[test]
    fn group_delay_matches_the_butterworth_formula() {
        // Second order: 2 zeta / w_c with zeta = sin(pi / 4) = 1/sqrt 2 (the Butterworth
        // second-order section, Q = 1/sqrt 2).
        let design = FilterDesign::butterworth(1000.0, 2);
        let expected = 2.0 * std::f64::consts::FRAC_1_SQRT_2 / (std::f64::consts::TAU * 1000.0);
        assert!((design.group_delay_dc_s() - expected).abs() < 1e-15);
        assert_eq!(FilterDesign::butterworth(1000.0, 5).len(), 5);
    }
}
