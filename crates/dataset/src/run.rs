//! One run: the engine driven for the spec's duration, its feature windows, the raw sensor
//! samples of each window and the labels (pure: configuration in, tables out).

use std::collections::BTreeMap;

use super::nuisance::{self, NuisanceLabels};
use super::sweep::RunPlan;
use super::{BlockRecorder, DatasetError};
use gearbox_sim_core::config::{GearboxConfig, ValueSource};
use gearbox_sim_core::physics::{FaultLabel, GearSide, active_fault_labels};
use gearbox_sim_core::scenario::Scenario;
use gearbox_sim_core::sensor::{SaturatedSample, SensorSample};
use gearbox_sim_core::signal::FeatureSet;
use gearbox_sim_core::sim::{Block, Gearbox, ModelOutputs};

/// The ground truth of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunLabels {
    /// Run index in the spec.
    pub run_index: u64,
    /// Group index in the spec.
    pub group: u32,
    /// Class label (the group's).
    pub label: String,
    /// Crack depth, m (0 = healthy).
    pub crack_depth_m: f64,
    /// Crack inclination, deg.
    pub crack_angle_deg: f64,
    /// `driver` or `driven`.
    pub crack_gear: String,
    /// Cracked tooth index.
    pub crack_tooth: u32,
    /// Every active fault (the crack included when its depth is > 0), as the engine simulated
    /// it, in the engine's order.
    pub faults: Vec<FaultLabel>,
    /// Load torque, N m.
    pub load_torque_nm: f64,
    /// Driver speed, rpm.
    pub driver_speed_rpm: f64,
    /// Preset of the driver's sensor (`none` when not fitted).
    pub driver_sensor: String,
    /// Preset of the driven gear's sensor (`none` when not fitted).
    pub driven_sensor: String,
    /// Where the driver's sensor sits (`driver_bearing`, `driven_bearing`, `driver_gear_body`,
    /// `driven_gear_body`; `none` when not fitted).
    pub driver_location: String,
    /// Where the driven-side sensor is mounted (`none` when not fitted).
    pub driven_location: String,
    /// Samples each sensor produced in the run, `[driver, driven]` (0 when not fitted).
    pub sensor_samples: [u64; 2],
    /// Samples clamped at full scale per sensor `[driver, driven]` and axis x, y, z.
    pub saturated_samples: [[u64; 3]; 2],
    /// Seed of the sensors' noise.
    pub noise_seed: u64,
    /// The run seed.
    pub run_seed: u64,
    /// Simulated time after settling, s.
    pub duration_s: f64,
    /// The nuisances drawn for the run (the `nuisance_*` and `sensor_*` columns), when the
    /// spec names any (docs/design/nuisances.md).
    pub nuisance: Option<NuisanceLabels>,
}

/// The features of one window of one sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureRow {
    /// Which sensor.
    pub side: GearSide,
    /// Window index on that sensor, from 0.
    pub window_index: u32,
    /// Samples of the window clamped at full scale, per sensor axis x, y, z.
    pub saturated_samples: [u64; 3],
    /// The features.
    pub features: FeatureSet,
}

/// The raw samples of one feature window.
#[derive(Debug, Clone, PartialEq)]
pub struct RawWindow {
    /// Which sensor.
    pub side: GearSide,
    /// Window index on that sensor (joins [`FeatureRow::window_index`]).
    pub window_index: u32,
    /// Stream index of the first sample.
    pub first_sample_index: u64,
    /// Sample instant of the first sample, s (simulation time).
    pub first_sample_time_s: f64,
    /// Output data rate, Hz.
    pub sample_rate_hz: f64,
    /// Specific force on the sensor axes x, y, z, m/s^2.
    pub accel_mps2: [Vec<f32>; 3],
}

/// What a run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutput {
    /// Ground truth.
    pub labels: RunLabels,
    /// Feature windows in the order they completed.
    pub features: Vec<FeatureRow>,
    /// Raw windows (empty unless asked for), same order as `features`.
    pub raw: Vec<RawWindow>,
    /// Files the recorder wrote (relative to its directory) with their SHA-256 (empty
    /// without a recorder).
    pub recorded_files: BTreeMap<String, String>,
}

/// Opens a [`BlockRecorder`] for the engine of a run, once it is built.
pub type RecorderFactory<'a> =
    &'a mut dyn FnMut(&Gearbox) -> Result<Box<dyn BlockRecorder>, DatasetError>;

/// Per-sensor samples not yet cut into a window.
#[derive(Default)]
struct Pending {
    samples: Vec<SensorSample>,
    /// Clamped samples not yet attributed to a window, in stream order.
    saturations: Vec<SaturatedSample>,
    windows: u32,
}

