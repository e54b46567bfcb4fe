//! The pipeline stages of `gearbox_sim bench` (issue 10): what users run, each timed as a
//! real-time factor and set against the bare fast mode of the same model, which is timed over
//! as long right after each of the stage's runs (the ratios are what the targets are stated
//! in; absolute times on shared machines are noisy, and drift over a bench by tens of percent,
//! so a ratio compares runs made seconds apart, not minutes).
//!
//! - `engine`: the engine with both sensors fitted (the configured presets, both sides) and
//!   the features on, every model output as configured (band-limited ones included).
//! - `engine_node_model`: the same as the node and dataset runs build it (no band-limit states:
//!   `ModelOutputs::GroundTruth`); its same-model ratio is to `fast_node_model`.
//! - `engine_own_clock`: as `engine_node_model` with both sensors IIS3DWB (26.667 kHz, off the
//!   model grid: sampled between the model samples, physics::off_grid).
//! - `features`: one feature extractor alone (default window) on a 20 kHz signal, per channel,
//!   timed after a first window (its FFT plans and buffers made).
//! - `csv`, `bag`: `gearbox_sim simulate --out FILE` / `--bag DIR` with the driver sensor,
//!   in-process; `dataset_run`: `gearbox_sim dataset` of one run on one worker. These time runs
//!   of T and 2T simulated seconds and take `T / (wall(2T) - wall(T))`, so set-up, settling
//!   and file finishing cancel.
//! - `several_revolutions_speed`: the dynamics at 1500 rpm (666.67 samples per revolution of the
//!   cracked gear: a table over 3 revolutions, physics::transition);
//!   `non_whole_speed`: the dynamics at 2001 rpm (the sample grid repeats only after 2001
//!   revolutions, beyond any table: the general RK4);
//!   `speed_ramp`: the dynamics during a 1500 -> 2500 rpm run-up.
//!
//! The node itself (DDS, real time) is measured by `benches/node.sh` (it must run in a private
//! network namespace).

use std::path::Path;
use std::time::Instant;

use clap::Parser;

use super::bench::{BenchCommandError, SettledRun, StageResult, median};
use super::{Cli, Command};
use gearbox_sim_core::config::GearboxConfig;
use gearbox_sim_core::physics::{InputSchedule, Profile};
use gearbox_sim_core::sensor::SensorPreset;
use gearbox_sim_core::signal::FeatureExtractor;
use gearbox_sim_core::sim::{Block, Gearbox, ModelOutputs};

fn stage_error(stage: &'static str) -> impl Fn(String) -> BenchCommandError {
    move |reason| BenchCommandError::Stage { stage, reason }
}

/// Real-time factor of `model_seconds` of the engine in steady state (after settling).
fn engine_factor(
    config: &GearboxConfig,
    outputs: ModelOutputs,
    model_seconds: f64,
) -> Result<f64, String> {
    let mut engine = Gearbox::with_outputs(config, config.constant_inputs(), outputs)
        .map_err(|e| e.to_string())?;
    let batch = (0.01 * engine.model_rate_hz()).round() as usize;
    let blocks = (model_seconds / 0.01).round() as usize;
    let mut block = Block::default();
    let start = Instant::now();
    for _ in 0..blocks {
        block.clear();
        engine
            .advance(batch, &mut block)
            .map_err(|e| e.to_string())?;
    }
    std::hint::black_box(&block);
    Ok(blocks as f64 * 0.01 / start.elapsed().as_secs_f64())
}

/// Real-time factor of the dynamics alone under `schedule` (bench's timed run).
fn dynamics_factor(
    config: &GearboxConfig,
    schedule: InputSchedule,
    model_seconds: f64,
) -> Result<f64, String> {
    super::bench::timed_run(config, schedule, model_seconds)
        .map(|(_, factor)| factor)
        .map_err(|e| e.to_string())
}

/// Steady-state real-time factor of one feature extractor (default window) fed a 20 kHz
/// signal: a first window (the FFT plans made, the buffers sized) is pushed before the clock
/// starts, as set-up cancels in the other stages.
fn features_factor(config: &GearboxConfig, model_seconds: f64) -> Result<f64, String> {
    let rate = 20_000.0;
    let feature_config = config.feature_config(rate);
    let teeth = feature_config.tracked_gear_teeth;
    let shaft_hz = feature_config.nominal_tracked_shaft_frequency_hz;
    let warm_up = feature_config.window_len();
    let mut extractor = FeatureExtractor::new(feature_config, 0.0).map_err(|e| e.to_string())?;
    let n = warm_up + (model_seconds * rate).round() as usize;
    let mesh_hz = shaft_hz * f64::from(teeth);
    // A mesh line with shaft-rate modulation and a deterministic broadband part.
    let signal: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / rate;
            let phase = std::f64::consts::TAU * mesh_hz * t;
            (1.0 + 0.2 * (std::f64::consts::TAU * shaft_hz * t).sin()) * phase.sin()
                + 0.3 * ((i as f64 * 0.618_034).fract() - 0.5)
        })
        .collect();
    let angles: Vec<f64> = (0..n)
        .map(|i| std::f64::consts::TAU * shaft_hz * i as f64 / rate)
        .collect();
    let mut windows = 0usize;
    extractor
        .push_with(&signal[..warm_up], &angles[..warm_up], |_| ())
        .map_err(|e| e.to_string())?;
    let (signal, angles) = (&signal[warm_up..], &angles[warm_up..]);
    let start = Instant::now();
    for (chunk, angle_chunk) in signal.chunks(200).zip(angles.chunks(200)) {
        extractor
            .push_with(chunk, angle_chunk, |_| windows += 1)
            .map_err(|e| e.to_string())?;
    }
    let wall = start.elapsed().as_secs_f64();
    if windows == 0 {
        return Err(format!(
            "{model_seconds} s hold no feature window; give a longer --stage-duration-s"
        ));
    }
    Ok(model_seconds / wall)
}

