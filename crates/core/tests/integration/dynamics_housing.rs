//! The housing (rigid casing on mounts, structural modes) and the band-limited outputs
//! (docs/design/physics.md section 8). Physics checked against closed forms, not against the
//! code: two-mass eigenfrequencies, static deflection F/k, the modal accelerance, energy
//! balance, limits that give back the seed's model, and the band-limiting invariants.

use crate::dynamics_common;

use dynamics_common::*;
use gearbox_sim_core::physics::lumped_model::MeshCoefficients;
use gearbox_sim_core::physics::{
    BandLimitParams, DynamicsParams, DynamicsSample, FrictionModel, HousingParams, IntegratorMode,
    SensorLocation, SimulationParams,
};
use nalgebra::DMatrix;

fn housed() -> DynamicsParams {
    DynamicsParams::with_housing()
}

/// Samples in one period of the seed pair at 2000 rpm (one revolution of the cracked 25-tooth driven gear
/// = 0.025 s) at `rate_hz`.
fn period_samples(rate_hz: f64) -> usize {
    (0.025 * rate_hz).round() as usize
}

/// Amplitude of the line at `frequency_hz` of `x` sampled at `rate_hz` over whole periods
/// (direct DFT on the exact bin).
fn line(x: &[f64], rate_hz: f64, frequency_hz: f64) -> f64 {
    let (mut re, mut im) = (0.0, 0.0);
    for (n, v) in x.iter().enumerate() {
        let phase = std::f64::consts::TAU * frequency_hz * n as f64 / rate_hz;
        re += v * phase.cos();
        im -= v * phase.sin();
    }
    2.0 * (re * re + im * im).sqrt() / x.len() as f64
}

fn complex_line(x: &[f64], rate_hz: f64, frequency_hz: f64) -> (f64, f64) {
    let (mut re, mut im) = (0.0, 0.0);
    for (n, v) in x.iter().enumerate() {
        let phase = std::f64::consts::TAU * frequency_hz * n as f64 / rate_hz;
        re += v * phase.cos();
        im -= v * phase.sin();
    }
    let scale = 2.0 / x.len() as f64;
    (re * scale, im * scale)
}

fn rms_ac(x: &[f64]) -> f64 {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64).sqrt()
}

fn housing_y(samples: &[DynamicsSample]) -> Vec<f64> {
    samples
        .iter()
        .map(|s| s.band_limited_housing_accel_mps2[0][1])
        .collect()
}

/// The system matrix at fixed coefficients (z' = A z, no forcing), column by column.
fn system_matrix(
    model: &gearbox_sim_core::physics::LumpedModel,
    c: &MeshCoefficients,
) -> DMatrix<f64> {
    let n = model.state_len();
    let mut a = DMatrix::zeros(n, n);
    for j in 0..n {
        let mut e = vec![0.0; n];
        e[j] = 1.0;
        let column = model.derivative(c, &e, 0.0);
        for i in 0..n {
            a[(i, j)] = column[i];
        }
    }
    a
}

