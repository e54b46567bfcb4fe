//! The FFT path against a chain of oracles (RustFFT's tests/accuracy.rs pattern): known
//! spectra check a naive O(N^2) DFT, the naive DFT checks the FFT path, fixed RNG seed.

use std::f64::consts::TAU;

use gearbox_sim_core::signal::{
    FeatureConfig, FeatureContext, LineSpectrum, RunNormalization, SpectralLines, SpectralWindow,
    SpectrumAnalyzer, compute_features,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rustfft::num_complex::Complex64;

fn naive_dft(x: &[Complex64]) -> Vec<Complex64> {
    let len = x.len();
    (0..len)
        .map(|k| {
            x.iter()
                .enumerate()
                .map(|(n, &v)| {
                    // Reduce k n mod N first so the phase stays accurate for large N.
                    let phase = -TAU * ((k * n) % len) as f64 / len as f64;
                    v * Complex64::from_polar(1.0, phase)
                })
                .sum()
        })
        .collect()
}

fn real_to_complex(x: &[f64]) -> Vec<Complex64> {
    x.iter().map(|&v| Complex64::new(v, 0.0)).collect()
}

fn random_signal(seed: u64, len: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..len).map(|_| rng.random::<f64>() * 2.0 - 1.0).collect()
}

// Oracle 1: a cosine A cos(2 pi k0 n / N + phi) has X_k0 = N A/2 e^{i phi} and zero elsewhere
// (except the mirror bin) (Oppenheim & Schafer, Discrete-Time Signal Processing, Sec. 8.1).
#[test]
fn naive_dft_of_a_cosine() {
    let (len, k0, amplitude, phase) = (60, 7, 1.7, 0.4);
    let x: Vec<f64> = (0..len)
        .map(|n| amplitude * (TAU * (k0 * n) as f64 / len as f64 + phase).cos())
        .collect();
    let spectrum = naive_dft(&real_to_complex(&x));
    for (k, value) in spectrum.iter().enumerate() {
        let expected = if k == k0 {
            Complex64::from_polar(len as f64 * amplitude / 2.0, phase)
        } else if k == len - k0 {
            Complex64::from_polar(len as f64 * amplitude / 2.0, -phase)
        } else {
            Complex64::default()
        };
        assert!((value - expected).norm() < 1e-10, "bin {k}: {value}");
    }
}

// Oracle 2: the FFT path equals the naive DFT, for a power of two and a composite length.
#[test]
fn fft_path_matches_naive_dft() {
    let mut analyzer = SpectrumAnalyzer::new();
    for (seed, len) in [(1, 1024), (2, 1000), (3, 997)] {
        let x = random_signal(seed, len);
        let fast = analyzer.complex_spectrum(&x, SpectralWindow::Rectangular);
        let slow = naive_dft(&real_to_complex(&x));
        let scale = (len as f64).sqrt();
        for (k, (a, b)) in fast.iter().zip(&slow).enumerate() {
            assert!(
                (a - b).norm() < 1e-10 * scale,
                "len {len} bin {k}: {a} vs {b}"
            );
        }
        // Amplitude convention 2|X_k|/N, DC and Nyquist not doubled.
        let amplitudes = analyzer
            .amplitude_spectrum(&x, 1.0, SpectralWindow::Rectangular)
            .unwrap()
            .amplitudes;
        assert_eq!(amplitudes.len(), len / 2 + 1);
        for (k, &a) in amplitudes.iter().enumerate() {
            let twin = k != 0 && 2 * k != len;
            let expected = if twin { 2.0 } else { 1.0 } * slow[k].norm() / len as f64;
            assert!((a - expected).abs() < 1e-12, "len {len} bin {k}");
        }
    }
}

// Hann window: X_k = sum w_n x_n e^{...}; the naive DFT of the windowed record checks it.
#[test]
fn hann_spectrum_matches_naive_dft() {
    let len = 512;
    let x = random_signal(4, len);
    let windowed: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(n, &v)| v * SpectralWindow::Hann.coefficient(n, len))
        .collect();
    let mut analyzer = SpectrumAnalyzer::new();
    let fast = analyzer.complex_spectrum(&x, SpectralWindow::Hann);
    let slow = naive_dft(&real_to_complex(&windowed));
    for (a, b) in fast.iter().zip(&slow) {
        assert!((a - b).norm() < 1e-10);
    }
}

