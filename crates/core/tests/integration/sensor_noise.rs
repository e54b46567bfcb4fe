//! Random errors of the accelerometer model: white noise, constant bias, Gauss-Markov bias,
//! determinism by seed, independent streams and chunking invariance.
//!
//! Oracles: per-sample white-noise sigma = density x sqrt(bandwidth) (docs/design/signal.md; Gazebo
//! classic `GaussianNoiseModel`, `gazebo/sensors/Noise.cc`, applies a per-sample N(0, sigma)
//! and a bias drawn once per run); quantisation adds LSB^2/12 of variance when sigma > LSB
//! (Widrow & Kollar, *Quantization Noise*, 2008, ch. 4); a first-order Gauss-Markov sequence
//! b[n+1] = phi b[n] + sigma sqrt(1 - phi^2) w[n] has stationary std sigma and lag-1
//! autocorrelation phi = exp(-dt/tau) (Brown & Hwang, *Random Signals and Applied Kalman
//! Filtering*, 4th ed., sec. 2.9). Tolerances are 5 standard errors of the estimator.

use gearbox_sim_core::sensor::{Accelerometer, AccelerometerConfig, SensorPreset, SensorSample};

fn run(sensor: &mut Accelerometer, input: &[[f64; 3]]) -> Vec<SensorSample> {
    let mut out = Vec::new();
    sensor.push(input, &mut out);
    out
}

/// Per-axis means and (population) variances.
fn axis_moments(samples: &[SensorSample]) -> ([f64; 3], [f64; 3]) {
    let n = samples.len() as f64;
    let mean: [f64; 3] =
        std::array::from_fn(|a| samples.iter().map(|s| s.accel_mps2[a]).sum::<f64>() / n);
    let var = std::array::from_fn(|a| {
        samples
            .iter()
            .map(|s| (s.accel_mps2[a] - mean[a]).powi(2))
            .sum::<f64>()
            / n
    });
    (mean, var)
}

fn white_noise_only(preset: SensorPreset) -> AccelerometerConfig {
    AccelerometerConfig {
        constant_bias_sigma_mps2: 0.0,
        dynamic_bias_sigma_mps2: 0.0,
        gravity: gearbox_sim_core::sensor::GravityConfig {
            enabled: false,
            ..Default::default()
        },
        ..AccelerometerConfig::from_preset(preset)
    }
}

#[test]
fn white_noise_sigma_is_density_times_sqrt_bandwidth_for_each_preset() {
    for preset in [SensorPreset::Iis3dwb, SensorPreset::Adxl1002] {
        let config = white_noise_only(preset);
        let internal_rate_hz = 4.0 * config.output_rate_hz;
        let mut sensor = Accelerometer::new(&config, internal_rate_hz, 7).unwrap();
        let input = vec![[0.0; 3]; 4 * 100_000];
        let out = run(&mut sensor, &input);
        assert_eq!(out.len(), 100_000);
        let sigma = config.noise_sigma_mps2();
        assert_eq!(sensor.noise_sigma_mps2(), sigma);
        let lsb = config.lsb_mps2().unwrap();
        let expected_var = sigma * sigma + lsb * lsb / 12.0;
        let (_, var) = axis_moments(&out);
        let pooled_var = var.iter().sum::<f64>() / 3.0;
        // Sample variance of N Gaussian draws: relative standard error sqrt(2/N).
        let tolerance = 5.0 * (2.0 / (3.0 * out.len() as f64)).sqrt();
        let relative_error = (pooled_var / expected_var - 1.0).abs();
        assert!(
            relative_error < tolerance,
            "{preset}: variance {pooled_var:e} vs {expected_var:e} (rel. {relative_error:e} > {tolerance:e})"
        );
    }
    // Datasheet numbers: IIS3DWB 75 ug/sqrt(Hz) x sqrt(6300 Hz) = 5.95 mg; ADXL1002
    // 25 ug/sqrt(Hz) x sqrt(11 kHz) = 2.62 mg.
    let mg = 9.80665e-3;
    let iis = AccelerometerConfig::from_preset(SensorPreset::Iis3dwb).noise_sigma_mps2() / mg;
    let adxl = AccelerometerConfig::from_preset(SensorPreset::Adxl1002).noise_sigma_mps2() / mg;
    assert!((iis - 5.953).abs() < 0.001, "{iis}");
    assert!((adxl - 2.622).abs() < 0.001, "{adxl}");
}

