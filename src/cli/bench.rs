//! `gearbox_sim bench`: real-time factor and accuracy of each integrator mode, in one run.
//!
//! The case: the configured pair (default the seed pair) with the crack depth of `--crack-depth-m`
//! (default 1.2 mm), output at the configured rate (default 20 kHz). For each mode: set-up time
//! (model, static state and, in fast mode, the transition maps), real-time factor = simulated
//! seconds per wall-clock second in steady state (after settling, set-up excluded), medians of
//! `--repeats` runs; the error is max |a - a_ref| / max |a_ref - mean(a_ref)| of the driver's y
//! acceleration over 1 s, the fast mode against the reference, the reference against the same
//! RK4 with a step four times smaller (its own discretisation error). Also the time to apply a
//! crack change in fast mode (crack tables + rebuilding the maps of the cracked samples).
//!
//! Two more fast-mode rows time the model the node and dataset runs build (`fast_node_model`:
//! the housing without the band-limit states, `sim::ModelOutputs::GroundTruth`) and the seed's
//! model (`fast_seed_model`: no housing, no band-limiting filter states), so the cost of each
//! part shows in one run. The error is measured on the signal a driver-bearing sensor takes
//! (the housing's band-limited y acceleration; point-sampled for the node model);
//! `fast_point_error` is the configured model's on the point-sampled housing y acceleration.
//!
//! Stages: then the pipeline users run, each as a real-time factor and its ratio to `fast`
//! and to the bare fast mode of the same model ([`super::bench_stages`]).

use std::io::Write;
use std::time::Instant;

use clap::{Args, ValueEnum};

use super::ConfigArgs;
use super::error::{CommandError, ErrorKind, usage_if};
use gearbox_sim_core::config::GearboxConfig;
use gearbox_sim_core::physics::{
    DynamicsSample, DynamicsSimulator, GearSide, HousingParams, InputSchedule, IntegratorMode,
    PhysicsError,
};

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BenchFormat {
    /// A table for people.
    Table,
    /// One JSON object.
    Json,
}

/// Flags of `gearbox_sim bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    #[command(flatten)]
    config: ConfigArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t = BenchFormat::Table)]
    format: BenchFormat,
    /// Simulated seconds timed for the fast mode.
    #[arg(long, value_name = "T", default_value_t = 200.0)]
    fast_duration_s: f64,
    /// Simulated seconds timed for the reference mode.
    #[arg(long, value_name = "T", default_value_t = 1.0)]
    reference_duration_s: f64,
    /// Runs per mode (medians are reported).
    #[arg(long, value_name = "N", default_value_t = 3)]
    repeats: u32,
    /// Simulated seconds per timed run of each pipeline stage (the stages time runs of this
    /// length and of twice it and take the difference, so set-up and settling cancel).
    #[arg(long, value_name = "T", default_value_t = 10.0)]
    stage_duration_s: f64,
}