// An amplitude-modulated carrier (1 + m cos 2 pi fm t) A cos 2 pi fc t has lines A at fc and
// exactly m A / 2 at fc +- fm (product-to-sum identity). Seed-pair numbers: fc = 1000 Hz mesh,
// fm = 40 Hz shaft, 20 kHz, 0.8 s => 1.25 Hz bins, all lines on bins.
#[test]
fn am_carrier_sidebands_are_m_a_over_2() {
    let (fs, len, fc, fm, amplitude, depth) = (20_000.0, 16_000, 1000.0, 40.0, 2.0, 0.3);
    let x: Vec<f64> = (0..len)
        .map(|n| {
            let t = n as f64 / fs;
            (1.0 + depth * (TAU * fm * t).cos()) * amplitude * (TAU * fc * t).cos()
        })
        .collect();
    let mut analyzer = SpectrumAnalyzer::new();
    for window in [SpectralWindow::Rectangular, SpectralWindow::Hann] {
        let spectrum = analyzer.amplitude_spectrum(&x, fs, window).unwrap();
        assert_eq!(spectrum.bin_width_hz, 1.25);
        let carrier = spectrum.mesh_harmonic_amplitudes(fc, 2).unwrap();
        assert!((carrier[0] - amplitude).abs() < 1e-12);
        assert!(carrier[1].abs() < 1e-12);
        let sidebands = spectrum.sideband_amplitudes(fc, fm, 1, 2).unwrap();
        let side = depth * amplitude / 2.0;
        // Layout k = -2, -1, 1, 2.
        for (got, expected) in sidebands.iter().zip([0.0, side, side, 0.0]) {
            assert!((got - expected).abs() < 1e-12, "{sidebands:?}");
        }
        // SER = (m A/2 + m A/2) / A = m.
        let ser = spectrum.sideband_energy_ratio(fc, fm, 1, 3).unwrap();
        assert!((ser - depth).abs() < 1e-12);
    }
}

// Hilbert envelope of the same AM carrier is A (1 + m cos 2 pi fm t) (Bedrosian's theorem:
// the modulation band lies below the carrier), so the envelope spectrum shows m A at fm.
#[test]
fn envelope_of_am_carrier() {
    let (fs, len, fc, fm, amplitude, depth) = (20_000.0, 16_000, 1000.0, 40.0, 2.0, 0.3);
    let modulation = |t: f64| amplitude * (1.0 + depth * (TAU * fm * t).cos());
    let x: Vec<f64> = (0..len)
        .map(|n| {
            let t = n as f64 / fs;
            modulation(t) * (TAU * fc * t).cos()
        })
        .collect();
    let mut analyzer = SpectrumAnalyzer::new();
    let mut envelope = Vec::new();
    analyzer.envelope(&x, &mut envelope);
    for (n, &e) in envelope.iter().enumerate() {
        assert!((e - modulation(n as f64 / fs)).abs() < 1e-9, "sample {n}");
    }
    let spectrum = analyzer
        .envelope_spectrum(&x, fs, SpectralWindow::Rectangular)
        .unwrap();
    assert!((spectrum.amplitude_at(fm).unwrap() - depth * amplitude).abs() < 1e-9);
    assert!((spectrum.amplitudes[0] - amplitude).abs() < 1e-9);
}

