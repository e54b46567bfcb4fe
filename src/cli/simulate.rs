//! `gearbox_sim simulate`: the time response of the gear pair as CSV.
//!
//! Contract: CSV with a header row (the columns follow the configuration:
//! [`CsvLayout`](gearbox_sim_core::sim::csv::CsvLayout)), one row per output sample after the settling
//! time, on stdout or into `--out`; diagnostics and progress on stderr. The same inputs give
//! byte-identical output. Bad flags or values: a message naming the flag, exit code 2, nothing
//! on stdout. Memory stays flat: samples are produced and written in 10 ms batches.
//!
//! The work is the library's: the CSV schema ([`gearbox_sim_core::sim::csv`]), the re-timing onto the
//! sensor clock and the block loop ([`gearbox_sim_core::sim::offline`]), the bag
//! ([`gearbox_sim_ros::recording::TopicRecorder`]); this module turns flags into those calls and their
//! outcomes into output.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;

use super::ConfigArgs;
use gearbox_sim_core::config::GearboxConfig;
use gearbox_sim_core::physics::{
    DynamicsSimulator, GearSide, InputSchedule, IntegratorMode, PhysicsError,
};
use gearbox_sim_core::scenario::{
    CrackGrowth, Scenario, ScenarioError, ScenarioInput, SpeedRamp, TorqueSteps,
};
use gearbox_sim_core::signal::{SpectralWindow, SpectrumAnalyzer};
use gearbox_sim_core::sim::Gearbox;
use gearbox_sim_core::sim::csv::{CsvLayout, CsvRow, CsvWriter, PipelinedCsvWriter};
use gearbox_sim_core::sim::offline::OfflineRun;
use gearbox_sim_core::sim::sink::Sink;
use gearbox_sim_ros::recording::{
    BagConfig, BagError, ChunkCompression, RecorderError, SplitConfig, TopicRecorder,
    offline_topic_settings,
};
use gearbox_sim_study::plot::{Chart, PlotError, Series, draw_charts};