#[test]
fn ideal_preset_adds_no_noise() {
    let config = AccelerometerConfig::from_preset(SensorPreset::Ideal);
    assert_eq!(config.noise_sigma_mps2(), 0.0);
    let mut sensor = Accelerometer::new(&config, 320_000.0, 7).unwrap();
    let out = run(&mut sensor, &vec![[0.0; 3]; 320_000]);
    assert_eq!(out.len(), 20_000);
    assert!(out.iter().all(|s| s.accel_mps2 == [0.0; 3]));
    assert_eq!(sensor.saturation_counts(), [0; 3]);
}

#[test]
fn constant_bias_is_drawn_once_with_the_configured_sigma() {
    let sigma = 0.1;
    let config = AccelerometerConfig {
        constant_bias_sigma_mps2: sigma,
        ..AccelerometerConfig::from_preset(SensorPreset::Ideal)
    };
    let mut draws = Vec::new();
    for seed in 0..2000 {
        let sensor = Accelerometer::new(&config, 20_000.0, seed).unwrap();
        draws.extend(sensor.constant_bias_mps2());
    }
    let n = draws.len() as f64;
    let mean = draws.iter().sum::<f64>() / n;
    let std = (draws.iter().map(|b| (b - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    // Standard errors: sigma/sqrt(n) for the mean, sigma/sqrt(2n) for the std.
    assert!(mean.abs() < 5.0 * sigma / n.sqrt(), "mean {mean}");
    assert!(
        (std / sigma - 1.0).abs() < 5.0 / (2.0 * n).sqrt(),
        "std {std}"
    );
    // The drawn bias is what the output carries, constant over the run.
    let mut sensor = Accelerometer::new(&config, 20_000.0, 99).unwrap();
    let bias = sensor.constant_bias_mps2();
    let out = run(&mut sensor, &vec![[0.0; 3]; 5000]);
    assert!(out.iter().all(|s| s.accel_mps2 == bias));
}

#[test]
fn gauss_markov_bias_has_stationary_sigma_and_lag_one_autocorrelation_phi() {
    let sigma = 0.01;
    let output_rate_hz = 20_000.0;
    let tau_s = 10.0 / output_rate_hz;
    let config = AccelerometerConfig {
        dynamic_bias_sigma_mps2: sigma,
        dynamic_bias_tau_s: tau_s,
        ..AccelerometerConfig::from_preset(SensorPreset::Ideal)
    };
    // Ratio 1 (internal = output rate) keeps the run short; the filter sees only zeros.
    let mut sensor = Accelerometer::new(&config, output_rate_hz, 3).unwrap();
    let n = 400_000;
    let out = run(&mut sensor, &vec![[0.0; 3]; n]);
    assert_eq!(out.len(), n);
    let phi = (-1.0 / (output_rate_hz * tau_s)).exp();
    let (mean, var) = axis_moments(&out);
    let mut lag1 = 0.0;
    for a in 0..3 {
        let cov: f64 = out
            .windows(2)
            .map(|w| (w[0].accel_mps2[a] - mean[a]) * (w[1].accel_mps2[a] - mean[a]))
            .sum::<f64>()
            / (n - 1) as f64;
        lag1 += cov / var[a] / 3.0;
    }
    let pooled_var = var.iter().sum::<f64>() / 3.0;
    let pooled_n = 3.0 * n as f64;
    // AR(1) estimators: var(sample variance) = (2 sigma^4 / N)(1 + phi^2)/(1 - phi^2);
    // var(lag-1 estimate) = (1 - phi^2)/N (Bartlett).
    let var_tolerance = 5.0 * (2.0 / pooled_n * (1.0 + phi * phi) / (1.0 - phi * phi)).sqrt();
    let lag_tolerance = 5.0 * ((1.0 - phi * phi) / pooled_n).sqrt();
    assert!(
        (pooled_var / (sigma * sigma) - 1.0).abs() < var_tolerance,
        "variance {pooled_var:e}, tolerance {var_tolerance:e}"
    );
    assert!(
        (lag1 - phi).abs() < lag_tolerance,
        "lag-1 {lag1} vs phi {phi} (tolerance {lag_tolerance:e})"
    );
}

/// A deterministic broadband test input (sum of incommensurate sines), m/s^2; x peaks above
/// 2 g.
fn test_input(n: usize, rate_hz: f64) -> Vec<[f64; 3]> {
    (0..n)
        .map(|i| {
            let t = i as f64 / rate_hz;
            let w = 2.0 * std::f64::consts::PI;
            [
                25.0 * (w * 1000.0 * t).sin() + 0.7 * (w * 3130.0 * t).sin(),
                2.0 * (w * 517.0 * t).cos(),
                0.4 * (w * 7777.0 * t).sin(),
            ]
        })
        .collect()
}

fn bits(samples: &[SensorSample]) -> Vec<(u64, u64, [u64; 3])> {
    samples
        .iter()
        .map(|s| (s.index, s.time_s.to_bits(), s.accel_mps2.map(f64::to_bits)))
        .collect()
}

#[test]
fn same_seed_gives_identical_bytes_and_another_seed_differs() {
    let config = AccelerometerConfig::default();
    let input = test_input(64_000, 320_000.0);
    let a = run(
        &mut Accelerometer::new(&config, 320_000.0, 42).unwrap(),
        &input,
    );
    let b = run(
        &mut Accelerometer::new(&config, 320_000.0, 42).unwrap(),
        &input,
    );
    let c = run(
        &mut Accelerometer::new(&config, 320_000.0, 43).unwrap(),
        &input,
    );
    assert!(!a.is_empty());
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(bits(&a), bits(&c));
}

#[test]
fn sensors_of_one_run_have_independent_noise_streams() {
    let config = white_noise_only(SensorPreset::Iis3dwb);
    let zeros = vec![[0.0; 3]; 320_000];
    let alone = run(
        &mut Accelerometer::new(&config, 320_000.0, 5).unwrap(),
        &zeros,
    );
    // A second sensor created first and fed in between must not disturb sensor 0.
    let mut second = Accelerometer::new_for_sensor(&config, 320_000.0, 5, 1).unwrap();
    let mut first = Accelerometer::new_for_sensor(&config, 320_000.0, 5, 0).unwrap();
    let mut other = Vec::new();
    let mut together = Vec::new();
    for chunk in zeros.chunks(1000) {
        second.push(chunk, &mut other);
        first.push(chunk, &mut together);
    }
    assert_eq!(bits(&alone), bits(&together));
    // The two sensors' noise is uncorrelated: |r| < 5/sqrt(N).
    let n = other.len();
    let r: f64 = (0..n)
        .map(|i| other[i].accel_mps2[0] * together[i].accel_mps2[0])
        .sum::<f64>()
        / (0..n)
            .map(|i| other[i].accel_mps2[0].powi(2))
            .sum::<f64>()
            .sqrt()
        / (0..n)
            .map(|i| together[i].accel_mps2[0].powi(2))
            .sum::<f64>()
            .sqrt();
    assert!(r.abs() < 5.0 / (n as f64).sqrt(), "correlation {r}");
}

#[test]
fn chunk_sizes_do_not_change_the_output() {
    // Non-integer (IIS3DWB: 320 kHz -> 26.667 kHz) and integer (ADXL1002: 320 -> 20 kHz).
    for preset in [SensorPreset::Iis3dwb, SensorPreset::Adxl1002] {
        let config = AccelerometerConfig {
            full_scale_g: Some(if preset == SensorPreset::Iis3dwb {
                2.0
            } else {
                50.0
            }),
            ..AccelerometerConfig::from_preset(preset)
        };
        let input = test_input(100_003, 320_000.0);
        let mut whole = Accelerometer::new(&config, 320_000.0, 11).unwrap();
        let expected = run(&mut whole, &input);
        let mut chunked = Accelerometer::new(&config, 320_000.0, 11).unwrap();
        let mut got = Vec::new();
        let mut start = 0;
        let mut size = 1;
        while start < input.len() {
            let end = (start + size).min(input.len());
            chunked.push(&input[start..end], &mut got);
            start = end;
            size = (size * 7 + 3) % 1013; // sizes 1, 10, 73, 514, ... and 0 (empty chunks)
        }
        assert_eq!(bits(&expected), bits(&got), "{preset}");
        assert_eq!(whole.saturation_counts(), chunked.saturation_counts());
        if preset == SensorPreset::Iis3dwb {
            assert!(whole.saturation_counts()[0] > 0, "test should saturate x");
        }
    }
}
