//! Byte-identity of a fixed set of outputs across restructurings (issue 11: "behaviour does not
//! change"): a stiffness CSV, simulate CSVs (model columns, a sensor, a crack growth with a torque
//! step and a speed ramp), a bag (its MCAP and metadata), a small dataset's manifest (which holds
//! the SHA-256 of every table and bag it wrote) and the CSVs of a small `reproduce`. A change here
//! is a behaviour change: it needs its own issue, and the new hashes are recorded on purpose (run
//! with `GOLDEN_PRINT=1` to print them).
//!
//! History: recorded at 4c7b0d1 before the workspace split (issue 11), which changed none of
//! them. Issue 13 added the `spectrum` topic (the bag and the dataset manifest that hashes the
//! run bags changed); issue 9's I/O side made the simulator status report clipping, the IMU topic
//! 5 kHz through an 8th-order filter and the dataset tables gain clipping and location columns
//! (bag and manifest again). The stiffness and reproduce files at the defaults are still those of
//! 4c7b0d1. Issue 10/9 (branch bench10) changed every simulate CSV on purpose: the columns follow
//! the configuration (point samples under `point` names, band-limited and housing columns when
//! on) and the numbers are zmij's shortest round-trip form (`0.0`, `1e-7`) instead of `{:e}`.
//! The feature extractor's fast path (issue 10) changed the features by rounding (at most
//! 4.5e-12 relative, on small sideband lines; the window statistics by blocked sums, rms 7e-14,
//! kurtosis 3e-13, skewness 2.5e-12 relative), so the dataset tables and their manifest too.
//! Issue 10 put the sensors' anti-alias filters into the model state and turned the housing and
//! the band-limited outputs on by default ([`EXPECTED`] re-recorded: simulate, bag, manifest);
//! [`EXPECTED_SEED_MODEL`] pins the outputs with both off (the seed's model; its sensors sit on
//! the gear bodies and filter in the state too). The paper's figures of `reproduce` run the
//! seed's model whatever the housing settings (issue 9 item 7), so its Figure 7-14 CSVs are
//! those of 4c7b0d1 in both sets; its housing study (`housing_*.csv`, always with the housing)
//! was added then. Issue 15 gave the ground truth its `GearFault[] faults` (the bag's schema
//! text and 4 bytes per message) and the dataset tables their fault columns, then the
//! eccentricity columns and the GearFault kind comment (bag and manifest both times); the
//! simulate, stiffness and reproduce outputs did not change. Issue 10's shared transition
//! matrices (samples at the same position of healthy mesh cycles use one matrix, equal to theirs
//! within 1e-12: crates/core/src/physics/transition.rs) changed every simulated output by
//! rounding, at most 5.9e-13 of a column's largest value (`simulate --duration-s 0.5`, every
//! column against the build before); both sets re-recorded, the stiffness CSV unchanged.
//! Issue 10's off-grid clock (crates/core/src/physics/off_grid.rs) changed the IIS3DWB's
//! outputs on purpose: its ODR is 80/3 kHz (was 26 667 Hz) and its samples are the RK4 states
//! between the model samples instead of a quintic Hermite interpolation on a 40 kHz grid
//! (`simulate_sensor.csv` and the dataset manifest, whose runs draw the iis3dwb, in both sets);
//! every output without an IIS3DWB is unchanged. Issue 10's tables over several revolutions
//! (crates/core/src/physics/transition.rs) put the 2100 rpm that `simulate_inputs.csv` ramps to
//! on the fast path (it ran the general RK4): its last 2000 samples changed by rounding, at most
//! 8.0e-11 of a column's range against the build before (both sets re-recorded); nothing else.

use std::path::Path;
use std::process::Command;

use sha2::{Digest, Sha256};

fn gearbox_sim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gearbox_sim"))
}

