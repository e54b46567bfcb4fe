//! ROS 2 I/O layer: `--ros-args` parsing, QoS profiles, the node (publishers, subscriptions,
//! `/clock`, `/rosout`, declared parameters) and signal-driven shutdown.
//!
//! Conventions: topic names are resolved as rcl does (relative under the namespace, `~` private,
//! remaps after expansion); every endpoint gets an explicit QoS from [`qos`]; the DDS domain
//! comes from `ROS_DOMAIN_ID` (0..=232); message types are any `ros2_client::Message`; DDS
//! Security (SROS2) comes from `ROS_SECURITY_*` and `--enclave` as rcl reads them ([`security`]).

pub mod args;
pub mod node;
pub mod qos;
pub mod security;
pub mod shutdown;

pub use args::{LogLevel, ParsedArgs, RosArgs, RosArgsError};
pub use node::{
    NodeConfig, ParameterChange, ParameterSpec, ParameterValidator, RosLogger, RosNode,
    RosNodeError,
};
pub use security::{SecurityEnv, SecurityError, SecurityMode, SecurityPlan, SecurityStrategy};
pub use shutdown::{ShutdownError, ShutdownSignal};