/// Two gears of equal mass m on bearings k_b in one rigid housing m_h on mounts k_f, x
/// direction, no friction (so x carries no mesh force), no damping. The antisymmetric motion
/// x_p = -x_g leaves the housing at rest: w^2 = k_b / m. The symmetric one is the classical
/// two-mass chain (Rao, "Mechanical Vibrations", Ch. 5: two-DOF system): M1 = 2m on K1 = 2k_b
/// to M2 = m_h on K2 = k_f, with w^2 the roots of
/// (K1 - M1 w^2)(K1 + K2 - M2 w^2) - K1^2 = 0. The model's A must have eigenvalues +-i w.
#[test]
fn housing_x_eigenfrequencies_match_the_two_mass_chain() {
    let m = 0.4;
    let dynamics = DynamicsParams {
        driver_mass_kg: m,
        driven_mass_kg: m,
        friction_model: FrictionModel::None,
        friction_coefficient: 0.0,
        bearing_damping_n_s_per_m: 0.0,
        mesh_damping_ratio: 0.0,
        housing: HousingParams {
            mount_damping_n_s_per_m: 0.0,
            ..HousingParams::modelled().with_modes(&[])
        },
        band_limit: BandLimitParams::disabled(),
        ..DynamicsParams::with_housing()
    };
    let model = model(&dynamics);
    let a = system_matrix(&model, &model.coefficients_at(0.01));
    let eigen = a.complex_eigenvalues();
    let (kb, kf, mh) = (
        dynamics.bearing_stiffness_n_per_m,
        dynamics.housing.mount_stiffness_n_per_m,
        dynamics.housing.mass_kg,
    );
    let (m1, k1, m2, k2) = (2.0 * m, 2.0 * kb, mh, kf);
    // a w^4 + b w^2 + c = 0
    let qa = m1 * m2;
    let qb = -(m1 * (k1 + k2) + m2 * k1);
    let qc = k1 * k2;
    let disc = (qb * qb - 4.0 * qa * qc).sqrt();
    let expected = [
        (kb / m).sqrt(),
        ((-qb - disc) / (2.0 * qa)).sqrt(),
        ((-qb + disc) / (2.0 * qa)).sqrt(),
    ];
    for w in expected {
        let nearest = eigen
            .iter()
            .map(|l| (l.im.abs() - w).abs() / w)
            .fold(f64::INFINITY, f64::min);
        eprintln!(
            "w = {w} rad/s ({} Hz): nearest rel {nearest:e}",
            w / std::f64::consts::TAU
        );
        assert!(nearest < 1e-6, "no eigenvalue at {w} rad/s");
    }
    // The housing's low mode sits near sqrt(k_f / (m_h + 2m)) (gears ride along).
    let low = expected[1];
    let rigid = (kf / (mh + 2.0 * m)).sqrt();
    assert!((low - rigid).abs() < 0.01 * rigid);
}

/// Static deflection under the mean bearing force (Hooke, x = F / k): in the periodic steady
/// state, the mean housing displacement at a bearing is the rigid part
/// `(<F_p> + <F_g>) / k_f` (the mesh force is internal: the two bearing forces cancel, so it
/// is ~0) plus each mode's static deflection `phi_rs sum_b phi_rb <F_b> / (m_r w_r^2)` (modal
/// stiffness m_r w_r^2). Means over whole periods at 160 kHz.
#[test]
fn mean_housing_deflection_is_mean_bearing_force_over_stiffness() {
    let dynamics = housed();
    let rate = 160_000.0;
    let samples = run(
        &dynamics,
        at_rate(rate, 2, IntegratorMode::Fast),
        0.0,
        2 * period_samples(rate),
    );
    let n = samples.len() as f64;
    let mean_force: [f64; 4] =
        std::array::from_fn(|b| samples.iter().map(|s| s.bearing_forces_n[b]).sum::<f64>() / n);
    eprintln!("mean bearing forces {mean_force:?} N");
    // y forces are the mean mesh force, opposite at the two bearings.
    assert!((mean_force[1] + mean_force[3]).abs() < 1e-5 * mean_force[1].abs());
    let housing = &dynamics.housing;
    let kf = housing.mount_stiffness_n_per_m;
    for location in 0..2 {
        for axis in 0..2 {
            let rigid = (mean_force[axis] + mean_force[2 + axis]) / kf;
            let modal: f64 = housing
                .modes()
                .iter()
                .map(|mode| {
                    let w = std::f64::consts::TAU * mode.frequency_hz;
                    let drive: f64 = (0..4).map(|b| mode.shape[b] * mean_force[b]).sum();
                    mode.shape[2 * location + axis] * drive / (mode.modal_mass_kg * w * w)
                })
                .sum();
            let expected = rigid + modal;
            // The terms can nearly cancel: compare against the largest of them.
            let scale: f64 = rigid.abs()
                + housing
                    .modes()
                    .iter()
                    .map(|mode| {
                        let w = std::f64::consts::TAU * mode.frequency_hz;
                        (0..4)
                            .map(|b| (mode.shape[b] * mean_force[b]).abs())
                            .sum::<f64>()
                            * mode.shape[2 * location + axis].abs()
                            / (mode.modal_mass_kg * w * w)
                    })
                    .sum::<f64>();
            let measured = samples
                .iter()
                .map(|s| s.housing_point_displacement_m[location][axis])
                .sum::<f64>()
                / n;
            eprintln!("location {location} axis {axis}: {measured:e} m vs F/k {expected:e} m");
            assert!(
                (measured - expected).abs() < 1e-3 * scale,
                "{measured} vs {expected}"
            );
        }
    }
}

