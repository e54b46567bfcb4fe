//! The seeded nuisances (docs/design/nuisances.md): driver speed drift and jitter, load noise
//! and ripple, sensor gain and misalignment. Invariants: zero amplitudes are bit-identical to
//! no nuisance; the random fluctuations have the configured RMS and a flat spectrum up to
//! their bandwidth and none above (the spectral representation method, Shinozuka and
//! Deodatis 1991, Appl. Mech. Rev. 44(4): the mean square is the sum of the cosines' a^2 / 2);
//! ripple at the configured shaft order shows in the load torque with its amplitude; the
//! per-run sensor draws have the configured sigma; same seed, same bytes; a bad value's error
//! names the parameter.

use gearbox_sim_core::config::{GearboxConfig, ParamValue, ValueSource};
use gearbox_sim_core::physics::{
    BandLimitedNoise, FastModeStatus, GearSide, NuisanceStream, nuisance_rng,
};
use gearbox_sim_core::sensor::SensorPreset;
use gearbox_sim_core::sim::{Block, Gearbox};
use rustfft::FftPlanner;
use rustfft::num_complex::Complex;

fn config() -> GearboxConfig {
    let mut c = GearboxConfig::default();
    c.crack.depth_m = 1.0e-3;
    c.sensors.seed = 5;
    c.simulation.settling_time_s = 0.02;
    c.features.window_revolutions = 4;
    c
}

fn run_blocks(config: &GearboxConfig, samples: usize, block_len: usize) -> (Block, Gearbox) {
    let mut engine = Gearbox::new(config, config.constant_inputs()).unwrap();
    let mut all = Block::default();
    let mut block = Block::default();
    let mut done = 0;
    while done < samples {
        let n = block_len.min(samples - done);
        block.clear();
        engine.advance(n, &mut block).unwrap();
        all.model.extend_from_slice(&block.model);
        for i in 0..2 {
            all.sensors[i].extend_from_slice(&block.sensors[i]);
            all.sensor_inputs[i].extend_from_slice(&block.sensor_inputs[i]);
        }
        all.features.append(&mut block.features);
        done += n;
    }
    (all, engine)
}

fn run(config: &GearboxConfig, samples: usize) -> Block {
    run_blocks(config, samples, 200).0
}

fn set(config: &mut GearboxConfig, name: &str, value: ParamValue) {
    config
        .apply(name, &value, &ValueSource::CommandLine)
        .unwrap();
}

/// Every nuisance switched on with amplitude zero (non-default seed, bandwidths, orders)
/// gives the same bytes as no nuisance at all.
#[test]
fn zero_amplitudes_are_bit_identical_to_off() {
    let off = config();
    let mut zero = config();
    set(&mut zero, "nuisance.seed", ParamValue::Integer(99));
    set(
        &mut zero,
        "nuisance.speed_drift.bandwidth_hz",
        ParamValue::Double(2.0),
    );
    set(
        &mut zero,
        "nuisance.speed_jitter.bandwidth_hz",
        ParamValue::Double(50.0),
    );
    set(
        &mut zero,
        "nuisance.load_ripple.orders",
        ParamValue::DoubleArray(vec![1.0, 2.0]),
    );
    set(
        &mut zero,
        "nuisance.load_ripple.amplitudes_fraction",
        ParamValue::DoubleArray(vec![0.0, 0.0]),
    );
    zero.validate().unwrap();
    assert!(!zero.nuisance.any_on());
    let a = run(&off, 1000);
    let b = run(&zero, 1000);
    assert_eq!(a.model, b.model);
    assert_eq!(a.sensors, b.sensors);
}

/// One-sided power spectrum of `x` sampled at `rate_hz` (periodogram, bin k at k rate / n).
fn power_spectrum(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    let mut buffer: Vec<Complex<f64>> = x.iter().map(|&v| Complex::new(v, 0.0)).collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buffer);
    buffer[..n / 2].iter().map(|c| c.norm_sqr()).collect()
}

