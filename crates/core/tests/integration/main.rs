//! The integration tests of `gearbox_sim_core`, one test binary (each former test file is a
//! module; their docs say what each checks and against which source).

mod dynamics_accuracy;
mod dynamics_common;
mod dynamics_eccentricity;
mod dynamics_faults;
mod dynamics_housing;
mod dynamics_inputs;
mod dynamics_invariants;
mod dynamics_spectrum;
mod nuisances;
mod sensor_antialias;
mod sensor_digitise;
mod sensor_in_model;
mod sensor_noise;
mod signal_indicators;
mod signal_spectrum;
mod signal_stats;
mod signal_streaming;
mod signal_support;
mod signal_tsa;
mod sim_engine;
mod stiffness_faults;
mod stiffness_invariants;
mod stiffness_published;
