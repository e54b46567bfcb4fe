//! Anti-alias filtering and resampling of the accelerometer model.
//!
//! Oracles: the bilinear transform with pre-warping maps the analog Butterworth exactly, so the
//! digital magnitude is 1/sqrt(1 + (tan(pi f/fs) / tan(pi fc/fs))^(2N)) (Oppenheim & Schafer,
//! *Discrete-Time Signal Processing*, 3rd ed., eq. 7.15 and 7.26); the analog Butterworth's DC
//! group delay is sum_k sin((2k-1) pi/(2N)) / wc = 1 / (wc sin(pi/(2N))); a sine at f sampled
//! at fs appears at |f - round(f/fs) fs| with unchanged amplitude (sampling theorem); linear
//! interpolation of a sine errs by at most (pi f / fs)^2 / 2 of its amplitude (h^2/8 max|y''|).
//! The mesh-stiffness note is docs/design/signal.md / docs/design/physics.md sec. 4: point-sampling a stepped signal
//! makes its RMS depend on the sample phase; filtering on the fine grid removes that.

use std::f64::consts::PI;

use gearbox_sim_core::sensor::{
    Accelerometer, AccelerometerConfig, AxisFilter, ButterworthLowPass, DecimatingLowPass,
    DecimatingLowPassConfig, SensorPreset, SensorSample,
};
use nalgebra::{Matrix3, Vector3};

const INTERNAL_RATE_HZ: f64 = 320_000.0;

fn run(sensor: &mut Accelerometer, input: &[[f64; 3]]) -> Vec<SensorSample> {
    let mut out = Vec::new();
    sensor.push(input, &mut out);
    out
}

/// The ideal preset (filter and resampling only) at the given rate and bandwidth, with the
/// 4th-order filter of the parts' presets.
fn ideal(output_rate_hz: f64, bandwidth_hz: f64) -> AccelerometerConfig {
    AccelerometerConfig {
        output_rate_hz,
        bandwidth_hz,
        filter_order: 4,
        ..AccelerometerConfig::from_preset(SensorPreset::Ideal)
    }
}

fn sine_input(n: usize, freq_hz: f64) -> Vec<[f64; 3]> {
    (0..n)
        .map(|i| {
            [
                (2.0 * PI * freq_hz * i as f64 / INTERNAL_RATE_HZ).sin(),
                0.0,
                0.0,
            ]
        })
        .collect()
}

/// Least-squares amplitude and phase of `a sin(2 pi f t + phase) + c` through (t, y).
fn fit_sine(points: &[(f64, f64)], freq_hz: f64) -> (f64, f64) {
    let mut normal = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    for &(t, y) in points {
        let w = 2.0 * PI * freq_hz * t;
        let basis = Vector3::new(w.sin(), w.cos(), 1.0);
        normal += basis * basis.transpose();
        rhs += basis * y;
    }
    let c = normal.lu().solve(&rhs).expect("well-posed fit");
    (c[0].hypot(c[1]), c[1].atan2(c[0]))
}

fn steady_x(out: &[SensorSample], skip_s: f64) -> Vec<(f64, f64)> {
    out.iter()
        .filter(|s| s.time_s >= skip_s)
        .map(|s| (s.time_s, s.accel_mps2[0]))
        .collect()
}

#[test]
fn butterworth_magnitude_is_the_prewarped_analog_prototype() {
    let fs = INTERNAL_RATE_HZ;
    let fc = 6300.0;
    for order in 1..=8 {
        let filter = ButterworthLowPass::design(order, fc, fs, "bandwidth_hz").unwrap();
        assert_eq!(filter.sections().len(), order.div_ceil(2));
        for f in [
            0.0, 100.0, 1000.0, 6300.0, 10_000.0, 15_000.0, 40_000.0, 150_000.0,
        ] {
            let ratio = (PI * f / fs).tan() / (PI * fc / fs).tan();
            let expected = 1.0 / (1.0 + ratio.powi(2 * order as i32)).sqrt();
            let got = filter.gain(f);
            assert!(
                (got - expected).abs() < 1e-9,
                "N={order}, f={f}: {got} vs {expected}"
            );
        }
        assert!((filter.gain(fc) - 0.5f64.sqrt()).abs() < 1e-12);
        // DC group delay vs the analog prototype's (bilinear warping at fc/fs = 0.02 is < 1 %).
        let analog = 1.0 / (2.0 * PI * fc * (PI / (2 * order) as f64).sin());
        let digital = filter.group_delay_dc_s();
        assert!(
            (digital / analog - 1.0).abs() < 0.01,
            "N={order}: {digital:e} vs {analog:e}"
        );
    }
}