/// Over a long draw (2000 s, 100 Hz), a fluctuation of RMS 0.01 and bandwidth 5 Hz has that
/// RMS within 3 %, no power above its bandwidth, and half its power in each half of its band
/// (flat spectrum) within 10 %; it is Gaussian-like (kurtosis near 3).
#[test]
fn a_long_draw_has_the_configured_rms_and_spectrum() {
    let (rms, bandwidth_hz, rate_hz, n) = (0.01, 5.0, 100.0, 200_000);
    let noise = BandLimitedNoise::new(
        rms,
        bandwidth_hz,
        &mut nuisance_rng(42, NuisanceStream::SpeedJitter),
    );
    let x: Vec<f64> = (0..n).map(|i| noise.value_at(i as f64 / rate_hz)).collect();
    let mean_square = x.iter().map(|v| v * v).sum::<f64>() / n as f64;
    let realised = mean_square.sqrt();
    assert!((realised / rms - 1.0).abs() < 0.03, "rms {realised}");
    let fourth = x.iter().map(|v| v.powi(4)).sum::<f64>() / n as f64;
    let kurtosis = fourth / (mean_square * mean_square);
    assert!((kurtosis - 3.0).abs() < 0.2, "kurtosis {kurtosis}");
    let p = power_spectrum(&x);
    let bin_hz = rate_hz / n as f64;
    let band = |lo: f64, hi: f64| -> f64 {
        p.iter()
            .enumerate()
            .filter(|(k, _)| (lo..hi).contains(&(*k as f64 * bin_hz)))
            .map(|(_, v)| v)
            .sum()
    };
    let total = band(0.0, rate_hz / 2.0);
    let above = band(bandwidth_hz * 1.02, rate_hz / 2.0);
    assert!(above / total < 1e-3, "above the band {}", above / total);
    let lower = band(0.0, bandwidth_hz / 2.0) / total;
    assert!((lower - 0.5).abs() < 0.05, "lower half {lower}");
}

fn speed_config() -> GearboxConfig {
    let mut c = config();
    set(&mut c, "nuisance.seed", ParamValue::Integer(3));
    set(
        &mut c,
        "nuisance.speed_drift.rms_fraction",
        ParamValue::Double(0.01),
    );
    set(
        &mut c,
        "nuisance.speed_jitter.rms_fraction",
        ParamValue::Double(0.002),
    );
    c.validate().unwrap();
    c
}

/// The engine's realised speed is the scheduled speed times (1 + drift + jitter) at every
/// sample; the driver angle advances by the trapezoid of the speed (the integrator's phase
/// advance), the run is on the general RK4, and block boundaries change nothing.
#[test]
fn the_engine_realises_the_speed_fluctuation_continuously() {
    let c = speed_config();
    let fluctuation = c.nuisance.fluctuation();
    let (a, engine) = run_blocks(&c, 800, 200);
    let nominal = c.operating.driver_speed_rad_s();
    for s in &a.model {
        let expected = nominal * (1.0 + fluctuation.speed_deviation_at(s.time_s));
        assert!(
            (s.driver_speed_rad_s - expected).abs() <= 1e-12 * expected,
            "t {} speed {} expected {expected}",
            s.time_s,
            s.driver_speed_rad_s
        );
    }
    let h = 1.0 / c.simulation.sample_rate_hz;
    for w in a.model.windows(2) {
        let advance = w[1].driver_angle_rad - w[0].driver_angle_rad;
        let trapezoid = 0.5 * (w[0].driver_speed_rad_s + w[1].driver_speed_rad_s) * h;
        assert!((advance - trapezoid).abs() < 1e-9, "{advance} {trapezoid}");
    }
    assert_eq!(
        engine.dynamics().fast_mode_status(),
        FastModeStatus::SpeedChanging
    );
    let (b, _) = run_blocks(&c, 800, 137);
    assert_eq!(a.model, b.model, "block boundaries must not matter");
    assert_eq!(a.sensors, b.sensors);
}

/// Ripple at order 2 of the driven shaft, 5 % of 60 N m: the load torque has a 3 N m line at
/// twice the driven shaft rate (80 Hz at 2000 rpm driver, 2400 rpm driven) and the fast path
/// stays on (a torque is an input of its transition maps).
#[test]
fn ripple_at_the_configured_order_appears_in_the_torque() {
    let mut c = config();
    set(
        &mut c,
        "nuisance.load_ripple.orders",
        ParamValue::DoubleArray(vec![2.0]),
    );
    set(
        &mut c,
        "nuisance.load_ripple.amplitudes_fraction",
        ParamValue::DoubleArray(vec![0.05]),
    );
    c.validate().unwrap();
    // 0.25 s: 10 driven revolutions, 20 ripple cycles, on whole bins.
    let (block, engine) = run_blocks(&c, 5000, 500);
    assert_eq!(engine.dynamics().fast_mode_status(), FastModeStatus::Table);
    assert_eq!(engine.dynamics().stats().fallback_samples, 0);
    let torque: Vec<f64> = block.model.iter().map(|s| s.load_torque_nm).collect();
    let n = torque.len() as f64;
    let mean = torque.iter().sum::<f64>() / n;
    assert!((mean - 60.0).abs() < 0.01, "mean {mean}");
    let line = |frequency_hz: f64| {
        let (mut re, mut im) = (0.0, 0.0);
        for s in &block.model {
            let phase = std::f64::consts::TAU * frequency_hz * s.time_s;
            re += s.load_torque_nm * phase.cos();
            im += s.load_torque_nm * phase.sin();
        }
        2.0 * (re * re + im * im).sqrt() / n
    };
    let driven_hz = 2000.0 / 60.0 * 30.0 / 25.0;
    let at_order = line(2.0 * driven_hz);
    assert!((at_order - 3.0).abs() < 0.03, "line {at_order} N m");
    assert!(line(driven_hz) < 0.03, "order 1 {}", line(driven_hz));
}

