//! A run's scenario: how its inputs change over time, on top of the configured operating point
//! (crack growth, load torque steps, a driver speed ramp), with one validator and one builder
//! of the engine's [`InputSchedule`].
//!
//! Pure: no ROS, no files. The node (parameters `crack_growth.*`, `torque_steps.*`), `simulate`
//! (`--crack-growth-*`, `--torque-step-*`, `--speed-ramp-*`) and datasets (constant inputs, the
//! empty scenario) all describe their runs as a [`Scenario`] and get their schedule from
//! [`Scenario::schedule`]; each edge only names the fields its own way
//! ([`ScenarioInput::parameter`] for the node, flags in `simulate`). The limits are
//! [`LOAD_TORQUE_NM`], [`DRIVER_SPEED_RPM`] and the severed-tooth depth of the configured gear.
//!
//! Times are seconds from the first output sample (t = 0 is the end of the settling time).
//!
//! The test bench's scenario files ([`bench`]: a timeline, the watched outputs, the pass
//! criteria) build the same [`InputSchedule`]; [`score`] scores a watched output against the
//! ground truth.

pub mod bench;
pub mod score;

use crate::config::{ConfigError, GearboxConfig, ValueSource};
pub use crate::physics::{CRACK_DEPTH_M, DRIVER_SPEED_RPM, InputRange, LOAD_TORQUE_NM};
use crate::physics::{InputSchedule, Profile};

/// Longest run `simulate` and the node accept, s of simulated time after the settling time.
pub const MAX_RUN_DURATION_S: f64 = 1e6;

/// A linear crack growth from the configured depth (`crack_growth.*`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CrackGrowth {
    /// Depth reached at the end of the growth, m (default: 0.0).
    pub to_m: f64,
    /// Duration of the growth, s; 0 is a sudden jump at `start_s` (default: 0.0).
    pub duration_s: f64,
    /// Start of the growth, s of simulated time (default: 0.0).
    pub start_s: f64,
}

/// Load torque steps from the configured torque (`torque_steps.*`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TorqueSteps {
    /// Instants of the steps, s of simulated time, non-negative and non-decreasing
    /// (default: []).
    pub at_s: Vec<f64>,
    /// Load torque from each instant on, N m (default: []).
    pub torque_nm: Vec<f64>,
}

/// A linear driver speed ramp from the configured speed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SpeedRamp {
    /// Speed reached at the end of the ramp, rpm (default: 0.0, which must be set).
    pub to_rpm: f64,
    /// Duration of the ramp, s; 0 is a sudden jump at `start_s` (default: 0.0).
    pub duration_s: f64,
    /// Start of the ramp, s of simulated time (default: 0.0).
    pub start_s: f64,
}

/// How the inputs of a run change over time; the default is constant inputs (the configured
/// operating point and crack depth throughout).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scenario {
    /// Crack growth, if any (default: None).
    pub crack_growth: Option<CrackGrowth>,
    /// Load torque steps; none when empty (default: none).
    pub torque_steps: TorqueSteps,
    /// Driver speed ramp, if any (default: None).
    pub speed_ramp: Option<SpeedRamp>,
}

/// One field of a scenario, for errors; each edge names it its own way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScenarioInput {
    /// [`CrackGrowth::to_m`].
    CrackGrowthToM,
    /// [`CrackGrowth::duration_s`].
    CrackGrowthDurationS,
    /// [`CrackGrowth::start_s`].
    CrackGrowthStartS,
    /// [`TorqueSteps::at_s`].
    TorqueStepsAtS,
    /// [`TorqueSteps::torque_nm`].
    TorqueStepsTorqueNm,
    /// [`SpeedRamp::to_rpm`].
    SpeedRampToRpm,
    /// [`SpeedRamp::duration_s`].
    SpeedRampDurationS,
    /// [`SpeedRamp::start_s`].
    SpeedRampStartS,
}

impl ScenarioInput {
    /// The dotted name of the field (the node's parameter name where it has one).
    pub fn parameter(self) -> &'static str {
        match self {
            ScenarioInput::CrackGrowthToM => "crack_growth.to_m",
            ScenarioInput::CrackGrowthDurationS => "crack_growth.duration_s",
            ScenarioInput::CrackGrowthStartS => "crack_growth.start_s",
            ScenarioInput::TorqueStepsAtS => "torque_steps.at_s",
            ScenarioInput::TorqueStepsTorqueNm => "torque_steps.torque_nm",
            ScenarioInput::SpeedRampToRpm => "speed_ramp.to_rpm",
            ScenarioInput::SpeedRampDurationS => "speed_ramp.duration_s",
            ScenarioInput::SpeedRampStartS => "speed_ramp.start_s",
        }
    }
}