fn run(args: &[&str], dir: &Path) -> Vec<u8> {
    let output = gearbox_sim()
        .args(args)
        .current_dir(dir)
        .output()
        .expect("gearbox_sim runs");
    assert!(
        output.status.success(),
        "gearbox_sim {args:?} failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    output.stdout
}

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn file_hash(path: &Path) -> String {
    sha256_hex(&std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
}

const SEED_MODEL_PARAMS: &str = "\
/**:
  ros__parameters:
    housing:
      enabled: false
    band_limit:
      enabled: false
";

const SEED_MODEL_SPEC_PARAMETERS: &str = "  housing.enabled: false\n  band_limit.enabled: false\n";

const DATASET_SPEC_HEAD: &str = "\
name: golden
seed: 11
duration_s: 0.2
raw_windows: true
bags: true
parameters:
  features.window_revolutions: 2
  sensor.driven.enabled: true
";

const DATASET_SPEC_GROUPS: &str = "\
groups:
  - label: healthy
    grid:
      crack_depth_m: [0.0]
      load_torque_nm: [40.0, 80.0]
  - label: cracked
    repeats: 2
    random:
      crack_depth_m: {uniform: [0.0005, 0.002]}
      sensor: {choice: [adxl1002, iis3dwb]}
";

/// (name, SHA-256) of every output, in a fixed order; `seed_model` turns the housing and the
/// band-limited outputs off in every command.
fn outputs(dir: &Path, seed_model: bool) -> Vec<(String, String)> {
    let mut hashes = Vec::new();
    std::fs::write(dir.join("seed_model.yaml"), SEED_MODEL_PARAMS).unwrap();
    let with_params = |args: &[&str]| -> Vec<String> {
        let mut all: Vec<String> = args.iter().map(|a| a.to_string()).collect();
        if seed_model {
            all.insert(1, "--params-file".into());
            all.insert(2, "seed_model.yaml".into());
        }
        all
    };
    let run = |args: &[&str], dir: &Path| -> Vec<u8> {
        let owned = with_params(args);
        let refs: Vec<&str> = owned.iter().map(String::as_str).collect();
        run(&refs, dir)
    };
    let stiffness = run(
        &[
            "stiffness",
            "--crack-depth-m",
            "0.0012",
            "--step-deg",
            "0.5",
        ],
        dir,
    );
    hashes.push(("stiffness.csv".to_string(), sha256_hex(&stiffness)));

    let simulations: [(&str, &[&str]); 3] = [
        (
            "simulate_model.csv",
            &["--duration-s", "0.1", "--crack-depth-m", "0.0012"],
        ),
        (
            "simulate_sensor.csv",
            &[
                "--duration-s",
                "0.1",
                "--crack-depth-m",
                "0.0016",
                "--sensor",
                "iis3dwb",
                "--seed",
                "7",
            ],
        ),
        (
            "simulate_inputs.csv",
            &[
                "--duration-s",
                "0.2",
                "--crack-depth-m",
                "0",
                "--crack-growth-to-m",
                "0.001",
                "--crack-growth-duration-s",
                "0.1",
                "--torque-step-nm",
                "80",
                "--torque-step-at-s",
                "0.05",
                "--speed-ramp-to-rpm",
                "2100",
                "--speed-ramp-s",
                "0.1",
            ],
        ),
    ];
    for (name, flags) in simulations {
        let mut args = vec!["simulate", "--out", name];
        args.extend_from_slice(flags);
        run(&args, dir);
        hashes.push((name.to_string(), file_hash(&dir.join(name))));
    }

    run(
        &[
            "simulate",
            "--duration-s",
            "0.3",
            "--crack-depth-m",
            "0.0012",
            "--bag",
            "bag",
        ],
        dir,
    );
    hashes.push((
        "bag/metadata.yaml".into(),
        file_hash(&dir.join("bag/metadata.yaml")),
    ));
    hashes.push((
        "bag/bag_0.mcap".into(),
        file_hash(&dir.join("bag/bag_0.mcap")),
    ));

    let spec = format!(
        "{DATASET_SPEC_HEAD}{}{DATASET_SPEC_GROUPS}",
        if seed_model {
            SEED_MODEL_SPEC_PARAMETERS
        } else {
            ""
        }
    );
    std::fs::write(dir.join("spec.yaml"), &spec).unwrap();
    self::run(
        &[
            "dataset",
            "--spec",
            "spec.yaml",
            "--out",
            "dataset",
            "--jobs",
            "2",
        ],
        dir,
    );
    // The manifest holds the spec's text: without the two seed-model lines it must be the
    // manifest recorded before (which holds the SHA-256 of every table and bag).
    let manifest = std::fs::read_to_string(dir.join("dataset/manifest.json")).unwrap();
    let manifest = manifest
        .replace(&SEED_MODEL_SPEC_PARAMETERS.replace('\n', "\\n"), "")
        .replace(
            &sha256_hex(spec.as_bytes()),
            &sha256_hex(format!("{DATASET_SPEC_HEAD}{DATASET_SPEC_GROUPS}").as_bytes()),
        );
    hashes.push((
        "dataset/manifest.json".into(),
        sha256_hex(manifest.as_bytes()),
    ));

    run(
        &[
            "reproduce",
            "--out",
            "repro",
            "--depths-mm",
            "0,1.2",
            "--duration-s",
            "0.1",
            "--settling-s",
            "0.02",
            "--trend-step-mm",
            "0.6",
            "--trend-max-mm",
            "1.2",
            "--stiffness-step-deg",
            "0.25",
            "--housing-windows",
            "1",
            "--healthy-run-s",
            "0.8",
        ],
        dir,
    );
    let mut csvs: Vec<_> = std::fs::read_dir(dir.join("repro"))
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|e| e == "csv"))
        .collect();
    csvs.sort();
    assert!(!csvs.is_empty(), "reproduce wrote no CSV");
    for path in csvs {
        let name = format!("repro/{}", path.file_name().unwrap().to_string_lossy());
        hashes.push((name, file_hash(&path)));
    }
    hashes
}