// The FFT analytic signal equals the naive-DFT one (same mask, naive transforms).
#[test]
fn envelope_matches_naive_analytic_signal() {
    let len = 300;
    let x = random_signal(5, len);
    let centre = x.iter().sum::<f64>() / len as f64;
    let centred: Vec<f64> = x.iter().map(|v| v - centre).collect();
    let mut spectrum = naive_dft(&real_to_complex(&centred));
    for (k, value) in spectrum.iter_mut().enumerate().skip(1) {
        if 2 * k < len {
            *value *= 2.0;
        } else if 2 * k > len {
            *value = Complex64::default();
        }
    }
    // Inverse DFT via conj(DFT(conj(.))) / N.
    let conjugated: Vec<Complex64> = spectrum.iter().map(|z| z.conj()).collect();
    let analytic: Vec<Complex64> = naive_dft(&conjugated)
        .iter()
        .map(|z| z.conj() / len as f64)
        .collect();
    let mut envelope = Vec::new();
    SpectrumAnalyzer::new().envelope(&x, &mut envelope);
    for (n, (e, z)) in envelope.iter().zip(&analytic).enumerate() {
        assert!((e - z.norm()).abs() < 1e-12, "sample {n}");
        // The real part of the analytic signal is the centred record itself.
        assert!((z.re - centred[n]).abs() < 1e-12);
    }
}

// The line path (one real FFT, amplitudes formed where read) gives every bin's amplitude of the
// whole-spectrum path (complex FFT, checked against the naive DFT above) to rounding, for even,
// odd and power-of-two lengths and both windows.
#[test]
fn line_spectrum_matches_the_whole_spectrum() {
    let mut analyzer = SpectrumAnalyzer::new();
    let mut lines = LineSpectrum::default();
    for (seed, len) in [(1, 16_000), (2, 1001), (3, 1024), (4, 2)] {
        let x: Vec<f64> = random_signal(seed, len).iter().map(|v| v + 9.81).collect();
        for window in [SpectralWindow::Rectangular, SpectralWindow::Hann] {
            let whole = analyzer.amplitude_spectrum(&x, 20_000.0, window).unwrap();
            analyzer
                .line_spectrum(&x, 20_000.0, window, &mut lines)
                .unwrap();
            assert_eq!(lines.bins.len(), whole.amplitudes.len());
            assert_eq!(SpectralLines::nyquist_hz(&lines), whole.nyquist_hz());
            let scale = whole.amplitudes.iter().copied().fold(0.0, f64::max);
            for (k, &a) in whole.amplitudes.iter().enumerate() {
                let b = lines.bin_amplitude(k);
                assert!(
                    (a - b).abs() <= 1e-12 * scale,
                    "{len} {window:?} bin {k}: {a} {b}"
                );
            }
            let f = whole.frequency_hz(whole.amplitudes.len() - 1);
            assert_eq!(lines.amplitude_at(f).unwrap(), lines.bin_amplitude(len / 2));
            assert!(lines.amplitude_at(f + whole.bin_width_hz).is_err());
            assert!(lines.amplitude_at(-whole.bin_width_hz).is_err());
        }
    }
    assert!(
        analyzer
            .line_spectrum(&[1.0], 1.0, SpectralWindow::Rectangular, &mut lines)
            .is_err()
    );
}

// The envelope line (Hilbert transform from an inverse real FFT, one bin by direct DFT) equals
// the envelope spectrum's line, to rounding: on the AM carrier (Bedrosian: m A at fm) and on
// random records with an offset, at several lines, both windows, with and without reusing the
// record's own rectangular spectrum, even and odd lengths.
#[test]
fn envelope_line_matches_the_envelope_spectrum() {
    let (fs, fc, fm, amplitude, depth) = (20_000.0, 1000.0, 40.0, 2.0, 0.3);
    let carrier: Vec<f64> = (0..16_000)
        .map(|n| {
            let t = n as f64 / fs;
            amplitude * (1.0 + depth * (TAU * fm * t).cos()) * (TAU * fc * t).cos()
        })
        .collect();
    let mut analyzer = SpectrumAnalyzer::new();
    let line = analyzer
        .envelope_line(&carrier, fs, SpectralWindow::Rectangular, fm, None)
        .unwrap();
    assert!((line - depth * amplitude).abs() < 1e-9, "{line}");
    let records = [
        carrier,
        random_signal(7, 16_000).iter().map(|v| v + 3.0).collect(),
        random_signal(8, 999),
        random_signal(9, 1000),
    ];
    let mut lines = LineSpectrum::default();
    for x in &records {
        for window in [SpectralWindow::Rectangular, SpectralWindow::Hann] {
            let whole = analyzer.envelope_spectrum(x, fs, window).unwrap();
            // Rounding is relative to the envelope's size: its mean, the DC line.
            let scale = whole.amplitudes[0];
            analyzer
                .line_spectrum(x, fs, SpectralWindow::Rectangular, &mut lines)
                .unwrap();
            let last_hz = whole.frequency_hz(whole.amplitudes.len() - 1);
            for f in [fm, 20.0, 1000.0, 1234.5, last_hz] {
                let expected = whole.amplitude_at(f).unwrap();
                for reuse in [None, Some(&lines)] {
                    let got = analyzer.envelope_line(x, fs, window, f, reuse).unwrap();
                    assert!(
                        (got - expected).abs() <= 1e-10 * scale,
                        "{} {window:?} {f} Hz: {got} vs {expected}",
                        x.len()
                    );
                }
            }
            assert!(
                analyzer
                    .envelope_line(x, fs, window, last_hz + whole.bin_width_hz, None)
                    .is_err()
            );
        }
    }
}