/// Why a scenario (or a run duration) is not acceptable.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// A start, duration or step instant is negative or not finite.
    #[error("{}", time_reason(*value_s))]
    BadTime {
        /// The field.
        input: ScenarioInput,
        /// Its value, s.
        value_s: f64,
    },
    /// A crack depth is negative or not finite.
    #[error("{value_m} m is not a non-negative length")]
    BadDepth {
        /// The field.
        input: ScenarioInput,
        /// Its value, m.
        value_m: f64,
    },
    /// A torque or speed is outside what the model accepts.
    #[error("{value} {} is outside {range}", range.unit)]
    OutOfRange {
        /// The field.
        input: ScenarioInput,
        /// Its value.
        value: f64,
        /// The accepted range.
        range: InputRange,
    },
    /// `torque_steps` has not one torque per instant.
    #[error("{torques} values for {instants} instants in torque_steps.at_s")]
    StepCount {
        /// Number of instants.
        instants: usize,
        /// Number of torques.
        torques: usize,
    },
    /// The step instants decrease somewhere.
    #[error("instants must not decrease")]
    DecreasingInstants,
    /// The deepest crack of the growth severs the tooth of the configured gear.
    #[error("{}", config_reason(.error))]
    SeveredTooth {
        /// The depth the growth reaches, m.
        to_m: f64,
        /// The configuration's rejection (naming `crack_depth_m` and the origin).
        error: Box<ConfigError>,
    },
    /// A run duration outside (0, [`MAX_RUN_DURATION_S`]].
    #[error("{duration_s} s is outside (0, {MAX_RUN_DURATION_S:e}] s")]
    RunDuration {
        /// The duration, s.
        duration_s: f64,
    },
}

fn time_reason(value_s: f64) -> String {
    if value_s.is_finite() {
        format!("{value_s} s is negative")
    } else {
        format!("{value_s} s is not a finite number")
    }
}

fn config_reason(error: &ConfigError) -> String {
    match error {
        ConfigError::Invalid { reason, .. } => reason.clone(),
        other => other.to_string(),
    }
}

impl ScenarioError {
    /// The scenario field at fault (None for a run duration).
    pub fn input(&self) -> Option<ScenarioInput> {
        match self {
            ScenarioError::BadTime { input, .. }
            | ScenarioError::BadDepth { input, .. }
            | ScenarioError::OutOfRange { input, .. } => Some(*input),
            ScenarioError::StepCount { .. } => Some(ScenarioInput::TorqueStepsTorqueNm),
            ScenarioError::DecreasingInstants => Some(ScenarioInput::TorqueStepsAtS),
            ScenarioError::SeveredTooth { .. } => Some(ScenarioInput::CrackGrowthToM),
            ScenarioError::RunDuration { .. } => None,
        }
    }
}

/// Checks a run duration: finite, positive, at most [`MAX_RUN_DURATION_S`].
pub fn validate_run_duration_s(duration_s: f64) -> Result<(), ScenarioError> {
    if duration_s.is_finite() && duration_s > 0.0 && duration_s <= MAX_RUN_DURATION_S {
        Ok(())
    } else {
        Err(ScenarioError::RunDuration { duration_s })
    }
}

fn time(input: ScenarioInput, value_s: f64) -> Result<(), ScenarioError> {
    if value_s.is_finite() && value_s >= 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::BadTime { input, value_s })
    }
}

fn in_range(input: ScenarioInput, value: f64, range: InputRange) -> Result<(), ScenarioError> {
    if range.contains(value) {
        Ok(())
    } else {
        Err(ScenarioError::OutOfRange {
            input,
            value,
            range,
        })
    }
}

