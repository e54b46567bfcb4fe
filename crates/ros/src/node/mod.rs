//! The ROS 2 node: the gearbox simulated in real time (or faster, slower, or as fast as the
//! subscribers allow) on ROS topics.
//!
//! - [`params`]: every parameter the node declares (the gearbox registry plus the node's own),
//!   start-up values from `--params-file` and `-p`, and the checks of run-time changes.
//! - [`pacing`]: the scheduler's arithmetic (deadlines against one absolute start instant,
//!   lateness statistics), pure.
//! - [`heap`]: freed heap pages returned to the system while the node runs (glibc).
//! - [`inputs`]: screening of the input topics and a rate limit for rejection logs, pure.
//! - [`publishers`]: the ROS publishers of the topic catalogue, one sink of topic messages.
//! - [`run`]: the I/O loop on [`crate::ros::RosNode`], publishing what [`crate::topics`] builds.
//!
//! Time: at `realtime_factor` 1 the stamps are wall-clock (Unix epoch) time of each message's
//! first sample; otherwise (or with `use_sim_time`) the node is the `/clock` source and stamps
//! in sim time starting at 0. Inputs (topics `crack_depth`, `load_torque`, or `ros2 param set`)
//! take effect at the first sample of the next chunk the engine simulates, at most one batch
//! after they arrive; a value set this way replaces that input's profile (crack growth, torque
//! steps) for the rest of the run.

pub mod heap;
pub mod inputs;
pub mod pacing;
pub mod params;
pub mod publishers;
pub mod run;

pub use params::{NODE_NAME, NODE_PARAMETERS, NodeParamError, NodeParams, NodeSetup};
pub use run::{NodeRunError, RunOptions, RunSummary, run};