/// Flags of `gearbox_sim simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    config: ConfigArgs,
    /// Simulated time after the settling time, s.
    #[arg(
        long,
        value_name = "T",
        default_value_t = 1.0,
        allow_negative_numbers = true
    )]
    duration_s: f64,
    /// Load torque on the driven gear, N m (overrides the file).
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    load_torque_nm: Option<f64>,
    /// Driver speed, rpm (overrides the file).
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    driver_speed_rpm: Option<f64>,
    /// Output sample rate, Hz (overrides the file; default 20000).
    #[arg(long, value_name = "F", allow_negative_numbers = true)]
    sample_rate_hz: Option<f64>,
    /// Settling time before the first output sample, s (overrides the file; default 0.2).
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    settling_s: Option<f64>,
    /// Integrator: fast or reference (overrides the file; default fast).
    #[arg(long, value_name = "MODE")]
    integrator: Option<String>,
    /// RK4 steps per output sample (overrides the file; default 16).
    #[arg(long, value_name = "M")]
    oversampling: Option<u32>,
    /// Grow the crack linearly from `--crack-depth-m` to this depth, m.
    #[arg(
        long,
        value_name = "Q",
        allow_negative_numbers = true,
        requires = "crack_growth_duration_s"
    )]
    crack_growth_to_m: Option<f64>,
    /// Duration of the crack growth, s (starting at `--crack-growth-start-s`).
    #[arg(
        long,
        value_name = "T",
        allow_negative_numbers = true,
        requires = "crack_growth_to_m"
    )]
    crack_growth_duration_s: Option<f64>,
    /// Start of the crack growth, s after the settling time.
    #[arg(
        long,
        value_name = "T",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    crack_growth_start_s: f64,
    /// Ramp the driver speed to this speed, rpm.
    #[arg(
        long,
        value_name = "N",
        allow_negative_numbers = true,
        requires = "speed_ramp_s"
    )]
    speed_ramp_to_rpm: Option<f64>,
    /// Duration of the speed ramp, s (starting at `--speed-ramp-start-s`).
    #[arg(
        long,
        value_name = "T",
        allow_negative_numbers = true,
        requires = "speed_ramp_to_rpm"
    )]
    speed_ramp_s: Option<f64>,
    /// Start of the speed ramp, s after the settling time.
    #[arg(
        long,
        value_name = "T",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    speed_ramp_start_s: f64,
    /// Step the load torque to this value, N m, at `--torque-step-at-s`.
    #[arg(
        long,
        value_name = "T",
        allow_negative_numbers = true,
        requires = "torque_step_at_s"
    )]
    torque_step_nm: Option<f64>,
    /// Time of the torque step, s after the settling time.
    #[arg(
        long,
        value_name = "T",
        allow_negative_numbers = true,
        requires = "torque_step_nm"
    )]
    torque_step_at_s: Option<f64>,
    /// Accelerometer preset on the fitted sensors (iis3dwb, adxl1002, ideal), or `none` for the
    /// model's own outputs only (default: none; `sensor.*` of the params file otherwise
    /// applies).
    #[arg(long, value_name = "PRESET|none")]
    sensor: Option<String>,
    /// Seed of the sensors' random draws (overrides `seed` of the file).
    #[arg(long, value_name = "N")]
    seed: Option<u64>,
    /// CSV file to write (stdout when absent; with `--bag`, no CSV unless given).
    #[arg(long, value_name = "FILE.csv")]
    out: Option<PathBuf>,
    /// Also record every topic the node publishes into this rosbag2 directory (MCAP storage,
    /// sim-time stamps from 0 and `/clock`). Without `--sensor`, the sensors of the
    /// configuration are fitted (the node's defaults).
    #[arg(long, value_name = "DIR")]
    bag: Option<PathBuf>,
    /// metadata.yaml version of the bag: 8 (Humble to Jazzy) or 9 (Jazzy and later).
    #[arg(long, value_name = "8|9", default_value_t = 8, requires = "bag")]
    bag_version: u32,
    /// Longest span of one MCAP chunk, s: a killed writer loses at most the chunk it was
    /// filling (`gearbox_sim bag repair` restores the rest).
    #[arg(
        long,
        value_name = "S",
        default_value_t = 1.0,
        allow_negative_numbers = true,
        requires = "bag"
    )]
    bag_chunk_s: f64,
    /// MCAP chunk compression of the bag: zstd, lz4 or none (Foxglove reads all three).
    #[arg(
        long,
        value_name = "zstd|lz4|none",
        default_value = "zstd",
        requires = "bag"
    )]
    bag_compression: String,
    /// Start a new MCAP file of the bag after this much log time, s; 0 = never.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 0.0,
        allow_negative_numbers = true,
        requires = "bag"
    )]
    bag_max_duration_s: f64,
    /// Start a new MCAP file of the bag before one exceeds this size, MiB (at least 1); 0 = never.
    #[arg(
        long,
        value_name = "MIB",
        default_value_t = 0.0,
        allow_negative_numbers = true,
        requires = "bag"
    )]
    bag_max_size_mib: f64,
    /// Namespace of the recorded topics (`/clock` and `/diagnostics` stay absolute).
    #[arg(long, value_name = "NS", default_value = "/gearbox", requires = "bag")]
    bag_namespace: String,
    /// Also draw the time response and the spectrum of the driver's y acceleration (.png/.svg).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

