//! The `gearbox_sim` executable: parse, run, map errors to exit codes.
//!
//! Exit codes: 0 success (also when stdout is closed early, e.g. piped into `head`),
//! 1 runtime failure, 2 bad command line or configuration.
//!
//! ROS arguments (`--ros-args ... [--]`) are split off first; clap sees the rest. With no
//! subcommand the ROS 2 node runs.

use std::io::{BufWriter, Write};
use std::process::ExitCode;

use clap::Parser;
use gearbox_sim::cli::{Cli, Command};
use gearbox_sim::ros::RosArgs;

fn main() -> ExitCode {
    let parsed = match RosArgs::parse(std::env::args()) {
        Ok(parsed) => parsed,
        Err(e) => {
            eprintln!("gearbox_sim: error: {e}");
            return ExitCode::from(2);
        }
    };
    let cli = Cli::parse_from(&parsed.remaining);
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let result: anyhow::Result<()> = match &cli.command {
        None => gearbox_sim::cli::node::run(&cli.node, &parsed.ros)
            .map(|_| ())
            .map_err(Into::into),
        Some(Command::Node(args)) => gearbox_sim::cli::node::run(args, &parsed.ros)
            .map(|_| ())
            .map_err(Into::into),
        Some(Command::Stiffness(args)) => {
            gearbox_sim::cli::stiffness::run(args, &mut out).map_err(Into::into)
        }
        Some(Command::Features(args)) => {
            gearbox_sim::cli::features::run(args, &mut out).map_err(Into::into)
        }
        Some(Command::Params) => gearbox_sim::cli::print_params(&mut out).map_err(Into::into),
        Some(Command::Simulate(args)) => {
            gearbox_sim::cli::simulate::run(args, &mut out).map_err(Into::into)
        }
        Some(Command::Bench(args)) => {
            gearbox_sim::cli::bench::run(args, &mut out).map_err(Into::into)
        }
        Some(Command::Reproduce(args)) => {
            gearbox_sim::cli::reproduce::run(args, &mut out).map_err(Into::into)
        }
    };
    let result = result.and_then(|()| out.flush().map_err(Into::into));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gearbox_sim: error: {e:#}");
            ExitCode::from(exit_code(&e))
        }
    }
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    use gearbox_sim::cli::stiffness::StiffnessCommandError as S;
    e.chain().any(|cause| {
        use gearbox_sim::cli::simulate::SimulateCommandError as Sim;
        let io = cause
            .downcast_ref::<std::io::Error>()
            .or(match cause.downcast_ref::<S>() {
                Some(S::Io(io)) => Some(io),
                _ => None,
            })
            .or(match cause.downcast_ref::<Sim>() {
                Some(Sim::Io(io)) => Some(io),
                _ => None,
            });
        io.is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// Configuration and input errors are the user's to fix (2); anything else is 1.
fn exit_code(e: &anyhow::Error) -> u8 {
    use gearbox_sim::cli::features::FeaturesCommandError as F;
    use gearbox_sim::cli::stiffness::StiffnessCommandError as S;
    let usage = e.chain().any(|cause| {
        matches!(
            cause.downcast_ref::<F>(),
            Some(F::Config(_) | F::Input { .. } | F::Flag(_) | F::Signal { .. })
        ) || cause
            .downcast_ref::<gearbox_sim::config::ConfigError>()
            .is_some()
            || matches!(
                cause.downcast_ref::<S>(),
                Some(S::Config(_) | S::Physics(_) | S::Step(..) | S::Plot(_))
            )
            || cause
                .downcast_ref::<gearbox_sim::cli::simulate::SimulateCommandError>()
                .is_some_and(|e| e.is_usage())
            || cause
                .downcast_ref::<gearbox_sim::cli::bench::BenchCommandError>()
                .is_some_and(|e| e.is_usage())
            || cause
                .downcast_ref::<gearbox_sim::cli::reproduce::ReproduceCommandError>()
                .is_some_and(|e| e.is_usage())
            || cause
                .downcast_ref::<gearbox_sim::node::NodeRunError>()
                .is_some_and(|e| e.is_usage())
    });
    if usage { 2 } else { 1 }
}