/// The modal stage against the analytic accelerance (modal superposition, e.g. Ewins,
/// "Modal Testing", Ch. 2): the modal part of the housing acceleration at a sensor s is
/// `A_s(w) = sum_b H_sb(w) F_b(w)` with
/// `H_sb(w) = sum_r -w^2 phi_rs phi_rb / (m_r (w_r^2 - w^2 + 2 j zeta_r w_r w))`. Lines of the
/// steady-state bearing forces and of the modal displacement (point minus rigid, times -w^2)
/// at mesh harmonics on both sides of the modes, 160 kHz samples over whole periods.
#[test]
fn modal_stage_follows_the_analytic_accelerance() {
    let dynamics = housed();
    let rate = 160_000.0;
    let samples = run(
        &dynamics,
        at_rate(rate, 2, IntegratorMode::Fast),
        0.0,
        period_samples(rate),
    );
    let modes = dynamics.housing.modes();
    let forces: Vec<Vec<f64>> = (0..4)
        .map(|b| samples.iter().map(|s| s.bearing_forces_n[b]).collect())
        .collect();
    for frequency_hz in [1000.0, 2000.0, 3000.0, 4000.0, 6000.0] {
        let w = std::f64::consts::TAU * frequency_hz;
        let f: Vec<(f64, f64)> = forces
            .iter()
            .map(|x| complex_line(x, rate, frequency_hz))
            .collect();
        for location in 0..2 {
            for axis in 0..2 {
                let s = 2 * location + axis;
                // sum_b H_sb F_b
                let (mut re, mut im) = (0.0, 0.0);
                for mode in &modes {
                    let wr = std::f64::consts::TAU * mode.frequency_hz;
                    let (dr, di) = (wr * wr - w * w, 2.0 * mode.damping_ratio * wr * w);
                    let den = mode.modal_mass_kg * (dr * dr + di * di);
                    for (b, &(fr, fi)) in f.iter().enumerate() {
                        let g = -w * w * mode.shape[s] * mode.shape[b];
                        // g / (m (dr + j di)) = g (dr - j di) / den
                        let (hr, hi) = (g * dr / den, -g * di / den);
                        re += hr * fr - hi * fi;
                        im += hr * fi + hi * fr;
                    }
                }
                let modal: Vec<f64> = samples
                    .iter()
                    .map(|x| {
                        x.housing_point_displacement_m[location][axis]
                            - x.housing_rigid_displacement_m[axis]
                    })
                    .collect();
                let (xr, xi) = complex_line(&modal, rate, frequency_hz);
                let (ar, ai) = (-w * w * xr, -w * w * xi);
                let expected = (re * re + im * im).sqrt();
                let error = ((ar - re).powi(2) + (ai - im).powi(2)).sqrt();
                eprintln!(
                    "{frequency_hz} Hz s{s}: |A| {:.4e} vs analytic {expected:.4e}, rel {:.2e}",
                    (ar * ar + ai * ai).sqrt(),
                    error / expected
                );
                assert!(error < 2e-3 * expected, "{frequency_hz} Hz at s{s}");
            }
        }
    }
}

