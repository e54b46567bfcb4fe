//! Eccentricity (run-out) of the gears in the dynamics (docs/design/faults.md, "Eccentricity").
//!
//! What the literature reports, and what is checked here:
//! - An eccentric gear modulates the mesh vibration at its shaft rate: sidebands at
//!   `k f_mesh +- f_shaft` around the mesh harmonics, with no fault on any tooth and no impulse
//!   (Randall 1982, "A new method of modeling gear faults", J. Mech. Des. 104:259: eccentricity
//!   is a once-per-revolution amplitude and phase modulation of the tooth-meshing signal;
//!   PHM-BGU `calcEccentricityMeshForceT.m`: the force `k(t) e(t)`, `e` at both shaft angles).
//!   The driver (30 teeth, 2000 rpm) turns at 33.3 Hz, the driven gear (25 teeth) at 40 Hz;
//!   the mesh is at 1000 Hz. A crack, by contrast, gives one impulse per revolution of its gear
//!   (seed paper, Sec. 3.2): the response it adds is concentrated where the cracked tooth
//!   meshes and has a high kurtosis; the eccentricity's is spread over the revolution as its
//!   sine envelope.
//! - How large: in this model the sidebands are small (7e-5 of the mesh line for 10 um): the
//!   free torsional coordinate takes the slow error up, so `delta + e` barely changes and
//!   `k(t) (delta + e)` is modulated only by the inertia force of that motion. The larger
//!   mechanism, the contact timing and load positions shifting with `e`, is not modelled
//!   (docs/design/faults.md, "Eccentricity", limits).
//! - Invariants: zero amplitude is the healthy engine bit for bit; the sidebands are linear in
//!   the amplitude (the model is linear in `e`); the gears take a slow transmission error up by
//!   turning (at the shaft rate, far below the mesh resonance, `delta ~ -e`: the sign
//!   convention `F = k (delta + e) + c (delta' + e')`); the fast path (maps over whole
//!   revolutions of both gears, lcm(30, 25) = 150 mesh cycles) reproduces the reference RK4.

use crate::dynamics_common::{crack_shape, model, relative_error, settings};
use gearbox_sim_core::physics::{
    DynamicsParams, DynamicsSample, DynamicsSimulator, Eccentricity, FastModeStatus, InputSchedule,
    IntegratorMode,
};
use rustfft::{FftPlanner, num_complex::Complex};

const FS_HZ: f64 = 20_000.0;
/// 0.6 s: four periods of 0.15 s, 1.667 Hz bins: 33.3, 40 and 1000 Hz all fall on bins.
const N: usize = 12_000;

fn run(
    integrator: IntegratorMode,
    eccentricity: Eccentricity,
    crack_depth_m: f64,
    samples: usize,
) -> Vec<DynamicsSample> {
    let mut m = model(&DynamicsParams::seed_model());
    m.set_eccentricity(eccentricity).unwrap();
    let mut sim = DynamicsSimulator::new(
        m,
        settings(integrator, 16),
        InputSchedule::constant(60.0, crack_depth_m, 2000.0),
        crack_shape(),
    )
    .unwrap();
    sim.settle().unwrap();
    let mut out = vec![DynamicsSample::default(); samples];
    sim.fill(&mut out).unwrap();
    if integrator == IntegratorMode::Fast {
        assert_eq!(sim.fast_mode_status(), FastModeStatus::Table);
        assert_eq!(sim.stats().fallback_samples, 0);
    }
    out
}

fn driver(amplitude_m: f64) -> Eccentricity {
    Eccentricity {
        driver_m: amplitude_m,
        driver_phase_rad: 0.4,
        ..Eccentricity::default()
    }
}

fn driven(amplitude_m: f64) -> Eccentricity {
    Eccentricity {
        driven_m: amplitude_m,
        driven_phase_rad: -1.0,
        ..Eccentricity::default()
    }
}

fn accel(samples: &[DynamicsSample]) -> Vec<f64> {
    samples.iter().map(|s| s.driver_accel_mps2[1]).collect()
}

/// One-sided amplitude spectrum 2|X_k|/N of the mean-removed signal (rectangular window: every
/// line of interest falls on a bin).
fn amplitude_spectrum(signal: &[f64]) -> Vec<f64> {
    let mean = signal.iter().sum::<f64>() / signal.len() as f64;
    let mut buffer: Vec<Complex<f64>> = signal
        .iter()
        .map(|&x| Complex::new(x - mean, 0.0))
        .collect();
    FftPlanner::new()
        .plan_fft_forward(buffer.len())
        .process(&mut buffer);
    let n = signal.len() as f64;
    buffer[..signal.len() / 2]
        .iter()
        .map(|c| 2.0 * c.norm() / n)
        .collect()
}

