//! `gearbox_sim scenario run|score|check`: the test bench for diagnostic nodes
//! (docs/scenarios.md).
//!
//! Contract: `run FILE` runs the node on the scenario (ROS arguments after `--ros-args`, the
//! node under test optionally started from the arguments after `--`), records one bag of
//! everything the node publishes plus the watched outputs, and scores it; `score BAG` scores
//! a recorded bag on its own; `check FILE...` only validates. The report goes to stdout (a
//! one-screen summary, or JSON with `--format json`), `score.json` and the timeline picture
//! beside it. Exit codes: 0 every pass criterion holds, 1 one fails (or the run failed), 2 a
//! bad scenario file, flag or parameter (the message names the key and the file).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use clap::{Args, Subcommand, ValueEnum};

use super::error::{CommandError, ErrorKind, usage_if};
use gearbox_sim_core::config::ParamValue;
use gearbox_sim_core::scenario::MAX_RUN_DURATION_S;
use gearbox_sim_core::scenario::bench::{
    BenchScenario, Level, RunRecord, ScenarioFileError, Watch, WatchKind,
};
use gearbox_sim_core::scenario::score::{
    Observation, OutputScore, TruthSample, level_spans, score_output,
};
use gearbox_sim_ros::node::{NodeRunError, RunOptions};
use gearbox_sim_ros::ros::RosArgs;
use gearbox_sim_ros::ros::args::ParamOverride;
use gearbox_sim_ros::scenario::read::{BenchBagError, read_run};
use gearbox_sim_ros::scenario::{BenchRun, RUN_RECORD, SCENARIO_COPY};
use gearbox_sim_study::plot::{Chart, PlotError, Series, draw_charts};

/// Flags of `gearbox_sim scenario`.
#[derive(Debug, Args)]
pub struct ScenarioArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: ScenarioCommand,
}

/// The scenario subcommands.
#[derive(Debug, Subcommand)]
pub enum ScenarioCommand {
    /// Run the node on a scenario, record it and the watched outputs of the node under test
    /// into one bag, and score them.
    Run(RunArgs),
    /// Score a bag recorded by `scenario run`.
    Score(ScoreArgs),
    /// Validate scenario files (no run).
    Check(CheckArgs),
}

/// Report formats on stdout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ReportFormat {
    /// The one-screen summary.
    Text,
    /// The full scores as JSON.
    Json,
}

/// Where the report goes.
#[derive(Debug, Args, Clone)]
pub struct ReportArgs {
    /// Format of the report on stdout.
    #[arg(long, value_enum, default_value = "text")]
    pub format: ReportFormat,
    /// Write the scores as JSON to this file (default for `run`: score.json in the bag).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Draw the timeline (truth depth and each output's level) into this .svg or .png (default
    /// for `run`: timeline.svg in the bag).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
}

/// Flags of `gearbox_sim scenario run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario file (YAML).
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// A watched output: `TOPIC` (the scenario's watch of that topic, else a
    /// diagnostic_msgs/DiagnosticArray, worst status) or `TOPIC=KIND[,key=value...]` with KIND
    /// diagnostics (status=NAME), bool (alarm_level=warn|error), float64 (warn=X,error=Y) or
    /// features (field=NAME,warn=X,error=Y); repeatable (default: the scenario's `watch`).
    #[arg(long, value_name = "TOPIC[=KIND,...]")]
    pub watch: Vec<String>,
    /// The bag directory to record into (must not exist or be empty) (default: <name>_bag).
    #[arg(long, value_name = "DIR")]
    pub bag: Option<PathBuf>,
    /// Override the scenario's realtime factor (0 = as fast as possible).
    #[arg(long, value_name = "X")]
    pub realtime_factor: Option<f64>,
    /// Override the scenario's duration, s of simulated time.
    #[arg(long, value_name = "S")]
    pub duration_s: Option<f64>,
    /// Wall time between starting the node under test (after `--`) and the scenario, s.
    #[arg(long, value_name = "S", default_value_t = 2.0)]
    pub startup_s: f64,
    /// The report.
    #[command(flatten)]
    pub report: ReportArgs,
    /// The node under test and its arguments: started before the scenario, stopped (SIGTERM)
    /// after it; its stdout goes to stderr.
    #[arg(last = true, value_name = "COMMAND")]
    pub command: Vec<String>,
}

/// Flags of `gearbox_sim scenario score`.
#[derive(Debug, Args)]
pub struct ScoreArgs {
    /// The bag directory of a `scenario run`.
    #[arg(value_name = "BAG")]
    pub bag: PathBuf,
    /// The report.
    #[command(flatten)]
    pub report: ReportArgs,
}