/// Energy balance with the housing (as the seed model's test in dynamics_invariants): the
/// drive's mean power leaves through friction, the bearing dampers on the relative velocities
/// c_b (v_i - v_h)^2, the mounts c_f v_h^2 and the mesh damping (the modes are one-way and
/// take no power from the gears). Within 5 % as the seed model's balance (its residual comes
/// from the balanced driver torque, see that test).
#[test]
fn input_power_equals_dissipated_power_with_the_housing() {
    let dynamics = housed();
    let model = model(&dynamics);
    let rate = 640_000.0;
    let samples = run(
        &dynamics,
        SimulationParams {
            sample_rate_hz: rate,
            oversampling: 1,
            ..settings(IntegratorMode::Fast, 1)
        },
        0.0,
        period_samples(rate),
    );
    let omega_p = samples[0].driver_speed_rad_s;
    let (z1, z2) = model.teeth();
    let omega_g = omega_p * f64::from(z1) / f64::from(z2);
    let input_w = model.driver_torque_nm(60.0) * omega_p - 60.0 * omega_g;
    let geometry = model.mesh().geometry().clone();
    let mu = dynamics.friction_coefficient;
    let cb = dynamics.bearing_damping_n_s_per_m;
    let cf = dynamics.housing.mount_damping_n_s_per_m;
    let mut dissipated = 0.0;
    for s in &samples {
        let contact = model
            .mesh()
            .contact_at(s.driver_angle_rad + 1e-12 * omega_p);
        let mut friction = 0.0;
        for i in 0..contact.count {
            let position = contact.position_m[i];
            let share = contact.pair_stiffness_n_per_m[i] / contact.stiffness_n_per_m;
            let sliding = omega_g * (geometry.line_of_action_m - position) - omega_p * position;
            friction += mu * share * s.mesh_force_n * sliding.abs();
        }
        let vh = s.housing_rigid_velocity_mps;
        let relative = [
            s.driver_velocity_mps[0] - vh[0],
            s.driver_velocity_mps[1] - vh[1],
            s.driven_velocity_mps[0] - vh[0],
            s.driven_velocity_mps[1] - vh[1],
        ];
        let bearings: f64 = relative.iter().map(|x| cb * x * x).sum();
        let mounts = cf * (vh[0] * vh[0] + vh[1] * vh[1]);
        let delta_rate =
            s.driver_velocity_mps[1] - s.driven_velocity_mps[1] + s.relative_rotation_m[1];
        let c_m = model
            .coefficients_at(
                s.driver_angle_rad.rem_euclid(model.period_angle_rad()) + 1e-12 * omega_p,
            )
            .damping_n_s_per_m;
        dissipated += friction + bearings + mounts + c_m * delta_rate * delta_rate;
    }
    dissipated /= samples.len() as f64;
    eprintln!("input {input_w} W, dissipated {dissipated} W");
    assert!(
        (dissipated - input_w).abs() < 0.05 * input_w,
        "input {input_w} W vs dissipated {dissipated} W"
    );
}

/// The housing switched off is the seed's model: with band-limiting also off the state is the
/// seed's ten entries and every output is bit-for-bit that model's; band-limiting on adds
/// filter states that do not act back, so the point samples stay bit-for-bit the same.
#[test]
fn housing_off_is_the_seed_model_bit_for_bit() {
    let seed = run(
        &DynamicsParams::seed_model(),
        settings(IntegratorMode::Fast, 16),
        1e-3,
        2000,
    );
    let band_only = DynamicsParams {
        housing: HousingParams::disabled(),
        ..DynamicsParams::with_housing()
    };
    for integrator in [IntegratorMode::Fast, IntegratorMode::Reference] {
        let other = run(&band_only, settings(integrator, 16), 1e-3, 2000);
        let reference_seed = run(
            &DynamicsParams::seed_model(),
            settings(integrator, 16),
            1e-3,
            2000,
        );
        for (a, b) in reference_seed.iter().zip(&other) {
            assert_eq!(a.driver_accel_mps2, b.driver_accel_mps2);
            assert_eq!(a.driven_accel_mps2, b.driven_accel_mps2);
            assert_eq!(a.driver_displacement_m, b.driver_displacement_m);
            assert_eq!(a.mesh_force_n, b.mesh_force_n);
        }
        assert!(other[10].band_limited && !reference_seed[10].band_limited);
    }
    assert_eq!(model(&DynamicsParams::seed_model()).state_len(), 10);
    assert!(
        seed.iter()
            .all(|s| s.housing_point_accel_mps2 == [[0.0; 2]; 2])
    );
}