fn bin(freq_hz: f64) -> usize {
    (freq_hz * N as f64 / FS_HZ).round() as usize
}

/// Sum of the first-order sidebands `k f_mesh +- f_shaft` around the first three harmonics.
fn sidebands(spectrum: &[f64], shaft_hz: f64) -> f64 {
    (1..=3)
        .flat_map(|k| [-1.0, 1.0].map(|s| spectrum[bin(1000.0 * f64::from(k) + s * shaft_hz)]))
        .sum()
}

fn kurtosis(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let m2 = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    let m4 = x.iter().map(|v| (v - mean).powi(4)).sum::<f64>() / n;
    m4 / (m2 * m2)
}

#[test]
fn zero_amplitude_is_exactly_healthy() {
    let healthy = run(IntegratorMode::Fast, Eccentricity::default(), 0.0, 2000);
    // Phases without amplitude change nothing either, and the period stays one revolution of
    // the driven gear.
    let zero = Eccentricity {
        driver_phase_rad: 1.0,
        driven_phase_rad: 2.0,
        ..Eccentricity::default()
    };
    let mut m = model(&DynamicsParams::seed_model());
    m.set_eccentricity(zero).unwrap();
    assert_eq!(m.period_mesh_cycles(), 25);
    let same = run(IntegratorMode::Fast, zero, 0.0, 2000);
    assert_eq!(healthy, same);
    assert!(same.iter().all(|s| s.transmission_error_m == 0.0));
}

#[test]
fn fast_path_reproduces_the_reference_over_whole_revolutions_of_both_gears() {
    let both = Eccentricity {
        driver_m: 20e-6,
        driver_phase_rad: 0.4,
        driven_m: 30e-6,
        driven_phase_rad: -1.0,
    };
    let mut m = model(&DynamicsParams::seed_model());
    m.set_eccentricity(both).unwrap();
    assert_eq!(m.period_mesh_cycles(), 150);
    // Two periods of the table (0.3 s).
    let samples = 6000;
    let fast = run(IntegratorMode::Fast, both, 0.0, samples);
    let reference = run(IntegratorMode::Reference, both, 0.0, samples);
    let error = relative_error(&accel(&fast), &accel(&reference));
    eprintln!("fast vs reference with eccentricity: {error:e}");
    assert!(error < 1e-8, "fast vs reference: {error}");
    let force = |s: &[DynamicsSample]| s.iter().map(|x| x.mesh_force_n).collect::<Vec<_>>();
    assert!(relative_error(&force(&fast), &force(&reference)) < 1e-8);
    // The transmission error is e_p sin(theta_p + phi_p) + e_g sin(theta_g + phi_g) at the
    // nominal shaft angles (pair 0, the reference pair, entered at angle 0).
    for s in fast.iter().step_by(97) {
        let expected =
            20e-6 * (s.driver_angle_rad + 0.4).sin() + 30e-6 * (s.driven_angle_rad - 1.0).sin();
        assert!((s.transmission_error_m - expected).abs() < 1e-15);
    }
}

#[test]
fn eccentricity_gives_shaft_rate_sidebands_rising_with_amplitude() {
    let healthy = amplitude_spectrum(&accel(&run(
        IntegratorMode::Fast,
        Eccentricity::default(),
        0.0,
        N,
    )));
    let mesh_line = healthy[bin(1000.0)];
    let driver_rate_hz = 2000.0 / 60.0;
    let driven_rate_hz = 2000.0 / 60.0 * 30.0 / 25.0;
    assert!(sidebands(&healthy, driver_rate_hz) < 1e-6 * mesh_line);
    assert!(sidebands(&healthy, driven_rate_hz) < 1e-6 * mesh_line);
    let levels: Vec<(f64, f64)> = [10e-6, 20e-6]
        .iter()
        .map(|&e| {
            let p = amplitude_spectrum(&accel(&run(IntegratorMode::Fast, driver(e), 0.0, N)));
            let g = amplitude_spectrum(&accel(&run(IntegratorMode::Fast, driven(e), 0.0, N)));
            // Each gear's run-out modulates at its own shaft rate only.
            assert!(sidebands(&p, driven_rate_hz) < 1e-6 * mesh_line);
            assert!(sidebands(&g, driver_rate_hz) < 1e-6 * mesh_line);
            (sidebands(&p, driver_rate_hz), sidebands(&g, driven_rate_hz))
        })
        .collect();
    eprintln!("sidebands (sum of 6) at 10 and 20 um: {levels:?}, mesh line {mesh_line} m/s^2");
    for (p, g) in &levels {
        assert!(*p > 2e-5 * mesh_line && *g > 2e-5 * mesh_line);
    }
    // Linear in the amplitude: twice the run-out, twice the sidebands.
    assert!((levels[1].0 / levels[0].0 - 2.0).abs() < 1e-3, "{levels:?}");
    assert!((levels[1].1 / levels[0].1 - 2.0).abs() < 1e-3, "{levels:?}");
}

