//! `gearbox_sim node` (also `gearbox_sim` with no subcommand): the ROS 2 node.
//!
//! Contract: standard ROS arguments after `--ros-args` (split off before the flags below are
//! parsed), logs on stderr and `/rosout`, a one-line summary when it stops. Exit codes: 0 after
//! SIGINT/SIGTERM (or `--duration-s`), 2 for a bad parameter, params file or ROS argument (the
//! message names the key and the file), 1 for other failures.

use std::path::PathBuf;

use clap::Args;

use crate::node::{NodeRunError, RunOptions, RunSummary};
use crate::ros::RosArgs;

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
}

/// Runs the node with the ROS arguments `ros`.
pub fn run(args: &NodeArgs, ros: &RosArgs) -> Result<RunSummary, NodeRunError> {
    let options = RunOptions {
        record: args.record.clone(),
        duration_s: args.duration_s,
    };
    crate::node::run(ros, &options)
}
