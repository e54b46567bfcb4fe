//! The dynamics with faults beside the crack (docs/design/faults.md): the fast path reproduces
//! the reference RK4 over the faults' period (lcm of both gears' teeth when both carry faults),
//! a missing tooth leaves samples with no mesh force, and a spall lowers the stiffness seen by
//! the dynamics once per revolution of its gear.

use gearbox_sim_core::physics::{
    Chip, DynamicsParams, DynamicsSample, DynamicsSimulator, FastModeStatus, FaultKind, GearSide,
    InputSchedule, IntegratorMode, Spall, ToothFault,
};

use crate::dynamics_common::{crack_shape, model, relative_error, settings};

fn faults() -> Vec<ToothFault> {
    vec![
        ToothFault {
            gear: GearSide::Driven,
            tooth: 5,
            kind: FaultKind::Spall(Spall {
                center_offset_m: 0.0,
                length_m: 1.0e-3,
                width_m: 10e-3,
                face_offset_m: 0.0,
                depth_m: 0.2e-3,
            }),
        },
        ToothFault {
            gear: GearSide::Driver,
            tooth: 12,
            kind: FaultKind::Chip(Chip {
                length_m: 1.0e-3,
                width_m: 10e-3,
            }),
        },
        ToothFault {
            gear: GearSide::Driven,
            tooth: 20,
            kind: FaultKind::Missing,
        },
    ]
}

fn run(integrator: IntegratorMode, faults: &[ToothFault], samples: usize) -> Vec<DynamicsSample> {
    let mut m = model(&DynamicsParams::seed_model());
    m.set_faults(faults).unwrap();
    let mut sim = DynamicsSimulator::new(
        m,
        settings(integrator, 16),
        InputSchedule::constant(60.0, 0.0, 2000.0),
        crack_shape(),
    )
    .unwrap();
    sim.settle().unwrap();
    let mut out = vec![DynamicsSample::default(); samples];
    sim.fill(&mut out).unwrap();
    if integrator == IntegratorMode::Fast {
        // The table spans the faults' period: no fallback to the general integrator.
        assert_eq!(sim.fast_mode_status(), FastModeStatus::Table);
    }
    out
}

#[test]
fn fast_path_reproduces_the_reference_with_faults_on_both_gears() {
    // lcm(30, 25) = 150 mesh cycles = 0.15 s at 2000 rpm: two periods of the fast path.
    let samples = 6000;
    let fast = run(IntegratorMode::Fast, &faults(), samples);
    let reference = run(IntegratorMode::Reference, &faults(), samples);
    let accel = |s: &[DynamicsSample]| s.iter().map(|x| x.driver_accel_mps2[1]).collect::<Vec<_>>();
    let error = relative_error(&accel(&fast), &accel(&reference));
    assert!(error < 1e-8, "fast vs reference with faults: {error}");
    assert!(fast.iter().all(|s| s.mesh_force_n.is_finite()));
    // The missing tooth's gap: 0.37 mesh periods (9.25 us x 20 kHz ~ 0.37 samples per mesh
    // cycle at 1 kHz mesh: 0.37 ms per revolution of the driven gear, ~7 samples of 50 us).
    let gap: Vec<&DynamicsSample> = fast
        .iter()
        .filter(|s| s.mesh_stiffness_n_per_m == 0.0)
        .collect();
    let revolutions = samples as f64 / 20_000.0 * 2400.0 / 60.0;
    let per_revolution = gap.len() as f64 / revolutions;
    assert!((5.0..=9.0).contains(&per_revolution), "{per_revolution}");
    assert!(gap.iter().all(|s| s.mesh_force_n == 0.0));
}

#[test]
fn faults_raise_the_once_per_revolution_modulation() {
    let samples = 4000;
    let healthy = run(IntegratorMode::Fast, &[], samples);
    let spalled = run(IntegratorMode::Fast, &faults()[..1], samples);
    let min_k = |s: &[DynamicsSample]| {
        s.iter()
            .map(|x| x.mesh_stiffness_n_per_m)
            .fold(f64::INFINITY, f64::min)
    };
    // The spall lowers the single-pair stiffness by ~7 % while the contact is on it.
    let ratio = min_k(&spalled) / min_k(&healthy);
    assert!(ratio < 0.97 && ratio > 0.85, "{ratio}");
}
