//! Clipping in the dataset tables: each features row counts the samples of its window that
//! clamped at full scale, per axis; every row carries the run's counts per sensor and axis and
//! the sensors' locations, so a user can filter the windows and runs that clipped.
//!
//! Oracle (independent of the sensor's own counter): a clamped sample is written at a rail of
//! the ADC, `-FS` or `FS - LSB` (ST IIS3DWB datasheet: 16-bit two's complement codes over
//! +-FS; `docs/design/signal.md`), so the raw window's samples at a rail bound its count from
//! above, and with white noise of sigma 8 g the chance that an unclamped sample rounds onto a
//! rail (within 1.5 LSB = 0.7 mg of FS) is about 1e-5 per sample.

use std::collections::BTreeSet;

use gearbox_sim_core::physics::GearSide;
use gearbox_sim_core::sensor::STANDARD_GRAVITY_MPS2;
use gearbox_sim_dataset::writer::{features_parquet, labels_parquet};
use gearbox_sim_dataset::{DatasetSpec, RunOutput, plan_runs, run_config, simulate_run};
use parquet::file::reader::{FileReader, SerializedFileReader};

/// Run 0: the IIS3DWB at +-16 g with 1 m/s^2/sqrt(Hz) of white noise (sigma = 79 m/s^2 = 8 g:
/// about 5 % of the samples of every axis beyond 16 g, whatever the vibration adds); run 1:
/// the ideal sensor, which has no range.
const SPEC: &str = "
name: clipping
seed: 3
duration_s: 0.45
parameters:
  features.window_revolutions: 4
  simulation.settling_time_s: 0.05
  sensor.driver.noise_density_mps2_per_sqrt_hz: 1.0
groups:
  - label: noisy
    grid:
      sensor: [iis3dwb, ideal]
";

fn runs() -> Vec<RunOutput> {
    let spec = DatasetSpec::parse(SPEC).unwrap();
    plan_runs(&spec)
        .iter()
        .map(|plan| {
            let config = run_config(&spec, plan).unwrap();
            simulate_run(&config, plan, spec.duration_s, true, None).unwrap()
        })
        .collect()
}

fn column_names(parquet: &[u8]) -> BTreeSet<String> {
    let path = std::env::temp_dir().join(format!(
        "gearbox_sim_clipping_{}_{}.parquet",
        std::process::id(),
        parquet.len()
    ));
    std::fs::write(&path, parquet).unwrap();
    let reader = SerializedFileReader::new(std::fs::File::open(&path).unwrap()).unwrap();
    let names = reader
        .metadata()
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    std::fs::remove_file(&path).unwrap();
    names
}

#[test]
fn windows_and_runs_count_their_clamped_samples_per_axis() {
    let runs = runs();
    let noisy = &runs[0];
    assert_eq!(noisy.labels.driver_sensor, "iis3dwb");
    assert_eq!(noisy.labels.driver_location, "driver_bearing");
    assert_eq!(noisy.labels.driven_location, "none");
    let fs = 16.0 * STANDARD_GRAVITY_MPS2;
    let lsb = 2.0 * fs / 65_536.0;
    let rails = [(-fs) as f32, (fs - lsb) as f32];
    let mut windows_total = [0u64; 3];
    assert!(!noisy.features.is_empty());
    for (row, raw) in noisy.features.iter().zip(&noisy.raw) {
        assert_eq!((row.side, row.window_index), (raw.side, raw.window_index));
        for (axis, total) in windows_total.iter_mut().enumerate() {
            let at_rails = raw.accel_mps2[axis]
                .iter()
                .filter(|v| rails.contains(v))
                .count() as u64;
            let counted = row.saturated_samples[axis];
            assert!(
                counted <= at_rails && at_rails <= counted + 1 + counted / 1000,
                "window {} axis {axis}: {counted} counted, {at_rails} at the rails",
                row.window_index
            );
            // About 5 % of a window's samples clip on every axis.
            assert!(
                counted * 50 > u64::from(row.features.sample_count),
                "{counted}"
            );
            *total += counted;
        }
    }
    // The run's counts cover every sample, the windows only the whole windows.
    let run_counts = noisy.labels.saturated_samples[GearSide::Driver.index()];
    for (window, run) in windows_total.iter().zip(&run_counts) {
        assert!(window <= run);
    }
    let window_samples: u64 = noisy
        .features
        .iter()
        .map(|r| u64::from(r.features.sample_count))
        .sum();
    assert!(noisy.labels.sensor_samples[0] >= window_samples);
    assert_eq!(noisy.labels.sensor_samples[1], 0);
    assert_eq!(noisy.labels.saturated_samples[1], [0; 3]);

    let ideal = &runs[1];
    assert_eq!(ideal.labels.driver_sensor, "ideal");
    assert_eq!(ideal.labels.saturated_samples, [[0; 3]; 2]);
    assert!(ideal.features.iter().all(|r| r.saturated_samples == [0; 3]));
}

#[test]
fn the_tables_carry_the_clipping_and_location_columns() {
    let runs = runs();
    let features = column_names(&features_parquet(&runs[0]).unwrap());
    let labels = column_names(&labels_parquet(&runs[0]).unwrap());
    for side in ["driver", "driven"] {
        for name in [
            format!("{side}_location"),
            format!("{side}_sensor_samples"),
            format!("{side}_saturated_samples_x"),
            format!("{side}_saturated_samples_y"),
            format!("{side}_saturated_samples_z"),
        ] {
            assert!(labels.contains(&name), "labels: {name}");
            assert!(features.contains(&name), "features: {name}");
        }
    }
    for axis in ["x", "y", "z"] {
        assert!(features.contains(&format!("saturated_samples_{axis}")));
    }
}