/// Errors of the bench command.
#[derive(Debug, thiserror::Error)]
pub enum BenchCommandError {
    /// Bad configuration.
    #[error(transparent)]
    Config(#[from] gearbox_sim_core::config::ConfigError),
    /// The physics rejected the configuration.
    #[error(transparent)]
    Physics(#[from] PhysicsError),
    /// A flag value is not acceptable.
    #[error("{flag} {value}: {reason}")]
    Flag {
        /// The flag.
        flag: &'static str,
        /// Its value.
        value: f64,
        /// Why.
        reason: &'static str,
    },
    /// Writing failed.
    #[error("writing the output")]
    Io(#[from] std::io::Error),
    /// A pipeline stage failed.
    #[error("stage {stage}: {reason}")]
    Stage {
        /// The stage.
        stage: &'static str,
        /// What failed.
        reason: String,
    },
}

/// Everything but a failed write is the user's to fix.
impl CommandError for BenchCommandError {
    fn kind(&self) -> ErrorKind {
        usage_if(!matches!(
            self,
            BenchCommandError::Io(_) | BenchCommandError::Stage { .. }
        ))
    }
}

/// The result of one mode.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ModeResult {
    /// `fast` or `reference`.
    pub integrator: &'static str,
    /// Simulated seconds per wall-clock second (median).
    pub realtime_factor: f64,
    /// Accuracy measure (see the module docs).
    pub max_rel_error: f64,
    /// What the error is measured against.
    pub error_against: &'static str,
    /// Set-up time (median), s.
    pub setup_s: f64,
}

/// Everything the command measures.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchReport {
    /// One entry per mode.
    pub modes: Vec<ModeResult>,
    /// Time to apply one crack change in fast mode (median), s.
    pub crack_change_s: f64,
    /// Maps rebuilt per crack change.
    pub crack_change_maps: u64,
    /// Time to apply one change of a fault's severity in fast mode (a spall's depth: the maps
    /// where the spalled tooth is in contact), median, s.
    pub fault_change_s: f64,
    /// Maps rebuilt per such change.
    pub fault_change_maps: u64,
    /// Time to apply a fault change that rebuilds the whole table (a missing tooth switched
    /// on or off), median, s.
    pub fault_table_rebuild_s: f64,
    /// Samples per period of the fast-mode table.
    pub table_samples: usize,
    /// Output sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Crack depth, m.
    pub crack_depth_m: f64,
    /// The fast mode's error on the point-sampled housing y acceleration (module docs).
    pub fast_point_error: f64,
    /// Bytes of the fast mode's transition maps (housing and band-limiting as configured).
    pub table_bytes: usize,
    /// The pipeline's stages, each as a real-time factor and its ratio to `fast` (module docs).
    pub stages: Vec<StageResult>,
}

/// One stage of the pipeline (module docs, "Stages").
#[derive(Debug, Clone, serde::Serialize)]
pub struct StageResult {
    /// Its name.
    pub stage: &'static str,
    /// What runs.
    pub what: &'static str,
    /// Simulated seconds per wall-clock second in steady state (median); for `features`, per
    /// channel.
    pub realtime_factor: f64,
    /// The median over the stage's runs of its real-time factor over the bare fast mode's
    /// (the configured model, `fast` in `modes`), timed over as long right after each run.
    pub ratio_to_fast: f64,
    /// The same against the bare fast mode of the same model (`fast`, or `fast_node_model`
    /// for the stages that build the node's model).
    pub ratio_to_same_model: f64,
}

/// The median of `values` (the upper one of an even count).
pub(super) fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn with_mode(config: &GearboxConfig, mode: IntegratorMode, oversampling: u32) -> GearboxConfig {
    let mut c = config.clone();
    c.simulation.integrator = mode;
    c.simulation.oversampling = oversampling;
    c
}

/// The y acceleration a driver sensor takes (the housing's at the driver bearing, or the
/// driver's body without a housing) over `samples` after settling; `point` takes the
/// point-sampled one instead.
fn accel_y(config: &GearboxConfig, samples: usize, point: bool) -> Result<Vec<f64>, PhysicsError> {
    let mut sim = config.dynamics_simulator(config.constant_inputs())?;
    sim.settle()?;
    let mut out = vec![DynamicsSample::default(); samples];
    sim.fill(&mut out)?;
    let location = config.sensor_location(GearSide::Driver);
    Ok(out
        .iter()
        .map(|s| {
            if point {
                s.point_accel_mps2_at(location)[1]
            } else {
                s.accel_mps2_at(location)[1]
            }
        })
        .collect())
}

/// max |a - b| / max |b - mean(b)|.
pub fn relative_error(a: &[f64], b: &[f64]) -> f64 {
    let mean = b.iter().sum::<f64>() / b.len() as f64;
    let scale = b.iter().map(|v| (v - mean).abs()).fold(0.0, f64::max);
    let diff = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    diff / scale
}

/// (setup s, realtime factor) of one timed run.
pub(super) fn timed_run(
    config: &GearboxConfig,
    schedule: InputSchedule,
    duration_s: f64,
) -> Result<(f64, f64), PhysicsError> {
    let start = Instant::now();
    let sim = config.dynamics_simulator(schedule)?;
    let setup_s = start.elapsed().as_secs_f64();
    let mut run = SettledRun::new(sim, config.simulation.sample_rate_hz)?;
    Ok((setup_s, run.factor(duration_s)?))
}

/// A settled simulator whose next simulated seconds are timed, in batches of 10 ms.
pub(super) struct SettledRun {
    sim: DynamicsSimulator,
    buffer: Vec<DynamicsSample>,
    sample_rate_hz: f64,
}

impl SettledRun {
    /// Settles `sim` (output at `sample_rate_hz`).
    pub(super) fn new(
        mut sim: DynamicsSimulator,
        sample_rate_hz: f64,
    ) -> Result<Self, PhysicsError> {
        sim.settle()?;
        let batch = ((0.01 * sample_rate_hz).round() as usize).max(1);
        Ok(Self {
            sim,
            buffer: vec![DynamicsSample::default(); batch],
            sample_rate_hz,
        })
    }

