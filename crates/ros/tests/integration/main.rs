//! The integration tests of `gearbox_sim_ros`, one test binary (each former test file is a
//! module; their docs say what each checks and against which source).

mod bag_peer_fixture;
mod bag_repair;
mod bag_repair_split;
mod bag_roundtrip;
mod msgs_cdr;
mod msgs_definitions;
mod msgs_type_hashes;
mod node_params;
mod node_topics;