/// The defaults (the housing, band-limited model outputs, sensors on the housing). Stiffness and reproduce files as
/// recorded at 4c7b0d1; the simulate CSVs, the bag and the dataset manifest re-recorded (see the
/// module docs).
const EXPECTED: &[(&str, &str)] = &[
    (
        "stiffness.csv",
        "2b22e65268aacf9304091dc9ce15f7251a25ff9c478da51680417989367a12b0",
    ),
    (
        "simulate_model.csv",
        "03eb69cfee6e5911829d153b1d0d705cc20e44d5a7b1693a6af49d0e3f370f0d",
    ),
    (
        "simulate_sensor.csv",
        "1a310fb8915b7eae40f9efa2daade53baf70094dc3c3b884b08f21768941f4f0",
    ),
    (
        "simulate_inputs.csv",
        "3dca54fd2c852db7784f6beaa82c2e96ce9cfff1bcc2a2594df0d0b5fe6affa0",
    ),
    (
        "bag/metadata.yaml",
        "6468b8c06ddc6b2e93edbdba2b33546d1654177241202f7a5d610f077e3f0080",
    ),
    (
        "bag/bag_0.mcap",
        "6ef15e606515d7edc37d5215b8d12b929773b786dd10f0842eced50d234c00eb",
    ),
    (
        "dataset/manifest.json",
        "8de75a1ab968bde88a513f26dcdf0f8cabbd671245f5ffa433ae44b1dea9274b",
    ),
    (
        "repro/fig07_mesh_stiffness.csv",
        "432adbe9782c74870f59b100aa0cf637afe297457c086ea6266a829d9734de3b",
    ),
    (
        "repro/fig07_mesh_stiffness_passage.csv",
        "bf49356ece46246e766c5cb8b62f0d3e30199b1c70630b2769c0d2c33649ad8b",
    ),
    (
        "repro/fig08_cracked_pair_stiffness.csv",
        "71001a3db342f5d6b5d62b461efdbc5be0baf03c98b3d95ab9f8b7a38b0cf413",
    ),
    (
        "repro/fig09_mean_stiffness_reduction.csv",
        "96b7b3243310a5a2d8b339d7b57a9b762e888b447db9d8a6f248306606fd9142",
    ),
    (
        "repro/fig10_driver_y_displacement.csv",
        "324c2675bd93648828e8c4aa8d95f51684798a88d7dc4c3cb91fcb919104ea89",
    ),
    (
        "repro/fig11_12_spectra.csv",
        "6d11e148cd9b4b400e00aea42592f6da13af46dd53dedad953197691adf3878a",
    ),
    (
        "repro/housing_indicators.csv",
        "ce3a534d39b97d2f544fa2355b8f281526485bcabc29b678e0efd81cb98a17c4",
    ),
    (
        "repro/housing_spectra.csv",
        "c2b946088572ae21b751da326777efc4a43179c4bfc1ec7adcbf0538a2eb3138",
    ),
    (
        "repro/reproduction.csv",
        "684f5800ea9ebee1eefe7c97a0158c69b525ec0892b1bbca2fb627e82a0136fb",
    ),
];

