//! gearbox_sim's ROS 2 face and its recordings: the wire types ([`msgs`], one module per
//! ROS package), the topic catalogue ([`topics`]: every topic's messages built from engine
//! blocks), rosbag2 MCAP recording ([`recording`]), the ROS 2 plumbing on ros2-client
//! ([`ros`]: `--ros-args`, parameters, QoS, shutdown) and the node ([`node`]).

pub mod live;
pub mod msgs;
pub mod node;
pub mod recording;
pub mod ros;
pub mod scenario;
pub mod topics;
