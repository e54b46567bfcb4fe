//! Time-indexed inputs of a run: load torque, crack depth and driver speed as profiles.
//!
//! Times are seconds from the first output sample (`t = 0` is the end of the settling time);
//! before the first knot a profile holds its first value, after the last knot its last value,
//! between knots it is linear, and two knots at the same time make a step (the later value holds
//! from that instant on).

use super::PhysicsError;

/// A piecewise-linear function of time.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    knots: Vec<(f64, f64)>,
}

impl Profile {
    /// A constant value.
    pub fn constant(value: f64) -> Self {
        Self {
            knots: vec![(0.0, value)],
        }
    }

    /// `before` until `at_s`, then `after`.
    pub fn step(at_s: f64, before: f64, after: f64) -> Self {
        Self {
            knots: vec![(at_s, before), (at_s, after)],
        }
    }

    /// `from` until `start_s`, linear to `to` at `start_s + duration_s`, then `to`.
    pub fn ramp(start_s: f64, duration_s: f64, from: f64, to: f64) -> Self {
        Self {
            knots: vec![(start_s, from), (start_s + duration_s.max(0.0), to)],
        }
    }

    /// A profile through `knots` (time s, value); times must be finite and non-decreasing.
    /// `field` names the input in errors.
    pub fn from_knots(field: &'static str, knots: Vec<(f64, f64)>) -> Result<Self, PhysicsError> {
        if knots.is_empty() {
            return Err(PhysicsError::InvalidInput {
                field,
                reason: "a profile needs at least one knot".into(),
            });
        }
        // Finite first, so that the order check below compares numbers.
        if let Some(bad) = knots.iter().find(|k| !(k.0.is_finite() && k.1.is_finite())) {
            return Err(PhysicsError::InvalidInput {
                field,
                reason: format!("knot ({}, {}) is not finite", bad.0, bad.1),
            });
        }
        for pair in knots.windows(2) {
            if pair[1].0 < pair[0].0 {
                return Err(PhysicsError::InvalidInput {
                    field,
                    reason: format!(
                        "knot times must not decrease ({} s after {} s)",
                        pair[1].0, pair[0].0
                    ),
                });
            }
        }
        Ok(Self { knots })
    }

    /// The knots (time s, value).
    pub fn knots(&self) -> &[(f64, f64)] {
        &self.knots
    }

    /// The value at `time_s` (right-continuous at steps).
    pub fn value_at(&self, time_s: f64) -> f64 {
        let k = &self.knots;
        // Index of the first knot later than time_s.
        let after = k.partition_point(|knot| knot.0 <= time_s);
        if after == 0 {
            return k[0].1;
        }
        if after == k.len() {
            return k[k.len() - 1].1;
        }
        let (t0, v0) = k[after - 1];
        let (t1, v1) = k[after];
        v0 + (v1 - v0) * (time_s - t0) / (t1 - t0)
    }

    /// The latest time up to which the value stays what it is at `time_s`: `time_s` itself
    /// on a sloped piece, the next knot on a flat one, infinity after the last change.
    pub fn constant_until_s(&self, time_s: f64) -> f64 {
        let k = &self.knots;
        let after = k.partition_point(|knot| knot.0 <= time_s);
        if after == k.len() {
            return f64::INFINITY;
        }
        if after > 0 && k[after - 1].1 != k[after].1 {
            return time_s;
        }
        // Flat until the knot where the value starts to change.
        let value = k[after.saturating_sub(1)].1;
        let mut i = after;
        while i < k.len() && k[i].1 == value {
            i += 1;
        }
        if i == k.len() {
            f64::INFINITY
        } else {
            k[i - 1].0.max(time_s)
        }
    }

    /// Smallest and largest value the profile takes.
    pub fn range(&self) -> (f64, f64) {
        self.knots
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), k| {
                (lo.min(k.1), hi.max(k.1))
            })
    }
}

/// The inputs of a run as functions of time.
#[derive(Debug, Clone, PartialEq)]
pub struct InputSchedule {
    /// Load torque on the driven gear, N m.
    pub load_torque_nm: Profile,
    /// Depth of the primary crack at its deepest point, m (its shape stays as configured).
    pub crack_depth_m: Profile,
    /// Driver speed, rpm.
    pub driver_speed_rpm: Profile,
}

impl InputSchedule {
    /// Constant inputs.
    pub fn constant(load_torque_nm: f64, crack_depth_m: f64, driver_speed_rpm: f64) -> Self {
        Self {
            load_torque_nm: Profile::constant(load_torque_nm),
            crack_depth_m: Profile::constant(crack_depth_m),
            driver_speed_rpm: Profile::constant(driver_speed_rpm),
        }
    }

    /// Checks the ranges the model accepts (torque 0..10000 N m, speed 1..30000 rpm, depth >= 0;
    /// the crack's severed-tooth limit is checked when the crack is applied).
    pub fn validate(&self) -> Result<(), PhysicsError> {
        let checks: [(&'static str, &Profile, f64, f64); 3] = [
            ("load_torque_nm", &self.load_torque_nm, 0.0, 10_000.0),
            ("crack_depth_m", &self.crack_depth_m, 0.0, 1.0),
            ("driver_speed_rpm", &self.driver_speed_rpm, 1.0, 30_000.0),
        ];
        for (field, profile, min, max) in checks {
            let (lo, hi) = profile.range();
            if lo < min || hi > max {
                return Err(PhysicsError::InvalidInput {
                    field,
                    reason: format!("profile ranges over {lo}..{hi}, outside {min}..{max}"),
                });
            }
        }
        Ok(())
    }
}