/// Simulates `plan` with `config` for `duration_s` and collects its tables; every block also
/// goes to the recorder `recorder` opens, if any.
pub fn simulate_run(
    config: &GearboxConfig,
    plan: &RunPlan,
    duration_s: f64,
    keep_raw: bool,
    recorder: Option<RecorderFactory<'_>>,
) -> Result<RunOutput, DatasetError> {
    let engine_error = |source| DatasetError::Engine {
        run: plan.index,
        source,
    };
    // A run holds its operating point (the spec's axes are constant inputs): the empty
    // scenario, through the same builder as the node and `simulate`.
    let schedule = Scenario::default()
        .schedule(config, &ValueSource::Configuration)
        .map_err(|e| DatasetError::RunConfig {
            run: plan.index,
            key: "scenario".into(),
            reason: e.to_string(),
        })?;
    let mut engine =
        Gearbox::with_outputs(config, schedule, ModelOutputs::GroundTruth).map_err(engine_error)?;
    let mut recorder = match recorder {
        Some(open) => Some(open(&engine)?),
        None => None,
    };
    let model_rate = engine.model_rate_hz();
    let total = (duration_s * model_rate).round() as usize;
    let batch = ((0.01 * model_rate).round() as usize).max(1);
    let rates = [GearSide::Driver, GearSide::Driven].map(|s| engine.sensor_rate_hz(s));
    let mut block = Block::default();
    let mut pending = [Pending::default(), Pending::default()];
    let mut features = Vec::new();
    let mut raw = Vec::new();
    let mut done = 0;
    while done < total {
        let n = batch.min(total - done);
        block.clear();
        engine.advance(n, &mut block).map_err(engine_error)?;
        done += n;
        if let Some(recorder) = &mut recorder {
            recorder.push(&block, &engine)?;
        }
        for side in [GearSide::Driver, GearSide::Driven] {
            let i = side.index();
            if keep_raw {
                pending[i].samples.extend_from_slice(&block.sensors[i]);
            }
            if let Some(sensor) = engine.sensor(side) {
                pending[i]
                    .saturations
                    .extend_from_slice(sensor.saturations_of_last_push());
            }
        }
        for (side, set) in block.features.drain(..) {
            let i = side.index();
            let window_index = pending[i].windows;
            pending[i].windows += 1;
            // Windows are contiguous (hop = window length): window k is stream samples
            // [k n, (k + 1) n).
            let window_end = u64::from(window_index + 1) * u64::from(set.sample_count);
            let window_start = window_end - u64::from(set.sample_count);
            let mut saturated_samples = [0u64; 3];
            let saturations = &mut pending[i].saturations;
            let taken = saturations.partition_point(|s| s.index < window_end);
            for s in saturations.drain(..taken) {
                if s.index >= window_start {
                    for (count, &clamped) in saturated_samples.iter_mut().zip(&s.axes) {
                        *count += u64::from(clamped);
                    }
                }
            }
            if keep_raw {
                // Earlier samples were cut with earlier windows.
                let n = set.sample_count as usize;
                let buffer = &mut pending[i].samples;
                let start = u64::from(window_index) * n as u64;
                let skip = buffer
                    .iter()
                    .position(|s| s.index >= start)
                    .unwrap_or(buffer.len());
                buffer.drain(..skip);
                if buffer.len() < n {
                    return Err(DatasetError::WindowMismatch {
                        run: plan.index,
                        side: side.as_str(),
                        window: window_index,
                    });
                }
                let samples: Vec<SensorSample> = buffer.drain(..n).collect();
                raw.push(RawWindow {
                    side,
                    window_index,
                    first_sample_index: samples[0].index,
                    first_sample_time_s: samples[0].time_s,
                    sample_rate_hz: rates[i].unwrap_or(set.sample_rate_hz),
                    accel_mps2: std::array::from_fn(|axis| {
                        samples.iter().map(|s| s.accel_mps2[axis] as f32).collect()
                    }),
                });
            }
            features.push(FeatureRow {
                side,
                window_index,
                saturated_samples,
                features: set,
            });
        }
    }
    let sensor_name = |side: GearSide| {
        let s = config.sensors.side(side);
        if s.enabled {
            s.preset.to_string()
        } else {
            "none".to_string()
        }
    };
    let location_name = |side: GearSide| {
        engine
            .sensor_location(side)
            .map_or_else(|| "none".to_string(), |l| l.as_str().to_string())
    };
    let sides = [GearSide::Driver, GearSide::Driven];
    let sensor_samples = sides.map(|side| engine.sensor(side).map_or(0, |s| s.samples_emitted()));
    let saturated_samples = sides.map(|side| {
        engine
            .sensor(side)
            .map_or([0; 3], |s| s.saturation_counts())
    });
    let labels = RunLabels {
        run_index: plan.index,
        group: plan.group as u32,
        label: plan.label.clone(),
        crack_depth_m: config.crack.depth_m,
        crack_angle_deg: config.crack.angle_deg,
        crack_gear: config.crack.gear.as_str().to_string(),
        crack_tooth: config.crack.tooth,
        faults: active_fault_labels(
            engine.dynamics().model().mesh(),
            engine.dynamics().model().eccentricity(),
        ),
        load_torque_nm: config.operating.load_torque_nm,
        driver_speed_rpm: config.operating.driver_speed_rpm,
        driver_sensor: sensor_name(GearSide::Driver),
        driven_sensor: sensor_name(GearSide::Driven),
        driver_location: location_name(GearSide::Driver),
        driven_location: location_name(GearSide::Driven),
        sensor_samples,
        saturated_samples,
        noise_seed: config.sensors.seed,
        run_seed: plan.run_seed,
        duration_s: done as f64 / model_rate,
        nuisance: config
            .nuisance
            .any_on()
            .then(|| nuisance::labels(config, done as f64 / model_rate)),
    };
    let recorded_files = match recorder {
        Some(recorder) => recorder.finish()?,
        None => BTreeMap::new(),
    };
    Ok(RunOutput {
        labels,
        features,
        raw,
        recorded_files,
    })
}
