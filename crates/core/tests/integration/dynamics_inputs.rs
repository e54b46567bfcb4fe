//! Inputs that change during a run: torque steps, crack growth, speed ramps. The fast mode's
//! shortcuts (forcing per unit torque, partial map rebuild after a crack change, fallback to the
//! general RK4 while the speed changes) must give what the reference RK4 gives; the tachometer
//! angle must be the integral of the speed profile.

use crate::dynamics_common;

use dynamics_common::*;
use gearbox_sim_core::physics::transition::{MAX_TABLE_PERIODS, MAX_TABLE_SAMPLES};
use gearbox_sim_core::physics::{
    DynamicsParams, DynamicsSample, DynamicsSimulator, FastModeStatus, InputSchedule,
    IntegratorMode, Profile, TransitionTable,
};

fn both(schedule: InputSchedule, samples: usize) -> (Vec<DynamicsSample>, Vec<DynamicsSample>) {
    let d = DynamicsParams::seed_model();
    (
        run_schedule(
            &d,
            settings(IntegratorMode::Fast, 16),
            schedule.clone(),
            samples,
        ),
        run_schedule(
            &d,
            settings(IntegratorMode::Reference, 16),
            schedule,
            samples,
        ),
    )
}

#[test]
fn torque_step_fast_equals_reference() {
    let schedule = InputSchedule {
        load_torque_nm: Profile::step(0.01, 60.0, 90.0),
        ..InputSchedule::constant(60.0, 1.2e-3, 2000.0)
    };
    let (fast, reference) = both(schedule, 1000);
    let error = relative_error(&driver_accel_y(&fast), &driver_accel_y(&reference));
    assert!(error < 1e-8, "error {error}");
    assert_eq!(fast[199].load_torque_nm, 60.0);
    assert_eq!(fast[200].load_torque_nm, 90.0);
    // The mean force rises with the load (F = T / R_b): compare the last 500 samples.
    let mean =
        |s: &[DynamicsSample]| s.iter().map(|x| x.mesh_force_n).sum::<f64>() / s.len() as f64;
    assert!(mean(&fast[500..]) > 1.4 * mean(&fast[..200]));
}

#[test]
fn crack_growth_fast_equals_reference() {
    // Linear growth 0.2 -> 1.5 mm over 30 ms (1 um steps: 1300 partial rebuilds).
    let schedule = InputSchedule {
        crack_depth_m: Profile::ramp(0.005, 0.03, 0.2e-3, 1.5e-3),
        ..InputSchedule::constant(60.0, 0.0, 2000.0)
    };
    let (fast, reference) = both(schedule, 1000);
    let error = relative_error(&driver_accel_y(&fast), &driver_accel_y(&reference));
    eprintln!("crack growth: fast vs reference {error:e}");
    assert!(error < 1e-8, "error {error}");
    assert!((fast[999].crack_depth_m - 1.5e-3).abs() < 1e-6);
    assert!((fast[50].crack_depth_m - 0.2e-3).abs() < 1e-6);
}

/// The seed model in fast mode at 60 N m and 2000 rpm with a crack of `depth_m`, settled.
fn settled_fast_seed_model(depth_m: f64) -> DynamicsSimulator {
    let d = DynamicsParams::seed_model();
    let mut sim = DynamicsSimulator::new(
        model(&d),
        settings(IntegratorMode::Fast, 16),
        InputSchedule::constant(60.0, depth_m, 2000.0),
        crack_shape(),
    )
    .expect("builds");
    sim.settle().expect("settles");
    sim
}

#[test]
fn crack_setter_rebuilds_only_the_cracked_samples() {
    let mut sim = settled_fast_seed_model(0.5e-3);
    let cracked = sim.table().expect("integer period").cracked_samples();
    // The cracked pair is in contact eps = 1.63 of 25 mesh cycles: ~33 of 500 samples.
    assert!(
        (30..=36).contains(&cracked),
        "{cracked} samples touch the crack"
    );
    let before = sim.stats().maps_rebuilt;
    sim.set_crack_depth_m(1.0e-3).expect("valid depth");
    let mut out = vec![DynamicsSample::default(); 10];
    sim.fill(&mut out).expect("runs");
    assert_eq!(sim.stats().maps_rebuilt - before, cracked as u64);
    assert_eq!(out[0].crack_depth_m, 1.0e-3);
    assert!(
        sim.set_crack_depth_m(5e-3).is_err(),
        "a severing crack is refused"
    );
}

#[test]
fn speed_ramp_falls_back_and_angle_integrates_the_speed() {
    // 2000 -> 2600 rpm over 20 ms from t = 5 ms.
    let schedule = InputSchedule {
        driver_speed_rpm: Profile::ramp(0.005, 0.02, 2000.0, 2600.0),
        ..InputSchedule::constant(60.0, 1.2e-3, 2000.0)
    };
    let (fast, reference) = both(schedule, 1000);
    let error = relative_error(&driver_accel_y(&fast), &driver_accel_y(&reference));
    assert!(error < 1e-8, "error {error}");
    // Angle advance = integral of the speed: 2000 rpm for 5 ms, the ramp's mean 2300 rpm for
    // 20 ms, 2600 rpm for the remaining 24.95 ms (samples 0..999).
    let rad_s = |rpm: f64| rpm * std::f64::consts::TAU / 60.0;
    let expected = rad_s(2000.0) * 0.005 + rad_s(2300.0) * 0.02 + rad_s(2600.0) * 0.02495;
    let advance = fast[999].driver_angle_rad - fast[0].driver_angle_rad;
    assert!(
        (advance - expected).abs() < 1e-9 * expected,
        "{advance} vs {expected}"
    );
    assert!((fast[999].driver_speed_rad_s - rad_s(2600.0)).abs() < 1e-9);
}

