//! `std_msgs`: the standard header and the deprecated scalar wrappers `Float64` and `Bool`
//! (what simple diagnostic nodes publish: the test bench watches them).

use serde::{Deserialize, Serialize};

use super::builtin_interfaces::Time;
use super::ros_type;

// std_msgs/Header
/// Time stamp and coordinate frame of stamped data.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    /// Time of the data.
    pub stamp: Time,
    /// Frame the data is expressed in.
    pub frame_id: String,
}

ros_type!(
    Header,
    "std_msgs/msg/Header",
    include_str!("jazzy/std_msgs/msg/Header.msg")
);

// std_msgs/Float64
/// One float64 value.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Float64 {
    /// The value.
    pub data: f64,
}

ros_type!(
    Float64,
    "std_msgs/msg/Float64",
    include_str!("jazzy/std_msgs/msg/Float64.msg")
);

// std_msgs/Bool
/// One boolean value.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Bool {
    /// The value.
    pub data: bool,
}

ros_type!(
    Bool,
    "std_msgs/msg/Bool",
    include_str!("jazzy/std_msgs/msg/Bool.msg")
);