#[test]
fn eccentricity_gives_no_impulse_where_a_crack_does() {
    let healthy = accel(&run(IntegratorMode::Fast, Eccentricity::default(), 0.0, N));
    let added = |signal: Vec<f64>| -> Vec<f64> {
        signal.iter().zip(&healthy).map(|(x, h)| x - h).collect()
    };
    let eccentric = added(accel(&run(IntegratorMode::Fast, driven(20e-6), 0.0, N)));
    let cracked = added(accel(&run(
        IntegratorMode::Fast,
        Eccentricity::default(),
        1.2e-3,
        N,
    )));
    let (k_ecc, k_crack) = (kurtosis(&eccentric), kurtosis(&cracked));
    let (s_ecc, s_crack) = (peak_share(&eccentric), peak_share(&cracked));
    eprintln!(
        "added response: kurtosis eccentricity {k_ecc}, crack 1.2 mm {k_crack}; energy share of \
         the 3 strongest of 25 mesh cycles of a driven revolution: {s_ecc}, {s_crack}"
    );
    // The eccentricity's response is spread over the revolution as its sine envelope: the
    // strongest 3 of 25 cycles hold about 3 x 2 / 25 = 24 % of the energy (sin^2 peaks at
    // twice its mean); the crack's is concentrated where the cracked tooth meshes.
    assert!(s_ecc < 0.3, "eccentricity looks localised: {s_ecc}");
    assert!(s_crack > 0.6, "crack not localised: {s_crack}");
    // Kurtosis: the eccentricity modulates the ringing after each pair's entry and exit (4.7
    // here, not the 3 of a sine-modulated carrier), far below the crack's impulse.
    assert!(k_ecc < 6.0, "eccentricity looks impulsive: {k_ecc}");
    assert!(
        k_crack > 4.0 * k_ecc,
        "crack {k_crack} vs eccentricity {k_ecc}"
    );
}

/// Share of the energy of `x` (20 kHz, 1000 Hz mesh, 25 mesh cycles per driven revolution,
/// whole revolutions) in the 3 strongest mesh cycles of the revolution, summed over
/// revolutions.
fn peak_share(x: &[f64]) -> f64 {
    let per_cycle = 20;
    let mut energy = [0.0; 25];
    for (i, chunk) in x.chunks(per_cycle).enumerate() {
        energy[i % 25] += chunk.iter().map(|v| v * v).sum::<f64>();
    }
    let total: f64 = energy.iter().sum();
    energy.sort_by(|a, b| b.total_cmp(a));
    energy[..3].iter().sum::<f64>() / total
}

#[test]
fn gears_take_a_slow_transmission_error_up_by_turning() {
    // At the shaft rate (40 Hz) the mesh is quasi-static: delta + e stays at F / k, so the
    // deflection's 40 Hz line is the transmission error's with the opposite sign, and the mesh
    // force barely sees it (k e would be 45 kN for 30 um).
    let e = driven(30e-6);
    let samples = run(IntegratorMode::Fast, e, 0.0, N);
    let healthy = run(IntegratorMode::Fast, Eccentricity::default(), 0.0, N);
    let shaft = bin(40.0);
    let line = |x: Vec<f64>| {
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        let mut b: Vec<Complex<f64>> = x.iter().map(|&v| Complex::new(v - mean, 0.0)).collect();
        FftPlanner::new().plan_fft_forward(b.len()).process(&mut b);
        b[shaft] * (2.0 / x.len() as f64)
    };
    let deflection = line(samples.iter().map(|s| s.mesh_deflection_m).collect());
    let error = line(samples.iter().map(|s| s.transmission_error_m).collect());
    assert!((error.norm() - 30e-6).abs() < 1e-9, "{}", error.norm());
    let ratio = deflection / error;
    eprintln!("40 Hz line of delta / e = {ratio}");
    assert!(
        (ratio.re + 1.0).abs() < 0.02 && ratio.im.abs() < 0.02,
        "{ratio}"
    );
    let rms = |x: &[DynamicsSample]| {
        let m = x.iter().map(|s| s.mesh_force_n).sum::<f64>() / x.len() as f64;
        (x.iter().map(|s| (s.mesh_force_n - m).powi(2)).sum::<f64>() / x.len() as f64).sqrt()
    };
    let mean_force =
        |x: &[DynamicsSample]| x.iter().map(|s| s.mesh_force_n).sum::<f64>() / x.len() as f64;
    assert!((mean_force(&samples) / mean_force(&healthy) - 1.0).abs() < 1e-3);
    assert!(rms(&samples) < 0.2 * 1.5e9 * 30e-6, "{}", rms(&samples));
}