/// The seed's model: `housing.enabled: false` and `band_limit.enabled: false`.
const EXPECTED_SEED_MODEL: &[(&str, &str)] = &[
    (
        "stiffness.csv",
        "2b22e65268aacf9304091dc9ce15f7251a25ff9c478da51680417989367a12b0",
    ),
    (
        "simulate_model.csv",
        "60bb5f0f650078f9b1fe817c0b42909656983ec96b117993996d6df82c9500a1",
    ),
    (
        "simulate_sensor.csv",
        "625a2f954c4c60f5d45c2647f02ae5356d8dc900a303803120b0a36bed401bde",
    ),
    (
        "simulate_inputs.csv",
        "82c08c787e8b5d46eddf9a2c8e2d25f6a8362795daeaad8243e50864f4408278",
    ),
    (
        "bag/metadata.yaml",
        "6468b8c06ddc6b2e93edbdba2b33546d1654177241202f7a5d610f077e3f0080",
    ),
    (
        "bag/bag_0.mcap",
        "689e49041cf2738630e1ecd3edb93fe1ba5ff88421abfeecac4d0fd34d1920f3",
    ),
    (
        "dataset/manifest.json",
        "c7707d4826c6036ab08efc99801e1e8d83433fd435bc25fc32d90a7e1d11607e",
    ),
    (
        "repro/fig07_mesh_stiffness.csv",
        "432adbe9782c74870f59b100aa0cf637afe297457c086ea6266a829d9734de3b",
    ),
    (
        "repro/fig07_mesh_stiffness_passage.csv",
        "bf49356ece46246e766c5cb8b62f0d3e30199b1c70630b2769c0d2c33649ad8b",
    ),
    (
        "repro/fig08_cracked_pair_stiffness.csv",
        "71001a3db342f5d6b5d62b461efdbc5be0baf03c98b3d95ab9f8b7a38b0cf413",
    ),
    (
        "repro/fig09_mean_stiffness_reduction.csv",
        "96b7b3243310a5a2d8b339d7b57a9b762e888b447db9d8a6f248306606fd9142",
    ),
    (
        "repro/fig10_driver_y_displacement.csv",
        "324c2675bd93648828e8c4aa8d95f51684798a88d7dc4c3cb91fcb919104ea89",
    ),
    (
        "repro/fig11_12_spectra.csv",
        "6d11e148cd9b4b400e00aea42592f6da13af46dd53dedad953197691adf3878a",
    ),
    (
        "repro/housing_indicators.csv",
        "ce3a534d39b97d2f544fa2355b8f281526485bcabc29b678e0efd81cb98a17c4",
    ),
    (
        "repro/housing_spectra.csv",
        "c2b946088572ae21b751da326777efc4a43179c4bfc1ec7adcbf0538a2eb3138",
    ),
    (
        "repro/reproduction.csv",
        "684f5800ea9ebee1eefe7c97a0158c69b525ec0892b1bbca2fb627e82a0136fb",
    ),
];

#[test]
fn outputs_are_byte_identical_to_the_recorded_ones() {
    compare(EXPECTED, false);
}

#[test]
fn outputs_of_the_seed_model_are_byte_identical_to_the_recorded_ones() {
    compare(EXPECTED_SEED_MODEL, true);
}

fn compare(expected: &[(&str, &str)], seed_model: bool) {
    let tmp = tempfile::tempdir().unwrap();
    let actual = outputs(tmp.path(), seed_model);
    if std::env::var_os("GOLDEN_PRINT").is_some() {
        for (name, hash) in &actual {
            println!("    (\"{name}\", \"{hash}\"),");
        }
    }
    let actual: Vec<(&str, &str)> = actual
        .iter()
        .map(|(name, hash)| (name.as_str(), hash.as_str()))
        .collect();
    let changed: Vec<String> = expected
        .iter()
        .zip(&actual)
        .filter(|(want, have)| want != have)
        .map(|(want, have)| {
            format!(
                "{}: recorded {}, now {} ({})",
                want.0, want.1, have.1, have.0
            )
        })
        .collect();
    assert_eq!(
        expected.len(),
        actual.len(),
        "the set of outputs changed: {actual:#?}"
    );
    assert!(
        changed.is_empty(),
        "outputs changed:\n{}",
        changed.join("\n")
    );
}
