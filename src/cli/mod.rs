//! The command-line tools. Each subcommand turns its raw flags into a validated configuration
//! before any work starts, writes results to stdout (or a file) and diagnostics to stderr.

pub mod bag;
pub mod bench;
mod bench_stages;
pub mod dataset;
pub mod error;
pub mod fault_figures;
pub mod features;
pub mod node;
mod output_file;
pub mod reproduce;
pub mod scenario;
pub mod simulate;
pub mod stiffness;

use std::io::Write;
use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use gearbox_sim_core::config::{
    ConfigError, DEFAULT_NODE_NAME, GearboxConfig, ParamValue, ValueSource,
};
use gearbox_sim_ros::ros::RosArgs;

pub use error::{CliError, CommandError, ErrorKind};

/// gearbox_sim: a spur gear pair with a tooth-root crack, simulated from first principles.
#[derive(Debug, Parser)]
#[command(name = "gearbox_sim", version, about, long_about = None)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Cli {
    /// The node's flags when no subcommand is given.
    #[command(flatten)]
    pub node: node::NodeArgs,
    /// What to do (default: run the ROS 2 node).
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the ROS 2 node (the default): the gearbox in real time on ROS topics. ROS arguments
    /// follow `--ros-args`.
    Node(node::NodeArgs),
    /// Print the time-varying mesh stiffness over one revolution of the cracked gear.
    Stiffness(stiffness::StiffnessArgs),
    /// Compute the gear condition indicators of a CSV recording, window by window.
    Features(features::FeaturesArgs),
    /// List every parameter with its type, default and description.
    Params,
    /// Simulate the gear pair's vibration and write it as CSV.
    Simulate(Box<simulate::SimulateArgs>),
    /// Measure the real-time factor and the error of each integrator mode.
    Bench(bench::BenchArgs),
    /// Regenerate the seed paper's Figures 7-14 and check its claims (PNG, SVG, CSV, JSON).
    Reproduce(reproduce::ReproduceArgs),
    /// Draw one figure per fault type: stiffness over a revolution and housing spectrum vs
    /// healthy (PNG, SVG, CSV, JSON).
    FaultFigures(fault_figures::FaultFiguresArgs),
    /// Generate a labelled dataset (Parquet tables and a manifest) from a sweep spec.
    Dataset(dataset::DatasetArgs),
    /// Work on rosbags (repair a bag whose writer was killed).
    Bag(bag::BagArgs),
    /// The test bench for diagnostic nodes: run a scenario, record, score (docs/scenarios.md).
    Scenario(scenario::ScenarioArgs),
}

/// Runs the parsed command line (`ros`: the ROS arguments split off before clap parsed it),
/// writing results to `out` and flushing it; every command's error comes back as a
/// [`CliError`], which decides the exit code.
pub fn run(cli: &Cli, ros: &RosArgs, out: &mut dyn Write) -> Result<(), CliError> {
    match &cli.command {
        None => node::run(&cli.node, ros).map(|_| ())?,
        Some(Command::Node(args)) => node::run(args, ros).map(|_| ())?,
        Some(Command::Stiffness(args)) => stiffness::run(args, out)?,
        Some(Command::Features(args)) => features::run(args, out)?,
        Some(Command::Params) => print_params(out)?,
        Some(Command::Simulate(args)) => simulate::run(args, out)?,
        Some(Command::Reproduce(args)) => reproduce::run(args, out)?,
        Some(Command::Bench(args)) => bench::run(args, out)?,
        Some(Command::FaultFigures(args)) => fault_figures::run(args, out)?,
        Some(Command::Dataset(args)) => dataset::run(args, out)?,
        Some(Command::Bag(args)) => bag::run(args, out)?,
        Some(Command::Scenario(args)) => scenario::run(args, ros, out)?,
    }
    out.flush()?;
    Ok(())
}

