//! The integration tests of the `gearbox_sim` binary at its process boundary, one test binary (each former test file is a
//! module; their docs say what each checks and against which source).

mod cli_bag;
mod cli_fault_figures;
mod cli_features;
mod cli_reproduce;
mod cli_scenario;
mod cli_simulate;
mod cli_stiffness;
mod dataset_determinism;
mod dataset_nuisances;
mod docs_params;
mod golden_outputs;
mod ros_args;