/// A housing of (near) infinite mass, or on (near) rigid mounts, does not move: the bearings
/// are then tied to the ground and the gear response converges to the seed model's.
#[test]
fn heavy_or_rigidly_mounted_housing_gives_back_the_seed_model() {
    let seed = run(
        &DynamicsParams::seed_model(),
        settings(IntegratorMode::Fast, 16),
        1e-3,
        1200,
    );
    let seed_y = driver_accel_y(&seed);
    let mut previous = f64::INFINITY;
    for mass_kg in [1e2, 1e4, 1e6] {
        let dynamics = DynamicsParams {
            housing: HousingParams {
                mass_kg,
                ..HousingParams::modelled().with_modes(&[])
            },
            band_limit: BandLimitParams::disabled(),
            ..DynamicsParams::with_housing()
        };
        let error = relative_error(
            &driver_accel_y(&run(
                &dynamics,
                settings(IntegratorMode::Fast, 16),
                1e-3,
                1200,
            )),
            &seed_y,
        );
        eprintln!("m_h = {mass_kg} kg: rel error {error:e}");
        assert!(error < previous);
        previous = error;
    }
    assert!(previous < 1e-4);
    let mut previous = f64::INFINITY;
    for stiffness in [1e10, 1e11, 1e12] {
        let dynamics = DynamicsParams {
            housing: HousingParams {
                mount_stiffness_n_per_m: stiffness,
                ..HousingParams::modelled().with_modes(&[])
            },
            band_limit: BandLimitParams::disabled(),
            ..DynamicsParams::with_housing()
        };
        let error = relative_error(
            &driver_accel_y(&run(
                &dynamics,
                settings(IntegratorMode::Fast, 16),
                1e-3,
                1200,
            )),
            &seed_y,
        );
        eprintln!("k_f = {stiffness} N/m: rel error {error:e}");
        assert!(error < previous);
        previous = error;
    }
    assert!(previous < 1e-2);
}

/// The fast mode (transition maps) reproduces the reference split-step RK4 on the housing
/// signal, band-limited and point-sampled, with a crack (the project's accuracy measure,
/// max |a - a_ref| / max |a_ref - mean|, as `gearbox_sim bench` reports it).
#[test]
fn fast_mode_matches_reference_on_the_housing_signal() {
    let dynamics = housed();
    let fast = run(&dynamics, settings(IntegratorMode::Fast, 16), 1.2e-3, 1200);
    let reference = run(
        &dynamics,
        settings(IntegratorMode::Reference, 16),
        1.2e-3,
        1200,
    );
    for location in [SensorLocation::DriverBearing, SensorLocation::DrivenBearing] {
        for axis in 0..2 {
            let f: Vec<f64> = fast
                .iter()
                .map(|s| s.accel_mps2_at(location)[axis])
                .collect();
            let r: Vec<f64> = reference
                .iter()
                .map(|s| s.accel_mps2_at(location)[axis])
                .collect();
            let fp: Vec<f64> = fast
                .iter()
                .map(|s| s.point_accel_mps2_at(location)[axis])
                .collect();
            let rp: Vec<f64> = reference
                .iter()
                .map(|s| s.point_accel_mps2_at(location)[axis])
                .collect();
            let (e, ep) = (relative_error(&f, &r), relative_error(&fp, &rp));
            eprintln!("{location:?} axis {axis}: band-limited {e:e}, point {ep:e}");
            assert!(e <= 1e-8 && ep <= 1e-8);
        }
    }
}

/// Same inputs, same bits.
#[test]
fn housing_runs_are_deterministic() {
    let a = run(&housed(), settings(IntegratorMode::Fast, 16), 1e-3, 500);
    let b = run(&housed(), settings(IntegratorMode::Fast, 16), 1e-3, 500);
    assert_eq!(a, b);
}

/// Band-limited outputs do not depend on the output rate nor on the integrator's grid: lines
/// of the housing's and the driver's band-limited acceleration and the band-limited RMS agree
/// within 0.5 % at 20, 40 and 160 kHz output and with a finer RK4 step (issue 9 item 6). The
/// point samples are shown to differ (aliasing), which is why the band-limited outputs exist.
#[test]
fn band_limited_outputs_do_not_depend_on_rate_or_grid() {
    let dynamics = housed();
    let cases = [
        (20_000.0, 16),
        (20_000.0, 32),
        (40_000.0, 8),
        (160_000.0, 2),
    ];
    let mut results = Vec::new();
    for (rate, oversampling) in cases {
        let samples = run(
            &dynamics,
            at_rate(rate, oversampling, IntegratorMode::Fast),
            1.2e-3,
            period_samples(rate),
        );
        let housing = housing_y(&samples);
        let driver: Vec<f64> = samples
            .iter()
            .map(|s| s.band_limited_driver_accel_mps2[1])
            .collect();
        let point: Vec<f64> = samples.iter().map(|s| s.driver_accel_mps2[1]).collect();
        let lines: Vec<f64> = [1000.0, 2000.0, 3000.0]
            .iter()
            .flat_map(|&f| [line(&housing, rate, f), line(&driver, rate, f)])
            .collect();
        results.push((
            rate,
            oversampling,
            lines,
            rms_ac(&housing),
            rms_ac(&driver),
            line(&point, rate, 1000.0),
        ));
    }
    let (_, _, base_lines, base_housing, base_driver, _) = results[0].clone();
    for (rate, oversampling, lines, housing, driver, point) in &results {
        eprintln!(
            "{rate} Hz x{oversampling}: lines {lines:.4?}, RMS housing {housing:.4}, driver {driver:.4}, point 1 kHz line {point:.3}"
        );
        for (a, b) in lines.iter().zip(&base_lines) {
            assert!((a - b).abs() < 5e-3 * b, "line {a} vs {b}");
        }
        assert!((housing - base_housing).abs() < 5e-3 * base_housing);
        assert!((driver - base_driver).abs() < 5e-3 * base_driver);
    }
}