/// Flags of `gearbox_sim scenario check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Scenario files.
    #[arg(value_name = "FILE", required = true)]
    pub files: Vec<PathBuf>,
}

/// Errors of the scenario command.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioCommandError {
    /// A scenario file (or bench record) could not be read.
    #[error("{path}: cannot read")]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A scenario file is invalid.
    #[error("{path}: {error}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The key and why.
        error: ScenarioFileError,
    },
    /// A flag is invalid.
    #[error("{flag} {value}: {reason}")]
    Flag {
        /// The flag.
        flag: &'static str,
        /// Its value.
        value: String,
        /// Why.
        reason: String,
    },
    /// The node under test could not be started.
    #[error("cannot start the node under test `{command}`")]
    Spawn {
        /// The command.
        command: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The run failed.
    #[error(transparent)]
    Node(#[from] NodeRunError),
    /// The bag could not be read.
    #[error(transparent)]
    Bag(#[from] BenchBagError),
    /// A report file could not be written.
    #[error("{path}: cannot write")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The timeline could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A pass criterion failed.
    #[error("scenario {name}: {failed} pass criteria failed")]
    Failed {
        /// The scenario.
        name: String,
        /// How many.
        failed: usize,
    },
    /// Writing the report to stdout failed.
    #[error("writing the output")]
    Io(#[from] std::io::Error),
}

impl CommandError for ScenarioCommandError {
    fn kind(&self) -> ErrorKind {
        match self {
            ScenarioCommandError::Node(e) => usage_if(e.is_usage()),
            other => usage_if(matches!(
                other,
                ScenarioCommandError::Read { .. }
                    | ScenarioCommandError::Invalid { .. }
                    | ScenarioCommandError::Flag { .. }
                    | ScenarioCommandError::Spawn { .. }
            )),
        }
    }
}

/// Runs `gearbox_sim scenario`.
pub fn run(
    args: &ScenarioArgs,
    ros: &RosArgs,
    out: &mut dyn Write,
) -> Result<(), ScenarioCommandError> {
    match &args.command {
        ScenarioCommand::Run(a) => run_scenario(a, ros, out),
        ScenarioCommand::Score(a) => score_bag(&a.bag, &a.report, out, false),
        ScenarioCommand::Check(a) => {
            for path in &a.files {
                let scenario = load(path)?;
                validate_on_node(&scenario, path, ros)?;
                writeln!(
                    out,
                    "{}: ok ({}, {} s, {} watched outputs, {} severities)",
                    path.display(),
                    scenario.name,
                    scenario.duration_s,
                    scenario.watch.len(),
                    scenario.criteria.severities.len()
                )?;
            }
            Ok(())
        }
    }
}

fn read_text(path: &Path) -> Result<String, ScenarioCommandError> {
    std::fs::read_to_string(path).map_err(|source| ScenarioCommandError::Read {
        path: path.to_owned(),
        source,
    })
}

/// Reads and validates a scenario file.
pub fn load(path: &Path) -> Result<BenchScenario, ScenarioCommandError> {
    BenchScenario::parse(&read_text(path)?).map_err(|error| ScenarioCommandError::Invalid {
        path: path.to_owned(),
        error,
    })
}

/// The watched outputs: `--watch` (a bare topic the file watches keeps the file's rule), else
/// the file's.
fn watches(scenario: &BenchScenario, args: &[String]) -> Result<Vec<Watch>, ScenarioCommandError> {
    if args.is_empty() {
        if scenario.watch.is_empty() {
            return Err(ScenarioCommandError::Flag {
                flag: "--watch",
                value: "(none)".into(),
                reason: "the scenario watches no output: name one with --watch TOPIC".into(),
            });
        }
        return Ok(scenario.watch.clone());
    }
    args.iter()
        .map(|arg| {
            if !arg.contains('=')
                && let Some(w) = scenario.watch.iter().find(|w| &w.topic == arg)
            {
                return Ok(w.clone());
            }
            Watch::parse_arg(arg).map_err(|e| ScenarioCommandError::Flag {
                flag: "--watch",
                value: arg.clone(),
                reason: e.to_string(),
            })
        })
        .collect()
}

/// The node's ROS arguments: the scenario's params files (relative to it) and parameters
/// first, then the command line's, and the realtime factor last.
fn bench_ros_args(
    scenario: &BenchScenario,
    file: &Path,
    ros: &RosArgs,
    realtime_factor: f64,
) -> RosArgs {
    let base = file.parent().unwrap_or(Path::new("."));
    let mut args = ros.clone();
    let mut files: Vec<PathBuf> = scenario.params_files.iter().map(|f| base.join(f)).collect();
    files.extend(ros.params_files.iter().cloned());
    args.params_files = files;
    let own = |name: &str, value: &ParamValue| ParamOverride {
        node: None,
        name: name.to_string(),
        value: gearbox_sim_ros::node::params::to_ros_value(value),
    };
    let mut params: Vec<ParamOverride> = scenario.params.iter().map(|(n, v)| own(n, v)).collect();
    params.extend(ros.params.iter().cloned());
    params.push(own("realtime_factor", &ParamValue::Double(realtime_factor)));
    args.params = params;
    args
}

/// The node's parameters of `scenario` (with the command line's ROS arguments) and its
/// timeline on that configuration, checked without starting anything.
fn validate_on_node(
    scenario: &BenchScenario,
    file: &Path,
    ros: &RosArgs,
) -> Result<RosArgs, ScenarioCommandError> {
    let ros_args = bench_ros_args(scenario, file, ros, scenario.realtime_factor);
    let setup =
        gearbox_sim_ros::node::NodeSetup::from_ros_args(&ros_args).map_err(NodeRunError::from)?;
    scenario
        .timeline
        .schedule(
            &setup.gearbox,
            &gearbox_sim_core::config::ValueSource::Configuration,
        )
        .map_err(|error| ScenarioCommandError::Invalid {
            path: file.to_owned(),
            error,
        })?;
    Ok(ros_args)
}

fn check_flag(
    flag: &'static str,
    value: f64,
    ok: bool,
    reason: &str,
) -> Result<(), ScenarioCommandError> {
    if ok {
        Ok(())
    } else {
        Err(ScenarioCommandError::Flag {
            flag,
            value: value.to_string(),
            reason: reason.to_string(),
        })
    }
}

/// The node under test, stopped with SIGTERM (then killed) when dropped.
struct NodeUnderTest(Child);

impl Drop for NodeUnderTest {
    fn drop(&mut self) {
        let pid = nix::unistd::Pid::from_raw(self.0.id() as i32);
        let _ = nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGTERM);
        for _ in 0..50 {
            if matches!(self.0.try_wait(), Ok(Some(_))) {
                return;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn start_node_under_test(
    command: &[String],
) -> Result<Option<NodeUnderTest>, ScenarioCommandError> {
    let Some((program, rest)) = command.split_first() else {
        return Ok(None);
    };
    let spawn_error = |source| ScenarioCommandError::Spawn {
        command: command.join(" "),
        source,
    };
    // Its stdout goes to our stderr: stdout is the report's.
    let stdout = {
        use std::os::fd::AsFd;
        std::io::stderr().as_fd().try_clone_to_owned()
    }
    .map_err(spawn_error)?;
    let child = Command::new(program)
        .args(rest)
        .stdin(Stdio::null())
        .stdout(Stdio::from(stdout))
        .spawn()
        .map_err(spawn_error)?;
    Ok(Some(NodeUnderTest(child)))
}

fn run_scenario(
    args: &RunArgs,
    ros: &RosArgs,
    out: &mut dyn Write,
) -> Result<(), ScenarioCommandError> {
    let text = read_text(&args.file)?;
    let mut scenario =
        BenchScenario::parse(&text).map_err(|error| ScenarioCommandError::Invalid {
            path: args.file.clone(),
            error,
        })?;
    if let Some(f) = args.realtime_factor {
        check_flag(
            "--realtime-factor",
            f,
            f.is_finite() && f >= 0.0,
            "must be >= 0 (0 = as fast as possible)",
        )?;
        scenario.realtime_factor = f;
    }
    if let Some(d) = args.duration_s {
        check_flag(
            "--duration-s",
            d,
            d > 0.0 && d <= MAX_RUN_DURATION_S,
            &format!("must be in (0, {MAX_RUN_DURATION_S:e}] s"),
        )?;
        scenario.duration_s = d;
    }
    check_flag(
        "--startup-s",
        args.startup_s,
        args.startup_s.is_finite() && args.startup_s >= 0.0,
        "must be >= 0",
    )?;
    let watch = watches(&scenario, &args.watch)?;
    let bag = args
        .bag
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{}_bag", scenario.name)));
    // Before the node under test starts: a bad parameter costs no process.
    let ros_args = validate_on_node(&scenario, &args.file, ros)?;
    let node_under_test = start_node_under_test(&args.command)?;
    if node_under_test.is_some() {
        std::thread::sleep(Duration::from_secs_f64(args.startup_s));
    }
    let options = RunOptions {
        record: Some(bag.clone()),
        duration_s: Some(scenario.duration_s),
        bench: Some(BenchRun {
            timeline: scenario.timeline.clone(),
            watch: watch.clone(),
        }),
        ..RunOptions::default()
    };
    let summary = gearbox_sim_ros::node::run(&ros_args, &options)?;
    drop(node_under_test);
    let record = RunRecord {
        epoch_ns: summary.epoch_ns,
        simulated_s: summary.simulated_s,
        bench_node: summary.node_name.clone(),
        watch,
    };
    let write = |name: &str, contents: &str| {
        let path = bag.join(name);
        std::fs::write(&path, contents)
            .map_err(|source| ScenarioCommandError::Write { path, source })
    };
    write(SCENARIO_COPY, &text)?;
    write(RUN_RECORD, &record.to_yaml())?;
    score_bag(&bag, &args.report, out, true)
}

/// One watched output's scores with its description, for the report.
struct OutputReport {
    watch: Watch,
    score: OutputScore,
    observations: Vec<Observation>,
}

fn describe(watch: &Watch) -> String {
    match &watch.kind {
        WatchKind::Diagnostics { status: Some(s) } => format!("diagnostics, status \"{s}\""),
        WatchKind::Diagnostics { status: None } => "diagnostics, worst status".into(),
        WatchKind::Bool { alarm_level } => format!("bool, true = {}", alarm_level.as_str()),
        WatchKind::Float64 { warn, error } => match error {
            Some(e) => format!("float64, warn >= {warn}, error >= {e}"),
            None => format!("float64, warn >= {warn}"),
        },
        WatchKind::Features { field, warn, error } => match error {
            Some(e) => format!("features {field}, warn >= {warn}, error >= {e}"),
            None => format!("features {field}, warn >= {warn}"),
        },
    }
}

/// Scores the bag of a bench run; `in_bag`: the report files default into the bag.
fn score_bag(
    bag: &Path,
    report: &ReportArgs,
    out: &mut dyn Write,
    in_bag: bool,
) -> Result<(), ScenarioCommandError> {
    let scenario_path = bag.join(SCENARIO_COPY);
    let scenario = load(&scenario_path)?;
    let record_path = bag.join(RUN_RECORD);
    let record = RunRecord::parse(&read_text(&record_path)?).map_err(|error| {
        ScenarioCommandError::Invalid {
            path: record_path.clone(),
            error,
        }
    })?;
    let recorded = read_run(bag, &record)?;
    let end_s = record.simulated_s;
    let outputs: Vec<OutputReport> = record
        .watch
        .iter()
        .zip(recorded.outputs)
        .map(|(watch, observations)| OutputReport {
            watch: watch.clone(),
            score: score_output(&recorded.truth, &observations, end_s, &scenario.criteria),
            observations,
        })
        .collect();
    let pass = outputs.iter().all(|o| o.score.pass);
    let json = serde_json::json!({
        "scenario": scenario.name,
        "bag": bag.display().to_string(),
        "simulated_s": end_s,
        "pass": pass,
        "outputs": outputs.iter().map(|o| serde_json::json!({
            "topic": o.watch.topic,
            "type": o.watch.kind.type_name(),
            "reading": describe(&o.watch),
            "score": o.score,
        })).collect::<Vec<_>>(),
    });
    let json_text = serde_json::to_string_pretty(&json).expect("JSON of plain data") + "\n";
    let json_path = report
        .json
        .clone()
        .or_else(|| in_bag.then(|| bag.join("score.json")));
    if let Some(path) = json_path {
        std::fs::write(&path, &json_text)
            .map_err(|source| ScenarioCommandError::Write { path, source })?;
    }
    let plot_path = report
        .plot
        .clone()
        .or_else(|| in_bag.then(|| bag.join("timeline.svg")));
    if let Some(path) = plot_path {
        draw_timeline(&path, &scenario, &recorded.truth, &outputs, end_s)?;
    }
    match report.format {
        ReportFormat::Json => out.write_all(json_text.as_bytes())?,
        ReportFormat::Text => write_summary(out, &scenario, bag, end_s, pass, &outputs)?,
    }
    out.flush()?;
    let failed: usize = outputs.iter().map(|o| o.score.failures.len()).sum();
    if pass {
        Ok(())
    } else {
        Err(ScenarioCommandError::Failed {
            name: scenario.name.clone(),
            failed,
        })
    }
}

fn seconds(value: Option<f64>) -> String {
    value.map_or("-".into(), |v| format!("{v:.3} s"))
}

fn write_summary(
    out: &mut dyn Write,
    scenario: &BenchScenario,
    bag: &Path,
    end_s: f64,
    pass: bool,
    outputs: &[OutputReport],
) -> std::io::Result<()> {
    writeln!(
        out,
        "scenario {}: {} ({:.1} s simulated, bag {})",
        scenario.name,
        if pass { "PASS" } else { "FAIL" },
        end_s,
        bag.display()
    )?;
    for o in outputs {
        let s = &o.score;
        writeln!(out, "{} ({})", o.watch.topic, describe(&o.watch))?;
        writeln!(
            out,
            "  {} messages, median period {}, first at {}; {} silent periods, {} level changes, {} flaps ({:.2}/h)",
            s.messages,
            seconds(s.median_period_s),
            seconds(s.first_message_s),
            s.silent_periods.len(),
            s.level_changes,
            s.flaps,
            s.flaps_per_hour
        )?;
        for p in &s.silent_periods {
            writeln!(out, "  silent from {:.3} s to {:.3} s", p.start_s, p.end_s)?;
        }
        writeln!(
            out,
            "  {:<12} {:>9} {:>11} {:>11} {:>11} {:>11} {:>6} {:>22}",
            "severity",
            "depth",
            "crossing",
            "->WARN/ERR",
            "->ERROR",
            "->level",
            "missed",
            "false alarms (/h, s)"
        )?;
        for v in &s.severities {
            writeln!(
                out,
                "  {:<12} {:>6.3} mm {:>11} {:>11} {:>11} {:>11} {:>6} {:>22}",
                v.name,
                v.depth_m * 1e3,
                seconds(v.crossing_s),
                seconds(v.first_alarm_delay_s),
                seconds(v.first_error_delay_s),
                seconds(v.delay_s),
                if v.missed { "yes" } else { "no" },
                format!(
                    "{} ({:.2}, {:.1})",
                    v.false_alarms, v.false_alarms_per_hour, v.false_alarm_time_s
                )
            )?;
        }
        for f in &s.failures {
            writeln!(out, "  FAILED: {f}")?;
        }
    }
    Ok(())
}

/// A level as a plotted value: OK 0, WARN 1, ERROR 2, silent or STALE 3.
fn plotted(level: Option<Level>) -> f64 {
    level.map_or(3.0, |l| f64::from(l.as_byte()))
}

fn draw_timeline(
    path: &Path,
    scenario: &BenchScenario,
    truth: &[TruthSample],
    outputs: &[OutputReport],
    end_s: f64,
) -> Result<(), PlotError> {
    let mut depth = vec![Series {
        label: "truth crack depth".into(),
        points: truth
            .iter()
            .map(|s| (s.time_s, s.crack_depth_m * 1e3))
            .collect(),
    }];
    for s in &scenario.criteria.severities {
        depth.push(Series {
            label: format!("{} ({})", s.name, s.level.as_str()),
            points: vec![(0.0, s.depth_m * 1e3), (end_s, s.depth_m * 1e3)],
        });
    }
    let mut depth_chart = Chart::new(
        &format!("scenario {}: ground truth", scenario.name),
        "simulated time, s",
        "crack depth, mm",
        depth,
    );
    depth_chart.x_range = Some((0.0, end_s));
    let levels: Vec<Series> = outputs
        .iter()
        .map(|o| {
            let mut points = Vec::new();
            for span in level_spans(&o.observations, end_s, scenario.criteria.stale_timeout_s) {
                let y = plotted(span.level);
                points.push((span.span.start_s, y));
                points.push((span.span.end_s, y));
            }
            Series {
                label: o.watch.topic.clone(),
                points,
            }
        })
        .collect();
    let mut level_chart = Chart::new(
        "reported level (0 OK, 1 WARN, 2 ERROR, 3 silent/STALE)",
        "simulated time, s",
        "level",
        levels,
    );
    level_chart.x_range = Some((0.0, end_s));
    level_chart.y_range = Some((-0.2, 3.2));
    draw_charts(path, &[depth_chart, level_chart], 1400, 800)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bare_watch_keeps_the_files_rule_and_none_at_all_is_a_usage_error() {
        let scenario = BenchScenario::parse(
            "name: x\nduration_s: 1\nwatch: [{topic: /d, type: diagnostics, status: \"m: g\"}]",
        )
        .unwrap();
        let got = watches(&scenario, &["/d".into()]).unwrap();
        assert_eq!(got, scenario.watch);
        let got = watches(&scenario, &["/alarm=bool".into()]).unwrap();
        assert_eq!(got[0].kind.type_name(), "std_msgs/msg/Bool");
        let bare = BenchScenario::parse("name: x\nduration_s: 1").unwrap();
        let err = watches(&bare, &[]).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::Usage);
        assert!(err.to_string().starts_with("--watch"), "{err}");
    }
}