impl Scenario {
    /// Checks every field on its own (the severed-tooth limit needs the gear: see
    /// [`Self::schedule`]).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        use ScenarioInput as I;
        if let Some(g) = &self.crack_growth {
            time(I::CrackGrowthDurationS, g.duration_s)?;
            time(I::CrackGrowthStartS, g.start_s)?;
            if !(g.to_m.is_finite() && g.to_m >= 0.0) {
                return Err(ScenarioError::BadDepth {
                    input: I::CrackGrowthToM,
                    value_m: g.to_m,
                });
            }
        }
        if let Some(r) = &self.speed_ramp {
            time(I::SpeedRampDurationS, r.duration_s)?;
            time(I::SpeedRampStartS, r.start_s)?;
            in_range(I::SpeedRampToRpm, r.to_rpm, DRIVER_SPEED_RPM)?;
        }
        let steps = &self.torque_steps;
        if steps.at_s.len() != steps.torque_nm.len() {
            return Err(ScenarioError::StepCount {
                instants: steps.at_s.len(),
                torques: steps.torque_nm.len(),
            });
        }
        if steps.at_s.windows(2).any(|w| w[1] < w[0]) {
            return Err(ScenarioError::DecreasingInstants);
        }
        for &at in &steps.at_s {
            time(I::TorqueStepsAtS, at)?;
        }
        for &torque in &steps.torque_nm {
            in_range(I::TorqueStepsTorqueNm, torque, LOAD_TORQUE_NM)?;
        }
        Ok(())
    }

    /// The engine's input schedule of this scenario on `config` (validated: the fields, and the
    /// deepest crack against the severed-tooth limit of the configured gear, naming `origin`).
    pub fn schedule(
        &self,
        config: &GearboxConfig,
        origin: &ValueSource,
    ) -> Result<InputSchedule, ScenarioError> {
        self.validate()?;
        let mut schedule = config.constant_inputs();
        if let Some(g) = &self.crack_growth {
            let mut deepest = config.clone();
            deepest.crack.depth_m = g.to_m.max(config.crack.depth_m);
            deepest
                .validate_from(origin)
                .map_err(|error| ScenarioError::SeveredTooth {
                    to_m: g.to_m,
                    error: Box::new(error),
                })?;
            schedule.crack_depth_m =
                Profile::ramp(g.start_s, g.duration_s, config.crack.depth_m, g.to_m);
        }
        if let Some(r) = &self.speed_ramp {
            schedule.driver_speed_rpm = Profile::ramp(
                r.start_s,
                r.duration_s,
                config.operating.driver_speed_rpm,
                r.to_rpm,
            );
        }
        let steps = &self.torque_steps;
        if !steps.at_s.is_empty() {
            let base = config.operating.load_torque_nm;
            let mut knots = vec![(0.0, base)];
            let mut previous = base;
            for (&at, &torque) in steps.at_s.iter().zip(&steps.torque_nm) {
                knots.push((at, previous));
                knots.push((at, torque));
                previous = torque;
            }
            // A step at t = 0 comes after the (0, base) knot: the later value holds. The
            // instants were checked above, so the knots are valid.
            schedule.load_torque_nm = Profile::from_knots("torque_steps.at_s", knots)
                .expect("validated instants make valid knots");
        }
        Ok(schedule)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> GearboxConfig {
        GearboxConfig::default()
    }

    #[test]
    fn the_empty_scenario_is_the_constant_inputs() {
        let got = Scenario::default()
            .schedule(&config(), &ValueSource::Configuration)
            .unwrap();
        assert_eq!(got, config().constant_inputs());
    }

    #[test]
    fn growth_steps_and_ramp_shape_the_profiles() {
        let scenario = Scenario {
            crack_growth: Some(CrackGrowth {
                to_m: 0.002,
                duration_s: 10.0,
                start_s: 5.0,
            }),
            torque_steps: TorqueSteps {
                at_s: vec![1.0, 2.0],
                torque_nm: vec![80.0, 40.0],
            },
            speed_ramp: Some(SpeedRamp {
                to_rpm: 3000.0,
                duration_s: 0.0,
                start_s: 3.0,
            }),
        };
        let s = scenario
            .schedule(&config(), &ValueSource::Configuration)
            .unwrap();
        assert_eq!(s.crack_depth_m.value_at(5.0), 0.0);
        assert!((s.crack_depth_m.value_at(10.0) - 0.001).abs() < 1e-15);
        assert_eq!(s.crack_depth_m.value_at(20.0), 0.002);
        assert_eq!(s.load_torque_nm.value_at(0.5), 60.0);
        assert_eq!(s.load_torque_nm.value_at(1.0), 80.0);
        assert_eq!(s.load_torque_nm.value_at(2.5), 40.0);
        // Duration 0: a sudden jump.
        assert_eq!(s.driver_speed_rpm.value_at(2.999), 2000.0);
        assert_eq!(s.driver_speed_rpm.value_at(3.0), 3000.0);
    }

    #[test]
    fn every_field_is_checked_and_named() {
        use ScenarioInput as I;
        let cases: Vec<(Scenario, ScenarioInput)> = vec![
            (
                Scenario {
                    crack_growth: Some(CrackGrowth {
                        to_m: -1e-3,
                        ..CrackGrowth::default()
                    }),
                    ..Scenario::default()
                },
                I::CrackGrowthToM,
            ),
            (
                Scenario {
                    crack_growth: Some(CrackGrowth {
                        duration_s: f64::NAN,
                        ..CrackGrowth::default()
                    }),
                    ..Scenario::default()
                },
                I::CrackGrowthDurationS,
            ),
            (
                Scenario {
                    speed_ramp: Some(SpeedRamp {
                        to_rpm: 0.5,
                        ..SpeedRamp::default()
                    }),
                    ..Scenario::default()
                },
                I::SpeedRampToRpm,
            ),
            (
                Scenario {
                    speed_ramp: Some(SpeedRamp {
                        to_rpm: 100.0,
                        start_s: -1.0,
                        ..SpeedRamp::default()
                    }),
                    ..Scenario::default()
                },
                I::SpeedRampStartS,
            ),
            (
                Scenario {
                    torque_steps: TorqueSteps {
                        at_s: vec![-1.0],
                        torque_nm: vec![50.0],
                    },
                    ..Scenario::default()
                },
                I::TorqueStepsAtS,
            ),
            (
                Scenario {
                    torque_steps: TorqueSteps {
                        at_s: vec![1.0],
                        torque_nm: vec![10_000.5],
                    },
                    ..Scenario::default()
                },
                I::TorqueStepsTorqueNm,
            ),
            (
                Scenario {
                    torque_steps: TorqueSteps {
                        at_s: vec![1.0, 2.0],
                        torque_nm: vec![50.0],
                    },
                    ..Scenario::default()
                },
                I::TorqueStepsTorqueNm,
            ),
            (
                Scenario {
                    torque_steps: TorqueSteps {
                        at_s: vec![2.0, 1.0],
                        torque_nm: vec![50.0, 60.0],
                    },
                    ..Scenario::default()
                },
                I::TorqueStepsAtS,
            ),
        ];
        for (scenario, input) in cases {
            let err = scenario.validate().unwrap_err();
            assert_eq!(err.input(), Some(input), "{err}");
        }
    }

    #[test]
    fn a_growth_that_severs_the_tooth_is_rejected() {
        // 2.94 mm at 60 deg for the seed's driven gear (README): 3.5 mm severs it.
        let scenario = Scenario {
            crack_growth: Some(CrackGrowth {
                to_m: 0.0035,
                duration_s: 1.0,
                start_s: 0.0,
            }),
            ..Scenario::default()
        };
        let err = scenario
            .schedule(&config(), &ValueSource::CommandLine)
            .unwrap_err();
        assert!(matches!(err, ScenarioError::SeveredTooth { .. }), "{err}");
        assert!(err.to_string().contains("severs the tooth"), "{err}");
    }

    #[test]
    fn run_durations_must_be_positive_finite_and_bounded() {
        for bad in [-1.0, 0.0, f64::NAN, f64::INFINITY, 2e6] {
            assert!(validate_run_duration_s(bad).is_err(), "{bad}");
        }
        assert!(validate_run_duration_s(0.5).is_ok());
        assert!(validate_run_duration_s(MAX_RUN_DURATION_S).is_ok());
    }

    #[test]
    fn the_config_parameters_document_the_limits() {
        // The descriptions are literals; keep them in step with the constants.
        for (name, range) in [
            ("load_torque_nm", LOAD_TORQUE_NM),
            ("driver_speed_rpm", DRIVER_SPEED_RPM),
        ] {
            let spec = crate::config::param_spec(name).unwrap();
            let numbers = format!("{}..{}", range.min, range.max);
            assert!(spec.description.contains(&numbers), "{name}");
        }
    }
}