#[test]
fn a_sine_above_the_output_nyquist_is_attenuated_as_designed() {
    // Integer ratio (320 kHz -> 20 kHz): 15 kHz folds to 5 kHz.
    let config = ideal(20_000.0, 6300.0);
    let mut sensor = Accelerometer::new(&config, INTERNAL_RATE_HZ, 0).unwrap();
    assert!(
        sensor
            .decimator()
            .expect("digital filter")
            .is_integer_ratio()
    );
    let out = run(&mut sensor, &sine_input(64_000, 15_000.0));
    let (amplitude, _) = fit_sine(&steady_x(&out, 0.01), 5000.0);
    let designed = sensor
        .decimator()
        .expect("digital filter")
        .filter()
        .gain(15_000.0);
    assert!(designed < 0.05, "{designed}");
    assert!(
        (amplitude - designed).abs() < 1e-9,
        "{amplitude} vs {designed}"
    );

    // Non-integer ratio (320 kHz -> 26.667 kHz): 20 kHz folds to 6.667 kHz; the linear
    // interpolation adds at most (pi 20k/320k)^2/2 = 1.9 % of the filtered amplitude.
    let config = ideal(26_667.0, 6300.0);
    let mut sensor = Accelerometer::new(&config, INTERNAL_RATE_HZ, 0).unwrap();
    assert!(
        !sensor
            .decimator()
            .expect("digital filter")
            .is_integer_ratio()
    );
    let out = run(&mut sensor, &sine_input(64_000, 20_000.0));
    let (amplitude, _) = fit_sine(&steady_x(&out, 0.01), 26_667.0 - 20_000.0);
    let designed = sensor
        .decimator()
        .expect("digital filter")
        .filter()
        .gain(20_000.0);
    let bound = designed * (PI * 20_000.0 / INTERNAL_RATE_HZ).powi(2) / 2.0;
    assert!(designed < 0.02, "{designed}");
    assert!(
        (amplitude - designed).abs() <= bound,
        "{amplitude} vs {designed}"
    );
}

#[test]
fn a_pass_band_sine_passes_with_unit_gain_after_the_filter_delay() {
    // (ODR, frequency, compare with a pure delay too)
    for (output_rate_hz, freq_hz, check_delay) in [
        (20_000.0, 500.0, true),
        (26_667.0, 500.0, true),
        (26_667.0, 2000.0, false),
    ] {
        let config = ideal(output_rate_hz, 6300.0);
        let mut sensor = Accelerometer::new(&config, INTERNAL_RATE_HZ, 0).unwrap();
        let out = run(&mut sensor, &sine_input(64_000, freq_hz));
        let response = sensor
            .decimator()
            .expect("digital filter")
            .filter()
            .response(freq_hz);
        if check_delay {
            assert!((response.norm() - 1.0).abs() < 1e-6);
        }
        let delay_s = sensor.filter_delay_s();
        // IIS3DWB-like 4th order at 6.3 kHz: about 66 us.
        assert!((delay_s - 66e-6).abs() < 1e-6, "{delay_s:e}");
        let interpolation_bound = (PI * freq_hz / INTERNAL_RATE_HZ).powi(2) / 2.0;
        for (t, y) in steady_x(&out, 0.01) {
            let exact = response.norm() * (2.0 * PI * freq_hz * t + response.arg()).sin();
            assert!(
                (y - exact).abs() <= interpolation_bound + 1e-9,
                "{output_rate_hz} Hz ODR, t={t}: {y} vs {exact}"
            );
            // Well inside the band (f < fc / 10) a pure delay describes it to within the
            // phase non-linearity, which grows as (f / fc)^3 (< 1e-3 at 500 Hz).
            if check_delay {
                let delayed = (2.0 * PI * freq_hz * (t - delay_s)).sin();
                assert!((y - delayed).abs() < 1e-3, "t={t}: {y} vs {delayed}");
            }
        }
    }
}

/// A stepped signal like the mesh-stiffness-driven acceleration: +1 during the first 63 % of
/// each 1 ms mesh period (double contact), -1 otherwise, the steps shifted by `t0_s`.
fn stepped(t_s: f64, t0_s: f64) -> f64 {
    let period_s = 1e-3;
    if ((t_s - t0_s) / period_s).rem_euclid(1.0) < 0.63 {
        1.0
    } else {
        -1.0
    }
}

fn rms_about_mean(values: &[f64]) -> f64 {
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / values.len() as f64).sqrt()
}

fn relative_spread(values: &[f64]) -> f64 {
    let max = values.iter().cloned().fold(f64::MIN, f64::max);
    let min = values.iter().cloned().fold(f64::MAX, f64::min);
    (max - min) / min
}

