//! gearbox_sim: a spur gear pair with a tooth-root crack, simulated from first principles.
//!
//! Layers (each imports only from the layers above it in this list):
//! - [`physics`]: involute geometry, mesh stiffness, the lumped-parameter dynamics (pure).
//! - `signal`, `sensor`: fault features and the accelerometer model (pure).
//! - [`config`]: the validated configuration and the ROS 2 params-file loader.
//! - I/O layers (CLI, ROS node, recording, datasets) on top.

pub mod config;
pub mod msgs;
pub mod physics;
pub mod recording;