/// Flags shared by the commands that build a gearbox configuration.
#[derive(Debug, Args, Clone)]
pub struct ConfigArgs {
    /// ROS 2 params file (the node's format); the built-in defaults apply without one.
    #[arg(long, value_name = "FILE")]
    pub params_file: Option<PathBuf>,
    /// Fully qualified node name whose sections of the params file apply.
    #[arg(long, value_name = "NAME", default_value = DEFAULT_NODE_NAME)]
    pub node_name: String,
    /// Crack depth in metres (overrides the file).
    #[arg(long, value_name = "Q", allow_negative_numbers = true)]
    pub crack_depth_m: Option<f64>,
    /// Crack inclination in degrees (overrides the file).
    #[arg(long, value_name = "A", allow_negative_numbers = true)]
    pub crack_angle_deg: Option<f64>,
    /// Set any gearbox parameter (`gearbox_sim params`), value as in a params file, e.g.
    /// `--set spall.depth_m=0.0002`; repeatable, applied after the file and in order.
    #[arg(long = "set", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub set: Vec<String>,
}

impl ConfigArgs {
    /// Loads the file, applies the flag overrides, validates once.
    pub fn load(&self) -> Result<GearboxConfig, ConfigError> {
        let mut config = GearboxConfig::load(self.params_file.as_deref(), &self.node_name)?;
        self.apply_overrides(&mut config, &[])?;
        Ok(config)
    }

    /// Applies this struct's overrides plus `extra` (name, value) pairs from other flags.
    pub fn apply_overrides(
        &self,
        config: &mut GearboxConfig,
        extra: &[(&str, Option<f64>)],
    ) -> Result<(), ConfigError> {
        let flags = [
            ("crack_depth_m", self.crack_depth_m),
            ("crack_angle_deg", self.crack_angle_deg),
        ];
        for (name, value) in flags.iter().chain(extra) {
            if let Some(v) = value {
                config.apply(name, &ParamValue::Double(*v), &ValueSource::CommandLine)?;
            }
        }
        for assignment in &self.set {
            let invalid = |reason: String| ConfigError::Invalid {
                name: assignment.clone(),
                origin: ValueSource::CommandLine,
                reason,
            };
            let (name, text) = assignment
                .split_once('=')
                .ok_or_else(|| invalid("--set takes NAME=VALUE".into()))?;
            let value = ParamValue::from_yaml_text(text)
                .map_err(|e| invalid(format!("value `{text}`: {e}")))?;
            config.apply(name.trim(), &value, &ValueSource::CommandLine)?;
        }
        config.validate_from(&ValueSource::CommandLine)
    }
}

/// `gearbox_sim params`: the parameter table (Markdown, so it pastes into docs).
pub fn print_params(out: &mut dyn std::io::Write) -> std::io::Result<()> {
    let defaults = GearboxConfig::default();
    writeln!(
        out,
        "| parameter | type | default | run time | description |"
    )?;
    writeln!(out, "|---|---|---|---|---|")?;
    for (spec, value) in defaults.parameters() {
        let runtime = match spec.mutability {
            gearbox_sim_core::config::Mutability::Runtime => "settable",
            gearbox_sim_core::config::Mutability::StartupOnly => "start-up only",
        };
        writeln!(
            out,
            "| `{}` | {} | `{}` | {} | {} |",
            spec.name, spec.kind, value, runtime, spec.description
        )?;
    }
    // The node's own parameters (ignored by the offline tools).
    let node = gearbox_sim_ros::node::NodeParams::default();
    for spec in gearbox_sim_ros::node::NODE_PARAMETERS {
        let runtime = match spec.mutability {
            gearbox_sim_core::config::Mutability::Runtime => "settable",
            gearbox_sim_core::config::Mutability::StartupOnly => "start-up only",
        };
        writeln!(
            out,
            "| `{}` | {} | `{}` | {} | {} (node only) |",
            spec.name,
            spec.kind,
            spec.get(&node),
            runtime,
            spec.description
        )?;
    }
    Ok(())
}