    /// Real-time factor of the next `duration_s` (at least one sample).
    pub(super) fn factor(&mut self, duration_s: f64) -> Result<f64, PhysicsError> {
        let total = ((duration_s * self.sample_rate_hz).round() as usize).max(1);
        let mut sink = 0.0;
        let start = Instant::now();
        let mut done = 0;
        while done < total {
            let n = self.buffer.len().min(total - done);
            self.sim.fill(&mut self.buffer[..n])?;
            sink += self.buffer[n - 1].driver_accel_mps2[1];
            done += n;
        }
        let wall = start.elapsed().as_secs_f64();
        std::hint::black_box(sink);
        Ok(done as f64 / self.sample_rate_hz / wall)
    }
}

/// Measures everything.
pub fn measure(args: &BenchArgs) -> Result<BenchReport, BenchCommandError> {
    let mut config =
        GearboxConfig::load(args.config.params_file.as_deref(), &args.config.node_name)?;
    if args.config.crack_depth_m.is_none() {
        config.crack.depth_m = 1.2e-3;
    }
    args.config.apply_overrides(&mut config, &[])?;
    for (flag, value) in [
        ("--fast-duration-s", args.fast_duration_s),
        ("--reference-duration-s", args.reference_duration_s),
        ("--stage-duration-s", args.stage_duration_s),
    ] {
        if !(value.is_finite() && value > 0.0 && value <= 1e4) {
            return Err(BenchCommandError::Flag {
                flag,
                value,
                reason: "must be in (0, 1e4] s",
            });
        }
    }
    let repeats = args.repeats.clamp(1, 100);
    let m = config.simulation.oversampling;
    let fs = config.simulation.sample_rate_hz;
    let one_second = fs.round() as usize;
    let fast_cfg = with_mode(&config, IntegratorMode::Fast, m);
    let reference_cfg = with_mode(&config, IntegratorMode::Reference, m);
    let reference = accel_y(&reference_cfg, one_second, false)?;
    let fast = accel_y(&fast_cfg, one_second, false)?;
    let finer = accel_y(
        &with_mode(&config, IntegratorMode::Reference, m.saturating_mul(4)),
        one_second,
        false,
    )?;
    // The configured model is "fast"/"reference"; beside it the model the node and dataset
    // runs build (no band-limit states) and the seed's (no housing, no band limit), each
    // against its own reference run.
    let mut node_model = fast_cfg.clone();
    node_model.dynamics.band_limit.enabled = false;
    let mut seed_model = fast_cfg.clone();
    seed_model.dynamics.housing = HousingParams::disabled();
    seed_model.dynamics.band_limit.enabled = false;
    let fast_point_error = relative_error(
        &accel_y(&fast_cfg, one_second, true)?,
        &accel_y(&reference_cfg, one_second, true)?,
    );
    let compare = |cfg: &GearboxConfig| -> Result<f64, PhysicsError> {
        Ok(relative_error(
            &accel_y(cfg, one_second, false)?,
            &accel_y(
                &with_mode(cfg, IntegratorMode::Reference, m),
                one_second,
                false,
            )?,
        ))
    };
    let node_model_error = compare(&node_model)?;
    let seed_model_error = compare(&seed_model)?;
    let mut modes = Vec::new();
    for (name, cfg, duration, error, against) in [
        (
            "fast",
            &fast_cfg,
            args.fast_duration_s,
            relative_error(&fast, &reference),
            "reference",
        ),
        (
            "fast_node_model",
            &node_model,
            args.fast_duration_s,
            node_model_error,
            "reference",
        ),
        (
            "fast_seed_model",
            &seed_model,
            args.fast_duration_s,
            seed_model_error,
            "reference",
        ),
        (
            "reference",
            &reference_cfg,
            args.reference_duration_s,
            relative_error(&reference, &finer),
            "reference_step_over_4",
        ),
    ] {
        let mut setups = Vec::new();
        let mut factors = Vec::new();
        for _ in 0..repeats {
            let (setup, factor) = timed_run(cfg, cfg.constant_inputs(), duration)?;
            setups.push(setup);
            factors.push(factor);
        }
        modes.push(ModeResult {
            integrator: name,
            realtime_factor: median(factors),
            max_rel_error: error,
            error_against: against,
            setup_s: median(setups),
        });
    }
    // Crack change in fast mode: alternate between two depths, one sample after each.
    let mut sim = fast_cfg.dynamics_simulator(fast_cfg.constant_inputs())?;
    sim.settle()?;
    let table_samples = sim.table().map_or(0, |t| t.len());
    let table_bytes = sim.table().map_or(0, |t| t.memory_bytes());
    let mut times = Vec::new();
    let mut one = [DynamicsSample::default()];
    let before = sim.stats().maps_rebuilt;
    let changes = 5 * repeats as u64;
    for i in 0..changes {
        let depth = if i % 2 == 0 { 1.3e-3 } else { 1.2e-3 };
        let start = Instant::now();
        sim.set_crack_depth_m(depth)?;
        sim.fill(&mut one)?;
        times.push(start.elapsed().as_secs_f64());
    }
    let crack_change_maps = (sim.stats().maps_rebuilt - before) / changes;
    // Fault changes in fast mode: a spall's depth (severity only) and a missing tooth switched
    // on and off (new teeth and jump instants: the whole table). On teeth of their own, away
    // from the crack's.
    let mut faults = fast_cfg.faults.clone();
    faults.spall.tooth = 10;
    faults.spall.depth_m = 0.2e-3;
    let mut faulted_cfg = fast_cfg.clone();
    faulted_cfg.faults = faults.clone();
    let mut sim = faulted_cfg.dynamics_simulator(faulted_cfg.constant_inputs())?;
    sim.settle()?;
    let mut severity_times = Vec::new();
    let before = sim.stats().fault_maps_rebuilt;
    for i in 0..changes {
        faults.spall.depth_m = if i % 2 == 0 { 0.3e-3 } else { 0.2e-3 };
        let start = Instant::now();
        sim.set_faults(&faults.to_faults())?;
        sim.fill(&mut one)?;
        severity_times.push(start.elapsed().as_secs_f64());
    }
    let fault_change_maps = (sim.stats().fault_maps_rebuilt - before) / changes;
    let mut table_times = Vec::new();
    for i in 0..2 * repeats {
        faults.missing_tooth.tooth = if i % 2 == 0 { 5 } else { -1 };
        let start = Instant::now();
        sim.set_faults(&faults.to_faults())?;
        sim.fill(&mut one)?;
        table_times.push(start.elapsed().as_secs_f64());
    }
    let stages = super::bench_stages::measure(
        &config,
        args.stage_duration_s,
        repeats,
        [&fast_cfg, &node_model],
        args.config.params_file.as_deref(),
    )?;
    Ok(BenchReport {
        modes,
        crack_change_s: median(times),
        crack_change_maps,
        fault_change_s: median(severity_times),
        fault_change_maps,
        fault_table_rebuild_s: median(table_times),
        table_samples,
        sample_rate_hz: fs,
        crack_depth_m: config.crack.depth_m,
        fast_point_error,
        table_bytes,
        stages,
    })
}

/// Runs the command.
pub fn run(args: &BenchArgs, out: &mut dyn Write) -> Result<(), BenchCommandError> {
    let report = measure(args)?;
    match args.format {
        BenchFormat::Json => {
            serde_json::to_writer(&mut *out, &report).map_err(std::io::Error::other)?;
            writeln!(out)?;
        }
        BenchFormat::Table => {
            writeln!(
                out,
                "seed pair, crack {} mm, {} Hz output, medians",
                report.crack_depth_m * 1e3,
                report.sample_rate_hz
            )?;
            writeln!(
                out,
                "{:<20} {:>16} {:>14} {:>24} {:>10}",
                "integrator", "realtime factor", "max rel error", "against", "setup [s]"
            )?;
            for m in &report.modes {
                writeln!(
                    out,
                    "{:<20} {:>16.1} {:>14.3e} {:>24} {:>10.4}",
                    m.integrator, m.realtime_factor, m.max_rel_error, m.error_against, m.setup_s
                )?;
            }
            writeln!(
                out,
                "crack change (fast mode): {:.3} ms, {} of {} maps rebuilt",
                report.crack_change_s * 1e3,
                report.crack_change_maps,
                report.table_samples
            )?;
            writeln!(
                out,
                "fault change (fast mode): spall depth {:.3} ms, {} of {} maps rebuilt; missing tooth on/off (whole table) {:.1} ms",
                report.fault_change_s * 1e3,
                report.fault_change_maps,
                report.table_samples,
                report.fault_table_rebuild_s * 1e3
            )?;
            writeln!(
                out,
                "fast mode on the point-sampled housing signal: max rel error {:.3e}; maps {:.1} MB",
                report.fast_point_error,
                report.table_bytes as f64 / 1e6
            )?;
            writeln!(
                out,
                "\n{:<22} {:>16} {:>13} {:>13}  what",
                "stage", "realtime factor", "of fast", "same model"
            )?;
            for stage in &report.stages {
                writeln!(
                    out,
                    "{:<22} {:>16.1} {:>12.1}% {:>12.1}%  {}",
                    stage.stage,
                    stage.realtime_factor,
                    100.0 * stage.ratio_to_fast,
                    100.0 * stage.ratio_to_same_model,
                    stage.what
                )?;
            }
        }
    }
    Ok(())
}