/// Wall time of one in-process command line (output discarded).
fn command_wall_s(argv: &[String]) -> Result<f64, String> {
    let cli = Cli::try_parse_from(argv).map_err(|e| e.to_string())?;
    let ros = gearbox_sim_ros::ros::RosArgs::default();
    let start = Instant::now();
    match &cli.command {
        Some(Command::Simulate(args)) => {
            super::simulate::run(args, &mut std::io::sink()).map_err(|e| e.to_string())?
        }
        Some(Command::Dataset(args)) => {
            super::dataset::run(args, &mut std::io::sink()).map_err(|e| e.to_string())?
        }
        _ => super::run(&cli, &ros, &mut std::io::sink()).map_err(|e| e.to_string())?,
    }
    Ok(start.elapsed().as_secs_f64())
}

/// Steady-state real-time factor of a command whose simulated length is `argv_for(T)`'s, from
/// the `run`-th pair of runs of T and 2T.
fn command_factor(
    model_seconds: f64,
    run: usize,
    argv_for: &mut impl FnMut(f64, usize) -> Result<Vec<String>, String>,
) -> Result<f64, String> {
    let short = command_wall_s(&argv_for(model_seconds, 2 * run)?)?;
    let long = command_wall_s(&argv_for(2.0 * model_seconds, 2 * run + 1)?)?;
    Ok(model_seconds / (long - short).max(1e-9))
}

fn base_argv(command: &str, params_file: Option<&Path>) -> Vec<String> {
    let mut argv = vec!["gearbox_sim".to_string(), command.to_string()];
    if let Some(file) = params_file {
        argv.push("--params-file".into());
        argv.push(file.display().to_string());
    }
    argv
}

/// A stage's median real-time factor and its median ratios to the paired fast runs.
struct Measured {
    realtime_factor: f64,
    ratio_to_fast: f64,
    ratio_to_same_model: f64,
}