/// In the periodic steady state a band-limited acceleration line equals (2 pi f)^2 times the
/// band-limited displacement line at the same frequency (a'' of a periodic signal), within
/// 1 %, for the gear body and the housing, at 20 kHz output.
#[test]
fn band_limited_acceleration_lines_are_omega_squared_displacement_lines() {
    let dynamics = housed();
    let rate = 20_000.0;
    let samples = run(
        &dynamics,
        at_rate(rate, 16, IntegratorMode::Fast),
        1.2e-3,
        period_samples(rate),
    );
    let pairs: [(Vec<f64>, Vec<f64>); 2] = [
        (
            samples
                .iter()
                .map(|s| s.band_limited_driver_accel_mps2[1])
                .collect(),
            samples
                .iter()
                .map(|s| s.band_limited_driver_displacement_m[1])
                .collect(),
        ),
        (
            housing_y(&samples),
            samples
                .iter()
                .map(|s| s.band_limited_housing_displacement_m[0][1])
                .collect(),
        ),
    ];
    for (accel, displacement) in &pairs {
        for f in [1000.0, 2000.0, 3000.0, 1040.0] {
            let (a, x) = (line(accel, rate, f), line(displacement, rate, f));
            let w2 = (std::f64::consts::TAU * f).powi(2);
            eprintln!("{f} Hz: a {a:.4e}, w^2 x {:.4e}", w2 * x);
            assert!((a - w2 * x).abs() < 0.01 * a, "{f} Hz: {a} vs {}", w2 * x);
        }
    }
}

/// Issue 9 item 2: the structural modes are one-way (no reaction on the gears), acceptable
/// where the housing barely changes the bearing forces. Measured here on the rigid casing,
/// which is two-way: its effect on the AC bearing forces (the modes' effective masses at the
/// bearings, `m_r / phi^2` = 59 kg and more, exceed the 18.5 kg casing, so their effect is
/// smaller still). Printed with `--nocapture`; the bound is what docs/design/physics.md 8.1
/// states.
#[test]
fn the_housing_barely_changes_the_bearing_forces() {
    let mut grounded = housed();
    grounded.housing.enabled = false;
    let samples = period_samples(20_000.0) * 4;
    let with = run(
        &housed(),
        settings(IntegratorMode::Fast, 16),
        1.2e-3,
        samples,
    );
    let without = run(
        &grounded,
        settings(IntegratorMode::Fast, 16),
        1.2e-3,
        samples,
    );
    for (index, name) in [
        (0, "driver x"),
        (1, "driver y"),
        (2, "driven x"),
        (3, "driven y"),
    ] {
        let a: Vec<f64> = with.iter().map(|s| s.bearing_forces_n[index]).collect();
        let b: Vec<f64> = without.iter().map(|s| s.bearing_forces_n[index]).collect();
        let change = (rms_ac(&a) - rms_ac(&b)).abs() / rms_ac(&b);
        eprintln!(
            "{name}: AC RMS {:.2} N with the housing, {:.2} N grounded ({:.2} %)",
            rms_ac(&a),
            rms_ac(&b),
            100.0 * change
        );
        assert!(change < 0.03, "{name}: {change}");
    }
}
