//! Helpers shared by the dynamics tests: the seed gear pair (docs/design/physics.md, seed Tables 2-3).
#![allow(dead_code)]

use gearbox_sim_core::physics::{
    CrackShape, DynamicsParams, DynamicsSample, DynamicsSimulator, GearPairParams, GearSide,
    InputSchedule, IntegratorMode, LumpedModel, MaterialParams, SimulationParams, ToothCrack,
};

/// The seed pair's cracked tooth (driven tooth 0, 60 deg, uniform), relative profile.
pub fn crack_shape() -> CrackShape {
    CrackShape {
        template: ToothCrack::uniform(GearSide::Driven, 0, 1.0, 60.0),
        others: Vec::new(),
    }
}

pub fn model(dynamics: &DynamicsParams) -> LumpedModel {
    LumpedModel::new(
        &GearPairParams::default(),
        &MaterialParams::default(),
        &crack_shape().cracks_at(0.0),
        dynamics,
    )
    .expect("seed pair builds")
}

/// Runs the seed pair (60 N m, 2000 rpm) and returns `samples` output samples.
pub fn run(
    dynamics: &DynamicsParams,
    settings: SimulationParams,
    crack_depth_m: f64,
    samples: usize,
) -> Vec<DynamicsSample> {
    run_schedule(
        dynamics,
        settings,
        InputSchedule::constant(60.0, crack_depth_m, 2000.0),
        samples,
    )
}

pub fn run_schedule(
    dynamics: &DynamicsParams,
    settings: SimulationParams,
    schedule: InputSchedule,
    samples: usize,
) -> Vec<DynamicsSample> {
    let mut sim = DynamicsSimulator::new(model(dynamics), settings, schedule, crack_shape())
        .expect("simulator builds");
    sim.settle().expect("settles");
    let mut out = vec![DynamicsSample::default(); samples];
    sim.fill(&mut out).expect("runs");
    out
}

/// Output at `rate_hz` with `oversampling` RK4 steps per sample; jumps kept off the output
/// instants at every rate the tests use (mesh phase 25 us / 8).
pub fn at_rate(rate_hz: f64, oversampling: u32, integrator: IntegratorMode) -> SimulationParams {
    SimulationParams {
        sample_rate_hz: rate_hz,
        oversampling,
        integrator,
        mesh_phase_s: 25e-6 / 8.0,
        ..SimulationParams::default()
    }
}

pub fn settings(integrator: IntegratorMode, oversampling: u32) -> SimulationParams {
    SimulationParams {
        integrator,
        oversampling,
        ..SimulationParams::default()
    }
}

/// max |a - b| / max |b - mean(b)|: the project's accuracy measure.
pub fn relative_error(a: &[f64], b: &[f64]) -> f64 {
    let mean = b.iter().sum::<f64>() / b.len() as f64;
    let scale = b.iter().map(|v| (v - mean).abs()).fold(0.0, f64::max);
    let diff = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    diff / scale
}

pub fn driver_accel_y(samples: &[DynamicsSample]) -> Vec<f64> {
    samples.iter().map(|s| s.driver_accel_mps2[1]).collect()
}
