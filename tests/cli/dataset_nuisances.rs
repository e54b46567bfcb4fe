//! A dataset with nuisances, end to end (docs/design/nuisances.md): the runs of one grid point
//! differ in their nuisance draws (seeds derived from the run seeds) and in their features, the
//! labels record the draws, a rerun with the same spec gives the same bytes, and a bad value's
//! error names the parameter (dataset spec and `--set`).

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;
use std::process::Command;

use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::Field;

const BIN: &str = env!("CARGO_BIN_EXE_gearbox_sim");

/// Two runs of the same operating point with every nuisance on (short: the debug build runs
/// the general RK4 while the speed fluctuates).
const SPEC: &str = "
name: nuisances
seed: 8
duration_s: 0.1
raw_windows: false
parameters:
  features.window_revolutions: 2
  simulation.settling_time_s: 0.02
  nuisance.speed_drift.rms_fraction: 0.005
  nuisance.speed_jitter.rms_fraction: 0.002
  nuisance.load_noise.rms_fraction: 0.03
  nuisance.load_ripple.orders: [1.0, 2.0]
  nuisance.load_ripple.amplitudes_fraction: [0.02, 0.01]
  nuisance.sensor.driver.gain_sigma: 0.03
  nuisance.sensor.driver.misalignment_sigma_rad: 0.02
groups:
  - label: cracked
    repeats: 2
    grid:
      crack_depth_m: [0.0012]
";

fn dataset(spec: &Path, out: &Path) -> std::process::Output {
    Command::new(BIN)
        .args(["dataset", "--jobs", "2", "--spec"])
        .arg(spec)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// Every regular file under `root` (relative path -> bytes).
fn tree(root: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for entry in fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                let rel = path.strip_prefix(root).unwrap().to_string_lossy();
                out.insert(rel.into_owned(), fs::read(&path).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(root, root, &mut out);
    out
}

/// The first row of every Parquet file of `table` under `root`, by run: column -> field.
fn first_rows(root: &Path, table: &str) -> Vec<BTreeMap<String, Field>> {
    let mut files: Vec<_> = fs::read_dir(root.join(table))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "parquet"))
        .collect();
    files.sort();
    files
        .iter()
        .map(|path| {
            let reader = SerializedFileReader::new(fs::File::open(path).unwrap()).unwrap();
            let row = reader.get_row_iter(None).unwrap().next().unwrap().unwrap();
            row.get_column_iter()
                .map(|(name, field)| (name.clone(), field.clone()))
                .collect()
        })
        .collect()
}

fn double(row: &BTreeMap<String, Field>, name: &str) -> f64 {
    match row.get(name) {
        Some(Field::Double(v)) => *v,
        other => panic!("{name}: {other:?}"),
    }
}

#[test]
fn runs_differ_by_their_draws_and_reruns_are_identical() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = tmp.path().join("spec.yaml");
    fs::write(&spec, SPEC).unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    for out in [&a, &b] {
        let output = dataset(&spec, out);
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
    }
    let (ta, tb) = (tree(&a), tree(&b));
    assert_eq!(ta.keys().collect::<Vec<_>>(), tb.keys().collect::<Vec<_>>());
    for (name, bytes) in &ta {
        assert!(bytes == &tb[name], "{name} differs between reruns");
    }
    let labels = first_rows(&a, "labels");
    assert_eq!(labels.len(), 2);
    let (r0, r1) = (&labels[0], &labels[1]);
    assert_ne!(r0["nuisance_seed"], r1["nuisance_seed"]);
    for name in [
        "nuisance_speed_mean_offset_rpm",
        "sensor_gain_driver",
        "sensor_misalignment_driver_x_rad",
    ] {
        assert_ne!(double(r0, name), double(r1, name), "{name}");
    }
    for row in &labels {
        // 2000 rpm x 0.002 jitter RMS: a 0.1 s draw of a 20 Hz band is near its RMS.
        let jitter = double(row, "nuisance_speed_jitter_rms_rpm");
        assert!(jitter > 1.0 && jitter < 8.0, "jitter {jitter} rpm");
        assert!(double(row, "nuisance_load_noise_rms_nm") > 0.0);
        // (0.02 + 0.01) x 60 N m.
        let ripple = double(row, "nuisance_load_ripple_amplitude_nm");
        assert!((ripple - 1.8).abs() < 1e-12, "ripple {ripple}");
        // The driven sensor is not spread: nominal.
        assert_eq!(double(row, "sensor_gain_driven"), 1.0);
    }
    let features = first_rows(&a, "features");
    assert_ne!(
        double(&features[0], "rms_mps2"),
        double(&features[1], "rms_mps2")
    );
    assert_eq!(
        features[0]["sensor_gain_driver"],
        labels[0]["sensor_gain_driver"]
    );
}

#[test]
fn a_bad_nuisance_value_is_named() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = tmp.path().join("spec.yaml");
    fs::write(
        &spec,
        SPEC.replace(
            "nuisance.load_noise.rms_fraction: 0.03",
            "nuisance.load_noise.rms_fraction: 0.2",
        ),
    )
    .unwrap();
    let output = dataset(&spec, &tmp.path().join("out"));
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("nuisance.load_noise.rms_fraction"),
        "{stderr}"
    );
    assert!(!tmp.path().join("out").join("labels").exists());
    let output = Command::new(BIN)
        .args([
            "simulate",
            "--duration-s",
            "0.01",
            "--set",
            "nuisance.speed_drift.bandwidth_hz=-1",
        ])
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("nuisance.speed_drift.bandwidth_hz"),
        "{stderr}"
    );
}
