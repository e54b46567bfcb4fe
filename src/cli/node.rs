//! `gearbox_sim node` (also `gearbox_sim` with no subcommand): the ROS 2 node.
//!
//! Contract: standard ROS arguments after `--ros-args` (split off before the flags below are
//! parsed), logs on stderr and `/rosout`, a one-line summary when it stops. Exit codes: 0 after
//! SIGINT/SIGTERM (or `--duration-s`), 2 for a bad flag, parameter, params file or ROS argument
//! (the message names the flag, or the key and the file), 1 for other failures.

use std::path::PathBuf;

use clap::Args;

use gearbox_sim_core::scenario::{MAX_RUN_DURATION_S, validate_run_duration_s};
use gearbox_sim_ros::live::FoxgloveConfig;
use gearbox_sim_ros::node::{NodeParamError, NodeRunError, RunOptions, RunSummary};
use gearbox_sim_ros::recording::{ChunkCompression, SplitConfig};
use gearbox_sim_ros::ros::RosArgs;

/// Flags of `gearbox_sim node`.
#[derive(Debug, Args, Clone, Default)]
pub struct NodeArgs {
    /// Record every published topic into this rosbag2 directory (MCAP, metadata v8); same as
    /// the `record` parameter.
    #[arg(long, value_name = "DIR")]
    pub record: Option<PathBuf>,
    /// Stop after this much simulated time, s (default: run until SIGINT/SIGTERM).
    #[arg(long, value_name = "T")]
    pub duration_s: Option<f64>,
    /// Serve every topic over the Foxglove WebSocket protocol on [ADDR:]PORT (loopback when no
    /// address is given, e.g. `--foxglove 8765`); same as the `foxglove` parameter.
    #[arg(long, value_name = "[ADDR:]PORT")]
    pub foxglove: Option<String>,
    /// No ROS node and no DDS: the topics go to the Foxglove server (`--foxglove`) and the bag
    /// (`--record`) only; parameters come from the params files and `-p` at start-up.
    #[arg(long)]
    pub no_dds: bool,
    /// MCAP chunk compression of the `--record` bag: zstd, lz4 or none (default: the
    /// `bag.compression` parameter, zstd).
    #[arg(long, value_name = "zstd|lz4|none")]
    pub bag_compression: Option<String>,
    /// Start a new MCAP file of the bag after this much log time, s; 0 = never (default: the
    /// `bag.max_duration_s` parameter).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub bag_max_duration_s: Option<f64>,
    /// Start a new MCAP file before one exceeds this size, MiB; 0 = never (default: the
    /// `bag.max_size_mib` parameter).
    #[arg(long, value_name = "MIB", allow_negative_numbers = true)]
    pub bag_max_size_mib: Option<f64>,
}

/// The validated options of a run (a usage error naming the flag otherwise).
pub fn run_options(args: &NodeArgs) -> Result<RunOptions, NodeParamError> {
    if let Some(duration_s) = args.duration_s {
        validate_run_duration_s(duration_s).map_err(|_| NodeParamError::Flag {
            flag: "--duration-s",
            value: duration_s.to_string(),
            reason: format!("must be in (0, {MAX_RUN_DURATION_S:e}] s"),
        })?;
    }
    let flag = |flag: &'static str, value: &dyn ToString, reason: String| NodeParamError::Flag {
        flag,
        value: value.to_string(),
        reason,
    };
    let foxglove = match &args.foxglove {
        None => None,
        Some(text) => Some(
            FoxgloveConfig::parse_address(text)
                .map_err(|e| flag("--foxglove", text, e.to_string()))?,
        ),
    };
    let bag_compression = match &args.bag_compression {
        None => None,
        Some(text) => Some(ChunkCompression::parse(text).map_err(|_| {
            flag(
                "--bag-compression",
                text,
                "must be zstd, lz4 or none".into(),
            )
        })?),
    };
    let bag_split = if args.bag_max_duration_s.is_some() || args.bag_max_size_mib.is_some() {
        let duration_s = args.bag_max_duration_s.unwrap_or(0.0);
        let size_mib = args.bag_max_size_mib.unwrap_or(0.0);
        if !(duration_s.is_finite() && duration_s >= 0.0) {
            return Err(flag(
                "--bag-max-duration-s",
                &duration_s,
                "must be finite and >= 0 (0 = no split)".into(),
            ));
        }
        Some(SplitConfig::from_limits(duration_s, size_mib).map_err(|_| {
            flag(
                "--bag-max-size-mib",
                &size_mib,
                "must be 0 (no split) or at least 1 MiB".into(),
            )
        })?)
    } else {
        None
    };
    Ok(RunOptions {
        record: args.record.clone(),
        duration_s: args.duration_s,
        foxglove,
        bag_compression,
        bag_split,
        no_dds: args.no_dds,
        bench: None,
    })
}

/// Runs the node with the ROS arguments `ros`.
pub fn run(args: &NodeArgs, ros: &RosArgs) -> Result<RunSummary, NodeRunError> {
    // Before the node exists: a bad flag opens no socket.
    let options = run_options(args)?;
    gearbox_sim_ros::node::run(ros, &options)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_negative_or_nan_duration_is_a_usage_error_naming_the_flag() {
        for bad in [-1.0, f64::NAN, 0.0, f64::INFINITY] {
            let args = NodeArgs {
                duration_s: Some(bad),
                ..NodeArgs::default()
            };
            let err = NodeRunError::from(run_options(&args).unwrap_err());
            assert!(err.is_usage(), "{err}");
            assert!(err.to_string().starts_with("--duration-s "), "{err}");
        }
        let ok = NodeArgs {
            duration_s: Some(2.5),
            ..NodeArgs::default()
        };
        assert_eq!(run_options(&ok).unwrap().duration_s, Some(2.5));
        assert_eq!(run_options(&NodeArgs::default()).unwrap().duration_s, None);
    }
}
