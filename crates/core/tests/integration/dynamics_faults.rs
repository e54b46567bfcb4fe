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

/// Runs 2000 samples, changes the faults to each of `changes` in turn (2000 samples after
/// each), and returns every sample and the simulator's statistics.
fn run_with_changes(
    integrator: IntegratorMode,
    changes: &[Vec<ToothFault>],
) -> (
    Vec<DynamicsSample>,
    gearbox_sim_core::physics::simulator::SimulatorStats,
) {
    let mut m = model(&DynamicsParams::seed_model());
    m.set_faults(&faults()[..1]).unwrap();
    let mut sim = DynamicsSimulator::new(
        m,
        settings(integrator, 16),
        InputSchedule::constant(60.0, 0.0, 2000.0),
        crack_shape(),
    )
    .unwrap();
    sim.settle().unwrap();
    let mut out = vec![DynamicsSample::default(); 2000 * (changes.len() + 1)];
    let (head, mut rest) = out.split_at_mut(2000);
    sim.fill(head).unwrap();
    for faults in changes {
        sim.set_faults(faults).unwrap();
        let (chunk, tail) = rest.split_at_mut(2000);
        sim.fill(chunk).unwrap();
        rest = tail;
    }
    if integrator == IntegratorMode::Fast {
        assert_eq!(sim.fast_mode_status(), FastModeStatus::Table);
    }
    (out, sim.stats())
}

/// A fault changed while running (the node's set_parameters and input topics): the fast
/// path's maps must follow, so that it still reproduces the reference RK4 (which has no maps
/// to go stale) after each change: a severity change (the spall deeper: only the maps where
/// the spalled tooth is in contact are rebuilt) and changes of layout (a chip and a missing
/// tooth appear: the whole table). Stale maps would leave the old fault's stiffness in the
/// samples where the tooth is in contact, an error of order 1e-2, not 1e-8.
#[test]
fn fault_changes_while_running_keep_the_fast_path_on_the_reference() {
    let deeper = {
        let mut f = faults()[..1].to_vec();
        if let FaultKind::Spall(s) = &mut f[0].kind {
            s.depth_m = 0.4e-3;
        }
        f
    };
    let mut all = faults();
    all[0] = deeper[0].clone();
    let changes = vec![deeper.clone(), all];
    let (fast, stats) = run_with_changes(IntegratorMode::Fast, &changes);
    let (reference, _) = run_with_changes(IntegratorMode::Reference, &changes);
    let accel = |s: &[DynamicsSample]| s.iter().map(|x| x.driver_accel_mps2[1]).collect::<Vec<_>>();
    let error = relative_error(&accel(&fast), &accel(&reference));
    assert!(
        error < 1e-8,
        "fast vs reference across fault changes: {error}"
    );
    // The severity change rebuilt a few maps of the 500-sample table of one driven revolution
    // (the samples where driven tooth 5 is in contact: about 1.6 of 25 mesh cycles' worth),
    // the layout change (a fault on the driver too: lcm(30, 25) = 150 mesh cycles) the whole
    // new table.
    assert_eq!(stats.fault_updates, 2);
    assert_eq!(
        stats.table_builds, 2,
        "one at start, one for the new layout"
    );
    let table = 20_000 * 150 / 1000; // lcm(30, 25) mesh cycles at 1 kHz, 20 kHz samples
    assert!(stats.fault_maps_rebuilt > table as u64, "{stats:?}");
    let severity_maps = stats.fault_maps_rebuilt - table as u64;
    assert!(
        (1..125).contains(&severity_maps),
        "a severity change rebuilds the spalled tooth's samples only: {severity_maps}"
    );
    // And the change is in the output: the stiffness on the spalled tooth falls further.
    let min_k = |s: &[DynamicsSample]| {
        s.iter()
            .map(|x| x.mesh_stiffness_n_per_m)
            .fold(f64::INFINITY, f64::min)
    };
    assert!(min_k(&fast[2000..4000]) < min_k(&fast[..2000]));
}
