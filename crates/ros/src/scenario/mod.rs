//! The test bench on the node: a scenario's timeline drives the engine, the watched outputs of
//! the node under test are subscribed to and recorded into the node's bag beside everything
//! the node publishes ([`watch`]), and the bag is read back for scoring ([`read`]).
//!
//! The node takes a [`BenchRun`] through [`crate::node::RunOptions::bench`]; the scenario
//! file, its validation and the scores are the core's
//! ([`gearbox_sim_core::scenario::bench`], [`gearbox_sim_core::scenario::score`]).

pub mod read;
pub mod watch;

use gearbox_sim_core::scenario::bench::{Timeline, Watch};

/// What a bench run adds to a node run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BenchRun {
    /// The inputs over time: replaces the schedule of the node's parameters (default: constant
    /// inputs).
    pub timeline: Timeline,
    /// Outputs of the node under test to subscribe to and record (default: none).
    pub watch: Vec<Watch>,
}

/// Name of the copy of the scenario file a bench run leaves in its bag directory.
pub const SCENARIO_COPY: &str = "scenario.yaml";
/// Name of the record of the run (watches, epoch, simulated time) in the bag directory.
pub const RUN_RECORD: &str = "bench_run.yaml";