/// Measures every stage.
pub fn measure(
    config: &GearboxConfig,
    model_seconds: f64,
    repeats: u32,
    fast_configs: [&GearboxConfig; 2],
    params_file: Option<&Path>,
) -> Result<Vec<StageResult>, BenchCommandError> {
    let dir = tempfile::tempdir().map_err(BenchCommandError::Io)?;
    let mut both = config.clone();
    both.sensors.driver.enabled = true;
    both.sensors.driven.enabled = true;
    let mut own_clock = both.clone();
    own_clock.sensors.driver.preset = SensorPreset::Iis3dwb;
    own_clock.sensors.driven.preset = SensorPreset::Iis3dwb;
    let torque = config.operating.load_torque_nm;
    let depth = config.crack.depth_m;
    let speed = config.operating.driver_speed_rpm;
    let constant_speed = |rpm: f64| {
        dynamics_factor(
            config,
            InputSchedule::constant(torque, depth, rpm),
            model_seconds,
        )
    };
    let ramp = InputSchedule {
        driver_speed_rpm: Profile::ramp(0.0, 2.0 * model_seconds, 1500.0, 2500.0),
        ..InputSchedule::constant(torque, depth, speed)
    };
    // A settled fast-mode simulator of each model kept for the whole bench: after each run of
    // a stage it is timed over the same simulated length, so that a stage's ratio compares runs
    // made seconds apart (this machine's speed drifts over a bench by tens of percent).
    let paired = |config: &GearboxConfig| {
        config
            .dynamics_simulator(config.constant_inputs())
            .and_then(|sim| SettledRun::new(sim, config.simulation.sample_rate_hz))
            .map_err(|e| stage_error("fast (paired)")(e.to_string()))
    };
    let (mut fast, mut fast_node_model) = (paired(fast_configs[0])?, paired(fast_configs[1])?);
    // Each run of a stage, then the bare fast mode of the configured model and (for the
    // stages that build the node's model) of that model over as long: (median factor, median
    // ratio to fast, median ratio to the same model).
    let mut repeat = |node_model: bool,
                      f: &mut dyn FnMut(usize) -> Result<f64, String>|
     -> Result<Measured, String> {
        let (mut factors, mut to_fast, mut to_same) = (Vec::new(), Vec::new(), Vec::new());
        for run in 0..repeats as usize {
            let factor = f(run)?;
            let configured = fast.factor(model_seconds).map_err(|e| e.to_string())?;
            let same = if node_model {
                fast_node_model
                    .factor(model_seconds)
                    .map_err(|e| e.to_string())?
            } else {
                configured
            };
            factors.push(factor);
            to_fast.push(factor / configured);
            to_same.push(factor / same);
        }
        Ok(Measured {
            realtime_factor: median(factors),
            ratio_to_fast: median(to_fast),
            ratio_to_same_model: median(to_same),
        })
    };
    let sensor = config.sensors.driver.preset.name().to_string();
    // `simulate` of `t` seconds with the driver sensor, written by `output_flag` to `output`.
    let simulate_argv = |t: f64, output_flag: &str, output: &Path| {
        let mut argv = base_argv("simulate", params_file);
        argv.extend(
            [
                "--duration-s",
                &t.to_string(),
                "--sensor",
                &sensor,
                output_flag,
                &output.display().to_string(),
            ]
            .map(String::from),
        );
        argv
    };
    let csv_path = dir.path().join("bench.csv");
    let spec_path = dir.path().join("spec.yaml");
    let mut stages = Vec::new();
    let mut add = |stage: &'static str, what: &'static str, measured: Result<Measured, String>| {
        measured
            .map(|m| {
                stages.push(StageResult {
                    stage,
                    what,
                    realtime_factor: m.realtime_factor,
                    ratio_to_fast: m.ratio_to_fast,
                    ratio_to_same_model: m.ratio_to_same_model,
                })
            })
            .map_err(stage_error(stage))
    };
    add(
        "engine",
        "both sensors + features, every model output as configured",
        repeat(false, &mut |_| {
            engine_factor(&both, ModelOutputs::AsConfigured, model_seconds)
        }),
    )?;
    add(
        "engine_node_model",
        "both sensors + features, the model the node and datasets build",
        repeat(true, &mut |_| {
            engine_factor(&both, ModelOutputs::GroundTruth, model_seconds)
        }),
    )?;
    add(
        "engine_own_clock",
        "as engine_node_model with two IIS3DWB at 26.667 kHz",
        repeat(true, &mut |_| {
            engine_factor(&own_clock, ModelOutputs::GroundTruth, model_seconds)
        }),
    )?;
    add(
        "features",
        "one feature extractor, default window, per channel",
        repeat(false, &mut |_| {
            features_factor(config, model_seconds.max(2.0))
        }),
    )?;
    add(
        "csv",
        "simulate --out FILE.csv --sensor (configured preset)",
        repeat(false, &mut |run| {
            command_factor(model_seconds, run, &mut |t, _| {
                Ok(simulate_argv(t, "--out", &csv_path))
            })
        }),
    )?;
    add(
        "bag",
        "simulate --bag DIR --sensor (configured preset)",
        repeat(false, &mut |run| {
            command_factor(model_seconds, run, &mut |t, run| {
                Ok(simulate_argv(
                    t,
                    "--bag",
                    &dir.path().join(format!("bag{run}")),
                ))
            })
        }),
    )?;
    add(
        "dataset_run",
        "dataset: one run at the defaults (tables, raw windows), one worker",
        repeat(true, &mut |run| {
            command_factor(model_seconds, run, &mut |t, run| {
                let spec = format!(
                    "name: bench\nseed: 1\nduration_s: {t}\nraw_windows: true\nbags: false\n\
                 groups:\n  - label: one\n    repeats: 1\n    grid:\n      crack_depth_m: [{depth}]\n"
                );
                std::fs::write(&spec_path, spec).map_err(|e| e.to_string())?;
                let out = dir.path().join(format!("dataset{run}"));
                Ok([
                    "gearbox_sim",
                    "dataset",
                    "--spec",
                    &spec_path.display().to_string(),
                    "--out",
                    &out.display().to_string(),
                    "--jobs",
                    "1",
                ]
                .map(String::from)
                .to_vec())
            })
        }),
    )?;
    add(
        "several_revolutions_speed",
        "dynamics at 1500 rpm (a whole number of samples in 3 revolutions)",
        repeat(false, &mut |_| constant_speed(1500.0)),
    )?;
    add(
        "non_whole_speed",
        "dynamics at 2001 rpm (no whole number of samples per revolution)",
        repeat(false, &mut |_| constant_speed(2001.0)),
    )?;
    add(
        "speed_ramp",
        "dynamics during a 1500 -> 2500 rpm run-up",
        repeat(false, &mut |_| {
            dynamics_factor(config, ramp.clone(), model_seconds)
        }),
    )?;
    Ok(stages)
}