// The features read from the line path equal those read from the whole spectra of the window
// and of its envelope, to rounding (the extractor's fast path against the reference path).
#[test]
fn feature_lines_match_the_whole_spectrum_path() {
    let config = FeatureConfig::default();
    let (fs, shaft_hz) = (
        config.sample_rate_hz,
        config.nominal_tracked_shaft_frequency_hz,
    );
    let len = config.window_len();
    let angles: Vec<f64> = (0..len).map(|n| TAU * shaft_hz * n as f64 / fs).collect();
    let noise = random_signal(11, len);
    let x: Vec<f64> = angles
        .iter()
        .zip(&noise)
        .map(|(&theta, v)| {
            9.81 + (25.0 * theta).cos()
                + 0.4 * (50.0 * theta + 0.3).cos()
                + 0.05 * (26.0 * theta).cos()
                + (-((theta - 1.0).rem_euclid(TAU) / 0.02).powi(2)).exp()
                + 0.1 * v
        })
        .collect();
    let mut context = FeatureContext::new(config.clone()).unwrap();
    let features = compute_features(
        &x,
        &angles,
        0.0,
        &mut context,
        &mut RunNormalization::default(),
    )
    .unwrap();
    let mut analyzer = SpectrumAnalyzer::new();
    let spectrum = analyzer
        .amplitude_spectrum(&x, fs, config.spectral_window)
        .unwrap();
    let envelope = analyzer
        .envelope_spectrum(&x, fs, config.spectral_window)
        .unwrap();
    let (mesh_hz, tracked_hz, other_hz) = (
        features.mesh_frequency_hz,
        features.tracked_shaft_frequency_hz,
        features.other_shaft_frequency_hz,
    );
    let close = |a: &[f64], b: &[f64], what: &str| {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!(
                (x - y).abs() <= 1e-9 * y.abs().max(1e-6),
                "{what}: {x} vs {y}"
            );
        }
    };
    close(
        &features.mesh_harmonic_amplitudes,
        &spectrum.mesh_harmonic_amplitudes(mesh_hz, 3).unwrap(),
        "mesh harmonics",
    );
    close(
        &features.sideband_amplitudes_tracked,
        &spectrum
            .sideband_amplitudes(mesh_hz, tracked_hz, 3, 3)
            .unwrap(),
        "tracked sidebands",
    );
    close(
        &features.sideband_amplitudes_other,
        &spectrum
            .sideband_amplitudes(mesh_hz, other_hz, 3, 3)
            .unwrap(),
        "other sidebands",
    );
    close(
        &[features.sideband_energy_ratio],
        &[spectrum
            .sideband_energy_ratio(mesh_hz, tracked_hz, 1, 3)
            .unwrap()],
        "SER",
    );
    close(
        &[features.envelope_tracked_shaft_amplitude],
        &[envelope.amplitude_at(tracked_hz).unwrap()],
        "envelope line",
    );
    assert!((features.mesh_harmonic_amplitudes[0] - 1.0).abs() < 1e-2);
}