/// Load noise of RMS 2 %: the realised torque deviation has that RMS over a draw of many
/// bandwidth periods (pure function, 500 s), and the engine applies it sample by sample.
#[test]
fn load_noise_has_its_rms_in_the_engine() {
    let mut c = config();
    set(
        &mut c,
        "nuisance.load_noise.rms_fraction",
        ParamValue::Double(0.02),
    );
    c.validate().unwrap();
    let fluctuation = c.nuisance.fluctuation();
    let n = 50_000;
    let rms = ((0..n)
        .map(|i| {
            fluctuation
                .load_deviation_at(i as f64 * 0.01, 0.0, 1.0)
                .powi(2)
        })
        .sum::<f64>()
        / n as f64)
        .sqrt();
    assert!((rms / 0.02 - 1.0).abs() < 0.05, "rms {rms}");
    let block = run(&c, 400);
    for s in &block.model {
        let expected = 60.0 * (1.0 + fluctuation.load_deviation_at(s.time_s, 0.0, 1.0));
        assert!((s.load_torque_nm - expected).abs() < 1e-9);
    }
}

fn std_dev(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// Over 4000 runs (seeds), the gain errors and the misalignment components have the
/// configured sigma within 5 % (the standard error of a sigma estimate from n draws is
/// sigma / sqrt(2 n) = 1.1 %), mean 1 and 0, and the two sensors' draws are uncorrelated.
#[test]
fn sensor_draws_have_the_configured_sigma_over_many_runs() {
    let mut c = config();
    c.nuisance.driver_sensor.gain_sigma = 0.03;
    c.nuisance.driver_sensor.misalignment_sigma_rad = 0.02;
    c.nuisance.driven_sensor.gain_sigma = 0.05;
    c.validate().unwrap();
    let mut gains = Vec::new();
    let mut driven_gains = Vec::new();
    let mut angles = [Vec::new(), Vec::new(), Vec::new()];
    for seed in 0..4000 {
        c.nuisance.seed = seed;
        let driver = c.nuisance.installation(GearSide::Driver);
        let driven = c.nuisance.installation(GearSide::Driven);
        gains.push(driver.gain);
        driven_gains.push(driven.gain);
        for (axis, list) in angles.iter_mut().enumerate() {
            list.push(driver.misalignment_rad[axis]);
        }
        assert_eq!(driven.misalignment_rad, [0.0; 3]);
    }
    let (mean, sigma) = std_dev(&gains);
    assert!((mean - 1.0).abs() < 0.003, "mean {mean}");
    assert!((sigma / 0.03 - 1.0).abs() < 0.05, "gain sigma {sigma}");
    let (_, sigma) = std_dev(&driven_gains);
    assert!(
        (sigma / 0.05 - 1.0).abs() < 0.05,
        "driven gain sigma {sigma}"
    );
    for list in &angles {
        let (mean, sigma) = std_dev(list);
        assert!(mean.abs() < 0.002, "mean {mean}");
        assert!((sigma / 0.02 - 1.0).abs() < 0.05, "angle sigma {sigma}");
    }
    let (ma, sa) = std_dev(&gains);
    let (mb, sb) = std_dev(&driven_gains);
    let covariance = gains
        .iter()
        .zip(&driven_gains)
        .map(|(a, b)| (a - ma) * (b - mb))
        .sum::<f64>()
        / (gains.len() as f64 - 1.0);
    assert!((covariance / (sa * sb)).abs() < 0.05);
}

/// The drawn installation reaches the sensor chain: with the noise-free ideal preset each
/// sample is `gain R` times what the sensor took (R a rotation by -misalignment), and the
/// physics is unchanged.
#[test]
fn the_drawn_installation_scales_and_rotates_the_readings() {
    let mut c = config();
    c.sensors.driver.preset = SensorPreset::Ideal;
    let nominal = run(&c, 600);
    c.nuisance.seed = 17;
    c.nuisance.driver_sensor.gain_sigma = 0.05;
    c.nuisance.driver_sensor.misalignment_sigma_rad = 0.03;
    c.validate().unwrap();
    let installation = c.nuisance.installation(GearSide::Driver);
    assert!(installation.gain != 1.0);
    let spread = run(&c, 600);
    assert_eq!(nominal.model, spread.model);
    let m = installation.matrix();
    for (sample, input) in spread.sensors[0].iter().zip(&spread.sensor_inputs[0]) {
        for (r, row) in m.iter().enumerate() {
            let expected: f64 = (0..3).map(|k| row[k] * input[k]).sum();
            assert!((sample.accel_mps2[r] - expected).abs() <= 1e-9 * (1.0 + expected.abs()));
        }
    }
    // gain R: rows orthogonal with norm gain; det gain^3 > 0.
    for i in 0..3 {
        for j in 0..3 {
            let dot: f64 = (0..3).map(|k| m[i][k] * m[j][k]).sum();
            let expected = if i == j {
                installation.gain.powi(2)
            } else {
                0.0
            };
            assert!((dot - expected).abs() < 1e-12);
        }
    }
    // A small rotation of the axes about z by +e: a vector along x reads (cos e, -sin e, 0).
    let about_z = gearbox_sim_core::sensor::Installation {
        gain: 1.0,
        misalignment_rad: [0.0, 0.0, 0.01],
    };
    let read = gearbox_sim_core::sensor::Installation::apply(&about_z.matrix(), [1.0, 0.0, 0.0]);
    assert!((read[0] - 0.01f64.cos()).abs() < 1e-15);
    assert!((read[1] + 0.01f64.sin()).abs() < 1e-15);
}

/// Same nuisance seed, same bytes; another seed, other speed and other samples.
#[test]
fn nuisances_are_deterministic_by_seed() {
    // Load noise and sensor spread (the speed's determinism is checked above, across block
    // sizes): the fast path keeps this quick.
    let mut c = config();
    c.nuisance.seed = 3;
    c.nuisance.load_noise.rms_fraction = 0.02;
    c.nuisance.driver_sensor.gain_sigma = 0.02;
    let a = run(&c, 600);
    let b = run(&c, 600);
    assert_eq!(a.model, b.model);
    assert_eq!(a.sensors, b.sensors);
    c.nuisance.seed = 4;
    let d = run(&c, 600);
    assert_ne!(a.model, d.model);
}

/// A bad nuisance value's error names the parameter.
#[test]
fn a_bad_value_names_its_parameter() {
    // (the bad parameter, its value, another setting it needs to be bad)
    type Case = (&'static str, ParamValue, Option<(&'static str, ParamValue)>);
    let cases: [Case; 7] = [
        (
            "nuisance.speed_drift.rms_fraction",
            ParamValue::Double(-0.01),
            None,
        ),
        (
            "nuisance.speed_jitter.rms_fraction",
            ParamValue::Double(0.1),
            None,
        ),
        (
            "nuisance.load_noise.bandwidth_hz",
            ParamValue::Double(0.0),
            None,
        ),
        (
            "nuisance.load_ripple.amplitudes_fraction",
            ParamValue::DoubleArray(vec![0.1]),
            Some((
                "nuisance.load_ripple.orders",
                ParamValue::DoubleArray(vec![]),
            )),
        ),
        (
            "nuisance.load_ripple.orders",
            ParamValue::DoubleArray(vec![-1.0]),
            Some((
                "nuisance.load_ripple.amplitudes_fraction",
                ParamValue::DoubleArray(vec![0.1]),
            )),
        ),
        (
            "nuisance.sensor.driven.gain_sigma",
            ParamValue::Double(0.5),
            None,
        ),
        (
            "nuisance.sensor.driver.misalignment_sigma_rad",
            ParamValue::Double(0.2),
            None,
        ),
    ];
    for (name, value, other) in cases {
        let mut c = GearboxConfig::default();
        c.apply(name, &value, &ValueSource::CommandLine).unwrap();
        if let Some((other, v)) = other {
            c.apply(other, &v, &ValueSource::CommandLine).unwrap();
        }
        let err = c.validate().unwrap_err().to_string();
        assert!(err.contains(name), "{name}: {err}");
    }
    let mut c = GearboxConfig::default();
    let err = c
        .apply(
            "nuisance.load_ripple.shaft",
            &ParamValue::String("motor".into()),
            &ValueSource::CommandLine,
        )
        .unwrap_err()
        .to_string();
    assert!(err.contains("nuisance.load_ripple.shaft"), "{err}");
}