#[test]
fn non_integer_period_falls_back_to_general_rk4() {
    let d = DynamicsParams::seed_model();
    // 2001 rpm: a driven revolution holds 499.75 samples (1e6 / 2001): the grid repeats only
    // after 2001 revolutions, beyond any table.
    let sim = DynamicsSimulator::new(
        model(&d),
        settings(IntegratorMode::Fast, 16),
        InputSchedule::constant(60.0, 1.2e-3, 2001.0),
        crack_shape(),
    )
    .expect("builds");
    assert_eq!(sim.fast_mode_status(), FastModeStatus::NonIntegerPeriod);
}

#[test]
fn whole_samples_over_several_periods_run_on_a_table() {
    // 3000 rpm: a driven revolution (25 mesh cycles) holds 333.33 samples at 20 kHz, so the
    // sample grid repeats after 3 revolutions (1000 samples, 75 mesh cycles) and falls on the
    // same position of the mesh cycle every 1000 / gcd(1000, 75) = 40 samples. The table spans
    // the 3 revolutions; its healthy samples share 40 maps, each revolution's cracked-tooth
    // samples keep their own; 1200 samples cross its end, and the fast mode gives what the
    // reference RK4 gives.
    let d = DynamicsParams::seed_model();
    let schedule = InputSchedule::constant(60.0, 1.2e-3, 3000.0);
    let mut sim = DynamicsSimulator::new(
        model(&d),
        settings(IntegratorMode::Fast, 16),
        schedule.clone(),
        crack_shape(),
    )
    .expect("builds");
    sim.settle().expect("settles");
    assert_eq!(sim.fast_mode_status(), FastModeStatus::Table);
    let table = sim.table().expect("a table over 3 periods");
    assert_eq!((table.len(), table.periods()), (1000, 3));
    assert_eq!(table.mechanical_map_count(), 40 + table.cracked_samples());
    let (fast, reference) = both(schedule, 1200);
    let error = relative_error(&driver_accel_y(&fast), &driver_accel_y(&reference));
    eprintln!("3000 rpm: fast vs reference {error:e}");
    assert!(error < 1e-8, "error {error}");
    // The tachometer angle advances at the set speed across the table's end.
    let rad_s = 3000.0 * std::f64::consts::TAU / 60.0;
    let advance = fast[1199].driver_angle_rad - fast[0].driver_angle_rad;
    let expected = rad_s * 1199.0 / 20_000.0;
    assert!(
        (advance - expected).abs() < 1e-9 * expected,
        "{advance} vs {expected}"
    );
}

#[test]
fn a_table_spans_the_fewest_revolutions_that_hold_whole_samples() {
    // A driven revolution at driver speed N rpm holds 1e6 / N samples at 20 kHz (500 at 2000).
    let m = model(&DynamicsParams::seed_model());
    let span = |rpm: f64| {
        TransitionTable::table_span(&m, rpm * std::f64::consts::TAU / 60.0, 1.0 / 20_000.0)
    };
    assert_eq!(span(2000.0), Some((500, 1)));
    assert_eq!(span(1500.0), Some((2000, 3)));
    assert_eq!(span(2100.0), Some((10_000, 21)));
    assert_eq!(span(1050.0), Some((MAX_TABLE_SAMPLES, 21)));
    // 40 000 samples in 41 revolutions: more samples than a table may hold.
    assert_eq!(span(1025.0), None);
    // 1e6 samples in 2001 revolutions: more revolutions than a table may span.
    const { assert!(MAX_TABLE_PERIODS < 2001) };
    assert_eq!(span(2001.0), None);
}

#[test]
fn same_inputs_give_identical_samples() {
    let d = DynamicsParams::seed_model();
    let a = run(&d, settings(IntegratorMode::Fast, 16), 1.2e-3, 300);
    let b = run(&d, settings(IntegratorMode::Fast, 16), 1.2e-3, 300);
    assert_eq!(a, b);
}

#[test]
fn healthy_mesh_cycles_share_one_map_per_position() {
    // The seed pair at 2000 rpm and 20 kHz: 500 samples per revolution of the cracked gear, 25
    // mesh cycles, so 20 samples per cycle. Samples that touch no cracked tooth see the same
    // coefficients as those one cycle apart and share their matrix; those that touch it keep
    // their own (a crack change rebuilds them, and only them).
    let mut sim = settled_fast_seed_model(1.2e-3);
    let table = sim.table().expect("integer period");
    assert_eq!(table.len(), 500);
    let cracked = table.cracked_samples();
    assert_eq!(table.mechanical_map_count(), 20 + cracked);
    let bytes = table.memory_bytes();
    sim.set_crack_depth_m(1.0e-3).expect("valid depth");
    let table = sim.table().expect("still tabulated");
    assert_eq!(table.mechanical_map_count(), 20 + cracked);
    assert_eq!(table.memory_bytes(), bytes);
}