/// Errors of the simulate command.
#[derive(Debug, thiserror::Error)]
pub enum SimulateCommandError {
    /// Bad configuration.
    #[error(transparent)]
    Config(#[from] gearbox_sim_core::config::ConfigError),
    /// The physics rejected an input.
    #[error(transparent)]
    Physics(#[from] PhysicsError),
    /// The engine (sensors, features) rejected the configuration.
    #[error(transparent)]
    Engine(#[from] gearbox_sim_core::sim::SimError),
    /// A flag value is not acceptable.
    #[error("{flag} {value}: {reason}")]
    Flag {
        /// The flag.
        flag: &'static str,
        /// Its value.
        value: String,
        /// Why.
        reason: String,
    },
    /// The plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The topic settings are invalid.
    #[error(transparent)]
    Topics(#[from] gearbox_sim_ros::topics::TopicError),
    /// The bag could not be written.
    #[error("--bag: {0}")]
    Bag(#[from] BagError),
    /// Writing failed.
    #[error("writing the output")]
    Io(#[from] std::io::Error),
}

/// Usage unless writing failed or the bag could not be written for another reason than its
/// settings.
impl super::CommandError for SimulateCommandError {
    fn kind(&self) -> super::ErrorKind {
        super::error::usage_if(match self {
            SimulateCommandError::Io(_) => false,
            SimulateCommandError::Bag(e) => matches!(
                e,
                BagError::DirectoryNotEmpty { .. } | BagError::InvalidConfig { .. }
            ),
            _ => true,
        })
    }
}

/// `--bag-max-duration-s` and `--bag-max-size-mib` (0 = no limit), each checked by name.
fn split_flags(duration_s: f64, size_mib: f64) -> Result<SplitConfig, SimulateCommandError> {
    if !(duration_s.is_finite() && duration_s >= 0.0) {
        return Err(flag_error(
            "--bag-max-duration-s",
            duration_s,
            "must be finite and >= 0 (0 = no split)",
        ));
    }
    if !(size_mib.is_finite() && (size_mib == 0.0 || size_mib >= 1.0)) {
        return Err(flag_error(
            "--bag-max-size-mib",
            size_mib,
            "must be 0 (no split) or at least 1 MiB",
        ));
    }
    SplitConfig::from_limits(duration_s, size_mib)
        .map_err(|e| flag_error("--bag-max-size-mib", size_mib, &e.to_string()))
}

fn flag_error(flag: &'static str, value: impl ToString, reason: &str) -> SimulateCommandError {
    SimulateCommandError::Flag {
        flag,
        value: value.to_string(),
        reason: reason.to_owned(),
    }
}

/// The scenario the flags describe (each change only when both of its flags are given).
fn scenario_of(args: &SimulateArgs) -> Scenario {
    let pair = |a: Option<f64>, b: Option<f64>| a.zip(b);
    Scenario {
        crack_growth: pair(args.crack_growth_to_m, args.crack_growth_duration_s).map(
            |(to_m, duration_s)| CrackGrowth {
                to_m,
                duration_s,
                start_s: args.crack_growth_start_s,
            },
        ),
        torque_steps: match pair(args.torque_step_nm, args.torque_step_at_s) {
            Some((torque, at)) => TorqueSteps {
                at_s: vec![at],
                torque_nm: vec![torque],
            },
            None => TorqueSteps::default(),
        },
        speed_ramp: pair(args.speed_ramp_to_rpm, args.speed_ramp_s).map(|(to_rpm, duration_s)| {
            SpeedRamp {
                to_rpm,
                duration_s,
                start_s: args.speed_ramp_start_s,
            }
        }),
    }
}

/// A scenario's rejection as the flag that set the value, in this command's words.
fn scenario_flag_error(args: &SimulateArgs, error: ScenarioError) -> SimulateCommandError {
    use ScenarioInput as I;
    let (flag, value): (&'static str, Option<f64>) = match error.input() {
        Some(I::CrackGrowthToM) => ("--crack-growth-to-m", args.crack_growth_to_m),
        Some(I::CrackGrowthDurationS) => {
            ("--crack-growth-duration-s", args.crack_growth_duration_s)
        }
        Some(I::CrackGrowthStartS) => ("--crack-growth-start-s", Some(args.crack_growth_start_s)),
        Some(I::SpeedRampToRpm) => ("--speed-ramp-to-rpm", args.speed_ramp_to_rpm),
        Some(I::SpeedRampDurationS) => ("--speed-ramp-s", args.speed_ramp_s),
        Some(I::SpeedRampStartS) => ("--speed-ramp-start-s", Some(args.speed_ramp_start_s)),
        Some(I::TorqueStepsAtS) => ("--torque-step-at-s", args.torque_step_at_s),
        Some(I::TorqueStepsTorqueNm) | None => ("--torque-step-nm", args.torque_step_nm),
    };
    let reason = match &error {
        ScenarioError::BadTime { .. } => "must be a finite non-negative number of seconds".into(),
        ScenarioError::BadDepth { .. } => "must be a non-negative depth".into(),
        ScenarioError::OutOfRange { range, .. } => format!("must be in {range}"),
        ScenarioError::SeveredTooth { error, .. } => error.to_string(),
        other => other.to_string(),
    };
    flag_error(
        flag,
        value.map_or_else(String::new, |v| v.to_string()),
        &reason,
    )
}

/// The validated inputs of a run.
pub struct SimulationPlan {
    /// The configuration.
    pub config: GearboxConfig,
    /// The inputs over time.
    pub schedule: InputSchedule,
    /// Output samples.
    pub samples: u64,
    /// The bag to record, if any: directory, options, topic namespace.
    pub bag: Option<(PathBuf, BagConfig, String)>,
}

/// Turns the flags into a validated configuration and schedule (no work done yet).
pub fn plan(args: &SimulateArgs) -> Result<SimulationPlan, SimulateCommandError> {
    use gearbox_sim_core::config::{ParamValue, ValueSource};
    let mut config =
        GearboxConfig::load(args.config.params_file.as_deref(), &args.config.node_name)?;
    let mut extra: Vec<(&str, Option<f64>)> = vec![
        ("load_torque_nm", args.load_torque_nm),
        ("driver_speed_rpm", args.driver_speed_rpm),
        ("simulation.sample_rate_hz", args.sample_rate_hz),
        ("simulation.settling_time_s", args.settling_s),
    ];
    extra.retain(|(_, v)| v.is_some());
    if let Some(mode) = &args.integrator {
        if IntegratorMode::parse(mode).is_none() {
            return Err(flag_error(
                "--integrator",
                mode,
                "must be `fast` or `reference`",
            ));
        }
        config.apply(
            "simulation.integrator",
            &ParamValue::String(mode.clone()),
            &ValueSource::CommandLine,
        )?;
    }
    if let Some(m) = args.oversampling {
        config.apply(
            "simulation.oversampling",
            &ParamValue::Integer(i64::from(m)),
            &ValueSource::CommandLine,
        )?;
    }
    match args.sensor.as_deref() {
        // A bag holds the node's topics, so it keeps the configured sensors.
        None if args.bag.is_some() => {}
        None | Some("none") => {
            config.sensors.driver.enabled = false;
            config.sensors.driven.enabled = false;
        }
        Some(name) => {
            let preset = name
                .parse::<gearbox_sim_core::sensor::SensorPreset>()
                .map_err(|e| flag_error("--sensor", name, &format!("{e} (or none)")))?;
            config.sensors.driver.enabled = true;
            config.sensors.driver.preset = preset;
            config.sensors.driven.preset = preset;
        }
    }
    if let Some(seed) = args.seed {
        config.sensors.seed = seed;
    }
    args.config.apply_overrides(&mut config, &extra)?;
    if gearbox_sim_core::scenario::validate_run_duration_s(args.duration_s).is_err() {
        return Err(flag_error(
            "--duration-s",
            args.duration_s,
            "must be in (0, 1e6] s",
        ));
    }
    let schedule = scenario_of(args)
        .schedule(&config, &ValueSource::CommandLine)
        .map_err(|e| scenario_flag_error(args, e))?;
    schedule.validate()?;
    let samples = (args.duration_s * config.simulation.sample_rate_hz).round() as u64;
    if samples == 0 {
        return Err(flag_error(
            "--duration-s",
            args.duration_s,
            "is shorter than one sample",
        ));
    }
    if let Some(path) = &args.plot {
        match path.extension().and_then(|e| e.to_str()) {
            Some("png" | "svg") => {}
            _ => {
                return Err(flag_error(
                    "--plot",
                    path.display(),
                    "must end in .png or .svg",
                ));
            }
        }
    }
    let bag = match &args.bag {
        None => None,
        Some(dir) => {
            let metadata_version = super::bag::metadata_version(args.bag_version)
                .ok_or_else(|| flag_error("--bag-version", args.bag_version, "must be 8 or 9"))?;
            if !(args.bag_chunk_s.is_finite()
                && args.bag_chunk_s > 0.0
                && args.bag_chunk_s <= 3600.0)
            {
                return Err(flag_error(
                    "--bag-chunk-s",
                    args.bag_chunk_s,
                    "must be in (0, 3600] s",
                ));
            }
            let compression = ChunkCompression::parse(&args.bag_compression).map_err(|_| {
                flag_error(
                    "--bag-compression",
                    &args.bag_compression,
                    "must be zstd, lz4 or none",
                )
            })?;
            let split = split_flags(args.bag_max_duration_s, args.bag_max_size_mib)?;
            let bag_config = BagConfig {
                metadata_version,
                chunk_duration_ns: (args.bag_chunk_s * 1e9).round() as u64,
                compression,
                split,
                ..BagConfig::default()
            };
            bag_config.validate()?;
            gearbox_sim_core::config::ros_names::validate_namespace(&args.bag_namespace).map_err(
                |e| {
                    flag_error(
                        "--bag-namespace",
                        &args.bag_namespace,
                        &format!("must be `/` or an absolute ROS namespace: {e}"),
                    )
                },
            )?;
            // The root is the empty prefix of the topic names.
            let namespace = match args.bag_namespace.as_str() {
                "/" => String::new(),
                ns => ns.to_string(),
            };
            Some((dir.clone(), bag_config, namespace))
        }
    };
    Ok(SimulationPlan {
        config,
        schedule,
        samples,
        bag,
    })
}

/// Keeps what the plot needs with bounded memory: the first 0.1 s of the time response and
/// (for the spectrum) up to 2^18 samples of a_y.
struct PlotBuffer {
    time: Vec<(f64, f64)>,
    accel: Vec<f64>,
    time_limit: usize,
    accel_limit: usize,
}

impl PlotBuffer {
    /// Keeps the driver's y acceleration of a row (the sensor's when fitted).
    fn push(&mut self, row: &CsvRow<'_>) {
        let a_y = row
            .sensors
            .first()
            .map_or(row.model.driver_accel_mps2[1], |x| x.accel_mps2[1]);
        if self.time.len() < self.time_limit {
            self.time.push((row.model.time_s, a_y));
        }
        if self.accel.len() < self.accel_limit {
            self.accel.push(a_y);
        }
    }

    /// The one-sided amplitude spectrum 2|X_k|/N (rectangular window, mean removed) of the kept
    /// samples at rate `fs`, up to `max_freq`.
    fn spectrum(&self, fs: f64, max_freq: f64) -> Vec<(f64, f64)> {
        let n = self.accel.len();
        let mean = self.accel.iter().sum::<f64>() / n.max(1) as f64;
        let centred: Vec<f64> = self.accel.iter().map(|&a| a - mean).collect();
        let bins = SpectrumAnalyzer::new().complex_spectrum(&centred, SpectralWindow::Rectangular);
        bins[..n / 2]
            .iter()
            .enumerate()
            .map(|(k, c)| (k as f64 * fs / n as f64, 2.0 * c.norm() / n as f64))
            .filter(|(f, _)| *f <= max_freq)
            .collect()
    }
}

/// Where the CSV goes: a file through the pipelined writer, stdout directly.
enum CsvOut<'a> {
    File(PipelinedCsvWriter),
    Stdout(CsvWriter<Box<dyn Write + 'a>>),
}

impl CsvOut<'_> {
    fn write(&mut self, row: &CsvRow<'_>) -> std::io::Result<()> {
        match self {
            CsvOut::File(csv) => csv.write(row),
            CsvOut::Stdout(csv) => csv.write(row),
        }
    }
}

/// Runs the command.
pub fn run(args: &SimulateArgs, out: &mut dyn Write) -> Result<(), SimulateCommandError> {
    let plan = plan(args)?;
    let mut engine = Gearbox::new(&plan.config, plan.schedule.clone())?;
    let fitted: Vec<GearSide> = [GearSide::Driver, GearSide::Driven]
        .into_iter()
        .filter(|&side| engine.sensor(side).is_some())
        .collect();
    let model_rate = engine.model_rate_hz();
    // Rows follow the sensors' clock when sensors are fitted (their output data rate may not be
    // the model's, e.g. the IIS3DWB's 26.667 kHz): model columns are then interpolated.
    let row_rate = match fitted.first() {
        Some(&side) => engine.sensor_rate_hz(side).unwrap_or(model_rate),
        None => model_rate,
    };
    if let [a, b] = fitted[..]
        && engine.sensor_rate_hz(a) != engine.sensor_rate_hz(b)
    {
        return Err(flag_error(
            "--sensor",
            args.sensor.as_deref().unwrap_or("(params file)"),
            "both fitted sensors must have the same output data rate for one CSV",
        ));
    }
    let rows = (args.duration_s * row_rate).round() as u64;
    let progress = progress_bar(rows);
    let mut recorder = match &plan.bag {
        Some((dir, bag_config, namespace)) => Some(
            TopicRecorder::create(
                dir,
                bag_config.clone(),
                &plan.config,
                &engine,
                namespace,
                &offline_topic_settings(),
            )
            .map_err(|e| match e {
                RecorderError::Topics(e) => SimulateCommandError::Topics(e),
                RecorderError::Bag(e) => SimulateCommandError::Bag(e),
            })?,
        ),
        None => None,
    };
    // With a bag, CSV only into an explicit --out. A file is formatted and written on a thread
    // of its own, beside the simulation (the same bytes).
    let layout = CsvLayout::for_config(&plan.config, &fitted);
    let mut csv: Option<CsvOut<'_>> = match &args.out {
        Some(path) => {
            let file = std::io::BufWriter::new(std::fs::File::create(path)?);
            Some(CsvOut::File(PipelinedCsvWriter::new(file, layout)?))
        }
        None if recorder.is_some() => None,
        None => Some(CsvOut::Stdout(CsvWriter::new(
            Box::new(out) as Box<dyn Write>,
            layout,
        )?)),
    };
    let mut plot = args.plot.as_ref().map(|_| PlotBuffer {
        time: Vec::new(),
        accel: Vec::new(),
        time_limit: (0.1 * row_rate).ceil() as usize,
        accel_limit: 1 << 18,
    });
    let offline = OfflineRun {
        rows,
        recorded_samples: if recorder.is_some() { plan.samples } else { 0 },
    };
    offline.drive(
        &mut engine,
        |block, engine| match &mut recorder {
            Some(recorder) => Ok(recorder.push(block, engine)?),
            None => Ok(()),
        },
        |row| -> Result<(), SimulateCommandError> {
            // The plot follows the CSV rows (none without a CSV).
            let Some(csv) = &mut csv else {
                return Ok(());
            };
            if let Some(p) = &mut plot {
                p.push(row);
            }
            Ok(csv.write(row)?)
        },
        |written| {
            if let Some(bar) = &progress {
                bar.set_position(written);
            }
        },
    )?;
    match csv {
        Some(CsvOut::File(csv)) => {
            Sink::finish(csv)?;
        }
        Some(CsvOut::Stdout(csv)) => {
            Sink::finish(csv)?;
        }
        None => {}
    }
    if let Some(bar) = progress {
        bar.finish_and_clear();
    }
    if let Some(recorder) = recorder {
        let summary = recorder.finish()?;
        eprintln!(
            "gearbox_sim: bag {}: {} messages on {} topics, {:.3} s",
            summary.dir.display(),
            summary.message_count,
            summary.messages_per_topic.len(),
            summary.duration_ns as f64 * 1e-9
        );
    }
    report_clipping(&engine);
    report_fallback(engine.dynamics());
    if let (Some(path), Some(p)) = (&args.plot, plot) {
        draw(path, &plan.config, &p, row_rate)?;
    }
    Ok(())
}

/// One summary line per fitted sensor on stderr (samples, and samples clamped at full scale per
/// axis), and a warning line per sensor that clipped: its samples, and every feature computed
/// from them, are then partly a measure of the clipping.
fn report_clipping(engine: &Gearbox) {
    for line in clipping_lines(engine) {
        eprintln!("{line}");
    }
}

/// The lines [`report_clipping`] prints.
fn clipping_lines(engine: &Gearbox) -> Vec<String> {
    let mut lines = Vec::new();
    for side in [GearSide::Driver, GearSide::Driven] {
        let Some(sensor) = engine.sensor(side) else {
            continue;
        };
        let config = sensor.config();
        let samples = sensor.samples_emitted();
        let counts = sensor.saturation_counts();
        let percent = |n: u64| 100.0 * n as f64 / samples.max(1) as f64;
        let range = config
            .full_scale_g
            .map_or_else(|| "no range".to_string(), |g| format!("+-{g} g"));
        let per_axis = ["x", "y", "z"]
            .iter()
            .zip(counts)
            .map(|(axis, n)| format!("{axis} {n} ({:.3} %)", percent(n)))
            .collect::<Vec<_>>()
            .join(", ");
        let location = engine.sensor_location(side).map_or("", |l| l.as_str());
        lines.push(format!(
            "gearbox_sim: sensor {} ({} at {location}, {range}): {samples} samples; saturated: {per_axis}",
            side.as_str(),
            config.preset,
        ));
        if counts.iter().any(|&n| n > 0) {
            let worst = (0..3).max_by_key(|&axis| counts[axis]).unwrap_or(0);
            lines.push(format!(
                "gearbox_sim: warning: the {} sensor clipped at its {range} full scale ({} of {samples} {} samples, {:.1} %): its samples and the features computed from them are partly clipping",
                side.as_str(),
                counts[worst],
                ["x", "y", "z"][worst],
                percent(counts[worst]),
            ));
        }
    }
    lines
}

fn report_fallback(sim: &DynamicsSimulator) {
    let stats = sim.stats();
    if sim.settings().integrator == IntegratorMode::Fast && stats.fallback_samples > 0 {
        eprintln!(
            "gearbox_sim: note: {} samples used the general RK4 (speed changing, or no whole \
             number of samples in up to {} revolutions of the cracked gear at this speed and rate)",
            stats.fallback_samples,
            gearbox_sim_core::physics::transition::MAX_TABLE_PERIODS,
        );
    }
}

fn progress_bar(samples: u64) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() || samples < 200_000 {
        return None;
    }
    let bar = indicatif::ProgressBar::new(samples);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{spinner} simulating [{bar:40}] {pos}/{len} samples ({eta})",
    ) {
        bar.set_style(style);
    }
    Some(bar)
}

fn draw(
    path: &std::path::Path,
    config: &GearboxConfig,
    p: &PlotBuffer,
    fs: f64,
) -> Result<(), PlotError> {
    let n = p.accel.len();
    let spectrum = p.spectrum(fs, (fs / 2.0).min(6000.0));
    let title = format!(
        "Driver y acceleration, crack {} mm, {} N m, {} rpm",
        config.crack.depth_m * 1e3,
        config.operating.load_torque_nm,
        config.operating.driver_speed_rpm
    );
    let time_chart = Chart::new(
        &title,
        "time after settling [s]",
        "a_y driver [m/s^2]",
        vec![Series {
            label: String::new(),
            points: p.time.clone(),
        }],
    );
    let mut spectrum_chart = Chart::new(
        &format!(
            "Amplitude spectrum 2|X|/N, rectangular window, {} samples ({:.3} Hz bins)",
            n,
            fs / n as f64
        ),
        "frequency [Hz]",
        "amplitude [m/s^2]",
        vec![Series {
            label: String::new(),
            points: spectrum,
        }],
    );
    spectrum_chart.log_y = true;
    // Six decades below the highest line: the rest is the rounding floor (~1e-14).
    let peak = spectrum_chart.series[0]
        .points
        .iter()
        .map(|p| p.1)
        .fold(0.0, f64::max);
    if peak > 0.0 {
        spectrum_chart.y_range = Some((peak * 1e-6, peak * 2.0));
    }
    draw_charts(path, &[time_chart, spectrum_chart], 1400, 900)
}
