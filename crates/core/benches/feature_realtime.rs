//! The feature extractor's real-time factor per channel (issue 10 target: >= 2000x) at the
//! default window the engine builds (`FeatureConfig` defaults: 20 kHz, 32 revolutions of the
//! tracked gear at 40 Hz = 16000 samples), pushed in 2000-sample chunks as the engine's blocks
//! come. Seven passes over 199 windows (after one warm-up window each); prints the best and the
//! median pass. A plain timing (absolute times on a shared machine are noisy: compare runs
//! made one after the other). `cargo bench -p gearbox_sim_core --bench feature_realtime`.
use std::f64::consts::TAU;
use std::time::Instant;

use gearbox_sim_core::signal::{FeatureConfig, FeatureExtractor};

fn main() {
    let config = FeatureConfig::default();
    let len = config.window_len();
    let fs = config.sample_rate_hz;
    let shaft_hz = config.nominal_tracked_shaft_frequency_hz;
    let windows = 200;
    let total = len * windows;
    let angles: Vec<f64> = (0..total).map(|n| TAU * shaft_hz * n as f64 / fs).collect();
    let samples: Vec<f64> = angles
        .iter()
        .enumerate()
        .map(|(n, &theta)| {
            (25.0 * theta).cos()
                + 0.4 * (50.0 * theta + 0.3).cos()
                + 0.1 * (24.0 * theta).cos()
                + (-((theta - 1.0).rem_euclid(TAU) / 0.02).powi(2)).exp()
                + 1e-3 * ((n * 7919) % 1000) as f64
        })
        .collect();
    let mut passes = Vec::new();
    let mut check = 0.0;
    for _ in 0..7 {
        let mut extractor = FeatureExtractor::new(config.clone(), 0.0).unwrap();
        // Warm-up window (plans made, buffers sized), not timed.
        extractor.push(&samples[..len], &angles[..len]).unwrap();
        let start = Instant::now();
        let mut count = 0;
        check = 0.0;
        for (s, a) in samples[len..].chunks(2000).zip(angles[len..].chunks(2000)) {
            extractor
                .push_with(s, a, |f| {
                    count += 1;
                    check += f.fm4 + f.na4 + f.envelope_tracked_shaft_amplitude + f.kurtosis;
                })
                .unwrap();
        }
        assert_eq!(count, windows - 1);
        passes.push(start.elapsed().as_secs_f64() / count as f64);
    }
    passes.sort_by(f64::total_cmp);
    let window_s = len as f64 / fs;
    println!(
        "window {len} samples ({window_s} s); 7 passes of {} windows: per window best {:.3} ms, median {:.3} ms; real-time factor per channel best {:.0}x, median {:.0}x (check {check:.12e})",
        windows - 1,
        1e3 * passes[0],
        1e3 * passes[3],
        window_s / passes[0],
        window_s / passes[3],
    );
}
