//! Eccentricity (run-out) of the gears: the geometric transmission error it makes along the
//! line of action (docs/design/faults.md, "Eccentricity").
//!
//! A gear whose geometric centre sits `e` off its axis of rotation carries its involute flanks
//! with it: a rigid translation of an involute moves its flank along the line of action by the
//! translation's component on that line, so the contact sees the offset vector, turning with the
//! shaft, projected on the fixed line of action. With `theta_p`, `theta_g` the nominal shaft
//! angles (each in its own sense of rotation, 0 when pair 0 enters contact):
//!
//! ```text
//! e(t) = e_p sin(theta_p + phi_p) + e_g sin(theta_g + phi_g)        theta_g = theta_p z1 / z2
//! ```
//!
//! positive when it presses the flanks together (adds to the mesh deflection `delta`). The mesh
//! force becomes `F = k_m (delta + e) + c_m (delta' + e')`: the mesh spring and damper see the
//! flanks' interference, which is the deflection plus the geometric error. PHM-BGU's
//! `calcEccentricityMeshForceT.m` (one level `E` for both gears, phases fixed by the pressure
//! angle) is the case `e_p = e_g = E`, `phi_g = alpha`, `phi_p = alpha + pi`, without the damper
//! term.
//!
//! Only this transmission error is modelled: the centre distance (and with it the contact
//! ratio and the contact timing) stays nominal, and the unbalance force of the offset mass is
//! left out (docs/design/faults.md says how small both are).

use super::PhysicsError;

/// Run-out of each gear. Zero amplitudes are exactly healthy.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Eccentricity {
    /// Driver (gear 1) eccentricity amplitude, m (default: 0).
    pub driver_m: f64,
    /// Driver phase `phi_p`, rad: `e_p sin(theta_p + phi_p)` (default: 0).
    pub driver_phase_rad: f64,
    /// Driven (gear 2) eccentricity amplitude, m (default: 0).
    pub driven_m: f64,
    /// Driven phase `phi_g`, rad (default: 0).
    pub driven_phase_rad: f64,
}

/// The largest eccentricity accepted, as a fraction of the module: the model keeps the nominal
/// centre distance and contact timing, which a run-out of this size changes by a few per cent
/// of the contact ratio at most.
pub const MAX_ECCENTRICITY_PER_MODULE: f64 = 0.1;

/// The transmission error at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TransmissionError {
    /// `e`, m.
    pub error_m: f64,
    /// `de / d theta_p`, m per radian of the driver: times the driver speed gives `e'`.
    pub slope_m_per_rad: f64,
}

impl Eccentricity {
    /// Whether both amplitudes are zero (the engine then adds nothing, bit for bit).
    pub fn is_zero(&self) -> bool {
        self.driver_m == 0.0 && self.driven_m == 0.0
    }

    /// Checks amplitudes (finite, `0 <= e < MAX_ECCENTRICITY_PER_MODULE * module_m`) and
    /// phases (finite); errors name the parameter.
    pub fn validate(&self, module_m: f64) -> Result<(), PhysicsError> {
        let limit = MAX_ECCENTRICITY_PER_MODULE * module_m;
        for (field, value) in [
            ("eccentricity.driver_m", self.driver_m),
            ("eccentricity.driven_m", self.driven_m),
        ] {
            if !(value.is_finite() && value >= 0.0 && value < limit) {
                return Err(PhysicsError::OutOfRange {
                    field,
                    value,
                    expected: "a finite amplitude >= 0 m and below a tenth of the module",
                });
            }
        }
        for (field, value) in [
            ("eccentricity.driver_phase_rad", self.driver_phase_rad),
            ("eccentricity.driven_phase_rad", self.driven_phase_rad),
        ] {
            if !value.is_finite() {
                return Err(PhysicsError::OutOfRange {
                    field,
                    value,
                    expected: "a finite angle in rad",
                });
            }
        }
        Ok(())
    }

    /// `e` and `de/dtheta_p` at driver angle `driver_angle_rad` (0 at pair 0's entry), with
    /// `ratio = z1 / z2` (driven angle per driver angle).
    #[inline]
    pub fn at(&self, driver_angle_rad: f64, ratio: f64) -> TransmissionError {
        let (sp, cp) = (driver_angle_rad + self.driver_phase_rad).sin_cos();
        let (sg, cg) = (driver_angle_rad * ratio + self.driven_phase_rad).sin_cos();
        TransmissionError {
            error_m: self.driver_m * sp + self.driven_m * sg,
            slope_m_per_rad: self.driver_m * cp + self.driven_m * ratio * cg,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_is_the_derivative_of_the_error() {
        let e = Eccentricity {
            driver_m: 20e-6,
            driver_phase_rad: 0.3,
            driven_m: 35e-6,
            driven_phase_rad: -1.1,
        };
        let ratio = 30.0 / 25.0;
        for theta in [0.0, 0.7, 2.0, 5.5] {
            let h = 1e-6;
            let numeric =
                (e.at(theta + h, ratio).error_m - e.at(theta - h, ratio).error_m) / (2.0 * h);
            let slope = e.at(theta, ratio).slope_m_per_rad;
            assert!((numeric - slope).abs() < 1e-12, "{numeric} vs {slope}");
        }
    }

    #[test]
    fn error_repeats_over_whole_revolutions_of_both_gears() {
        // lcm(30, 25) = 150 mesh cycles = 5 driver and 6 driven revolutions.
        let e = Eccentricity {
            driver_m: 10e-6,
            driver_phase_rad: 0.5,
            driven_m: 10e-6,
            driven_phase_rad: 2.0,
        };
        let ratio = 30.0 / 25.0;
        let period = 5.0 * std::f64::consts::TAU;
        for theta in [0.1, 1.3, 4.0] {
            let (a, b) = (e.at(theta, ratio), e.at(theta + period, ratio));
            assert!((a.error_m - b.error_m).abs() < 1e-18);
        }
    }

    #[test]
    fn bad_values_name_their_parameter() {
        let module = 2e-3;
        let bad = |f: fn(&mut Eccentricity)| {
            let mut e = Eccentricity::default();
            f(&mut e);
            e.validate(module).unwrap_err().to_string()
        };
        assert!(bad(|e| e.driver_m = -1e-6).contains("eccentricity.driver_m"));
        assert!(bad(|e| e.driven_m = 0.3e-3).contains("eccentricity.driven_m"));
        assert!(bad(|e| e.driven_m = f64::NAN).contains("eccentricity.driven_m"));
        assert!(bad(|e| e.driver_phase_rad = f64::INFINITY).contains("driver_phase_rad"));
        Eccentricity {
            driver_m: 0.19e-3,
            ..Default::default()
        }
        .validate(module)
        .unwrap();
    }
}
