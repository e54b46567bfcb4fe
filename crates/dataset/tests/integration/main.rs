//! The integration tests of `gearbox_sim_dataset`, one test binary (each former test file is a
//! module; their docs say what each checks and against which source).

mod dataset_clipping;
mod dataset_fault_labels;
mod dataset_spec;