#[test]
fn rms_of_a_stepped_signal_no_longer_depends_on_the_sample_phase() {
    let output_rate_hz = 20_000.0;
    let config = AccelerometerConfig::from_preset(SensorPreset::Ideal);
    assert_eq!(config.output_rate_hz, output_rate_hz);
    let mut point_rms = Vec::new();
    let mut fine_rms = Vec::new();
    let mut sensor_rms = Vec::new();
    // Step phases across one 50 us output sample period.
    for k in 0..10 {
        let t0_s = k as f64 * 5e-6 + 1.3e-6;
        // 0.2 s, the first 10 ms dropped (filter start-up); 190 whole mesh periods remain.
        let point: Vec<f64> = (200..4000)
            .map(|n| stepped(n as f64 / output_rate_hz, t0_s))
            .collect();
        point_rms.push(rms_about_mean(&point));
        let fine: Vec<[f64; 3]> = (0..64_000)
            .map(|i| [stepped(i as f64 / INTERNAL_RATE_HZ, t0_s), 0.0, 0.0])
            .collect();
        let fine_x: Vec<f64> = fine[3200..].iter().map(|a| a[0]).collect();
        fine_rms.push(rms_about_mean(&fine_x));
        let out = run(
            &mut Accelerometer::new(&config, INTERNAL_RATE_HZ, 0).unwrap(),
            &fine,
        );
        let filtered: Vec<f64> = out[200..].iter().map(|s| s.accel_mps2[0]).collect();
        sensor_rms.push(rms_about_mean(&filtered));
    }
    let point_spread = relative_spread(&point_rms);
    let fine_spread = relative_spread(&fine_rms);
    let sensor_spread = relative_spread(&sensor_rms);
    eprintln!(
        "RMS spread: point {point_spread:e}, fine grid {fine_spread:e}, sensor {sensor_spread:e}"
    );
    // 12 or 13 of the 20 samples per period land in the +1 part: ~3 % RMS swing.
    assert!(point_spread > 0.02, "point-sampled spread {point_spread}");
    // The fine grid (the input) itself places each step to 1/320 of a period; the sensor output
    // adds little to that and removes the output-rate phase dependence.
    assert!(
        sensor_spread < 1.5 * fine_spread && sensor_spread < point_spread / 5.0,
        "sensor spread {sensor_spread}, fine grid {fine_spread}, point {point_spread}"
    );
}

#[test]
fn integer_ratio_outputs_are_the_filtered_fine_samples_exactly() {
    let config = ideal(20_000.0, 6300.0);
    let input: Vec<[f64; 3]> = (0..32_000)
        .map(|i| {
            let t = i as f64 / INTERNAL_RATE_HZ;
            [stepped(t, 2e-5), (2.0 * PI * 3000.0 * t).sin(), 0.1]
        })
        .collect();
    let mut sensor = Accelerometer::new(&config, INTERNAL_RATE_HZ, 0).unwrap();
    let out = run(&mut sensor, &input);
    let mut filter = AxisFilter::new(config.anti_alias_filter(INTERNAL_RATE_HZ).unwrap());
    let filtered: Vec<[f64; 3]> = input.iter().map(|&x| filter.process(x)).collect();
    assert_eq!(out.len(), 2000);
    for (n, s) in out.iter().enumerate() {
        assert_eq!(s.index, n as u64);
        assert_eq!(s.accel_mps2, filtered[16 * n]);
    }
}

#[test]
fn sample_times_come_from_the_index_for_any_ratio() {
    for output_rate_hz in [20_000.0, 26_667.0, 31_999.0] {
        let config = ideal(output_rate_hz, 6300.0);
        let start_time_s = 0.2 + 25e-6;
        let mut sensor = Accelerometer::new(&config, INTERNAL_RATE_HZ, 0)
            .unwrap()
            .with_start_time_s(start_time_s);
        let n_in = 100_001;
        let out = run(&mut sensor, &vec![[0.0; 3]; n_in]);
        // Output n exists once its position n fin/fout <= the last input index.
        let expected_len =
            ((n_in - 1) as f64 * output_rate_hz / INTERNAL_RATE_HZ).floor() as usize + 1;
        assert_eq!(out.len(), expected_len, "{output_rate_hz}");
        for (n, s) in out.iter().enumerate() {
            assert_eq!(s.time_s, start_time_s + n as f64 / output_rate_hz);
        }
    }
}

#[test]
fn decimating_low_pass_helper_goes_from_sensor_rate_to_imu_rate_without_aliasing() {
    let config = DecimatingLowPassConfig::default(); // 20 kHz -> 1 kHz, 400 Hz corner
    let input_rate_hz = config.input_rate_hz;
    for (freq_hz, alias_hz) in [(50.0, 50.0), (1700.0, 300.0)] {
        let mut decimator = DecimatingLowPass::new(&config).unwrap();
        let input: Vec<[f64; 3]> = (0..40_000)
            .map(|i| {
                let v = (2.0 * PI * freq_hz * i as f64 / input_rate_hz).sin();
                [v, -v, 0.0]
            })
            .collect();
        let mut out = Vec::new();
        for chunk in input.chunks(333) {
            decimator.push(chunk, &mut out);
        }
        assert_eq!(out.len(), 2000);
        let (amplitude, _) = fit_sine(&steady_x(&out, 0.1), alias_hz);
        let designed = decimator.filter().gain(freq_hz);
        assert!(
            (amplitude - designed).abs() < 1e-6,
            "{freq_hz} Hz: {amplitude} vs {designed}"
        );
        assert!(out.iter().all(|s| s.accel_mps2[1] == -s.accel_mps2[0]));
    }
    assert!(
        DecimatingLowPass::new(&config)
            .unwrap()
            .filter()
            .gain(1700.0)
            < 4e-3
    );
}
