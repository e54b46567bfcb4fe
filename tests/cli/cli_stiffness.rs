//! `gearbox_sim stiffness` at the process boundary: the CSV/JSON contract, bad flags, bad files.

use std::path::Path;
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gearbox_sim"))
        .args(args)
        .output()
        .expect("run gearbox_sim")
}

fn stdout(out: &Output) -> String {
    String::from_utf8(out.stdout.clone()).unwrap()
}

fn stderr(out: &Output) -> String {
    String::from_utf8(out.stderr.clone()).unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

#[test]
fn csv_contract() {
    let out = run(&["stiffness", "--crack-depth-m", "0.0012"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for column in [
        "driver_angle_deg",
        "k_mesh_n_per_m",
        "pairs_in_contact",
        "cracked_pair_k_n_per_m",
        "cracked_tooth_bending_k_n_per_m",
        "cracked_tooth_shear_k_n_per_m",
        "cracked_tooth_axial_k_n_per_m",
        "cracked_tooth_foundation_k_n_per_m",
    ] {
        assert!(header.contains(&column), "missing column {column}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // One revolution of the z = 25 gear is 300 deg of driver angle: 3000 rows at 0.1 deg.
    assert_eq!(rows.len(), 3000);
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    // Angle 0 is the instant the cracked pair enters contact: it is in contact at row 0, for
    // eps = 1.63 mesh cycles (12 deg x 1.63 = 19.6 deg), then out of contact (empty cells).
    assert_eq!(rows[0][col("driver_angle_deg")], "0");
    assert_eq!(rows[0][col("cracked_pair_in_contact")], "1");
    assert_eq!(rows[0][col("pairs_in_contact")], "2");
    assert_eq!(rows[300][col("cracked_pair_in_contact")], "0");
    assert_eq!(rows[300][col("cracked_pair_k_n_per_m")], "");
    let in_contact = rows
        .iter()
        .filter(|r| r[col("cracked_pair_in_contact")] == "1")
        .count();
    assert!(
        (195..=197).contains(&in_contact),
        "{in_contact} rows in contact"
    );
    let k0: f64 = rows[0][col("k_mesh_n_per_m")].parse().unwrap();
    let healthy0: f64 = rows[0][col("k_mesh_healthy_n_per_m")].parse().unwrap();
    assert!(k0 < healthy0);
}

#[test]
fn json_contract() {
    let out = run(&["stiffness", "--format", "json", "--step-deg", "1"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let doc: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    let eps = doc["contact_ratio"].as_f64().unwrap();
    assert!((eps - 1.6326).abs() < 1e-4);
    assert_eq!(doc["mesh_frequency_hz"].as_f64().unwrap(), 1000.0);
    let mean = doc["k_mesh_mean_n_per_m"].as_f64().unwrap();
    let min = doc["k_mesh_min_n_per_m"].as_f64().unwrap();
    let max = doc["k_mesh_max_n_per_m"].as_f64().unwrap();
    assert!(min < mean && mean < max);
    let rows = doc["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 300);
    assert!(rows[0]["cracked_pair_k_n_per_m"].is_number());
    assert!(rows[100]["cracked_pair_k_n_per_m"].is_null());
    assert_eq!(rows[0]["pairs_in_contact"].as_u64().unwrap(), 2);
}

#[test]
fn deterministic_output() {
    let a = run(&[
        "stiffness",
        "--crack-depth-m",
        "0.0016",
        "--step-deg",
        "0.5",
    ]);
    let b = run(&[
        "stiffness",
        "--crack-depth-m",
        "0.0016",
        "--step-deg",
        "0.5",
    ]);
    assert_eq!(a.stdout, b.stdout);
}

#[test]
fn params_file_and_overrides() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "p.yaml",
        "/**:\n  ros__parameters:\n    crack_depth_m: 0.0008\n    gear: {face_width_m: 0.025}\n",
    );
    let from_file = run(&[
        "stiffness",
        "--params-file",
        &file,
        "--step-deg",
        "5",
        "--format",
        "json",
    ]);
    assert!(from_file.status.success(), "{}", stderr(&from_file));
    let doc: serde_json::Value = serde_json::from_str(&stdout(&from_file)).unwrap();
    assert_eq!(doc["crack"]["depth_m"].as_f64().unwrap(), 0.0008);
    let overridden = run(&[
        "stiffness",
        "--params-file",
        &file,
        "--crack-depth-m",
        "0.001",
        "--step-deg",
        "5",
        "--format",
        "json",
    ]);
    let doc2: serde_json::Value = serde_json::from_str(&stdout(&overridden)).unwrap();
    assert_eq!(doc2["crack"]["depth_m"].as_f64().unwrap(), 0.001);
    // A wider face is stiffer.
    let default = run(&["stiffness", "--step-deg", "5", "--format", "json"]);
    let doc3: serde_json::Value = serde_json::from_str(&stdout(&default)).unwrap();
    assert!(doc["k_mesh_mean_n_per_m"].as_f64() > doc3["k_mesh_mean_n_per_m"].as_f64());
}

/// Every bad input exits with code 2, prints nothing on stdout and names what was wrong.
#[test]
fn bad_input_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let unknown = write(
        dir.path(),
        "unknown.yaml",
        "/**:\n  ros__parameters: {crak_depth_m: 0.001}\n",
    );
    let wrong_type = write(
        dir.path(),
        "type.yaml",
        "/**:\n  ros__parameters: {crack_depth_m: deep}\n",
    );
    let range = write(
        dir.path(),
        "range.yaml",
        "/**:\n  ros__parameters: {gear: {module_m: 5.0}}\n",
    );
    let syntax = write(
        dir.path(),
        "syntax.yaml",
        "/**:\n  ros__parameters: {crack_depth_m: [0.1\n",
    );
    let severed = write(
        dir.path(),
        "severed.yaml",
        "/**:\n  ros__parameters: {crack_depth_m: 0.0031}\n",
    );
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (vec!["--step-deg", "0"], vec!["--step-deg"]),
        (vec!["--step-deg", "nan"], vec!["--step-deg"]),
        (vec!["--step-deg", "400"], vec!["--step-deg", "revolution"]),
        (vec!["--format", "xml"], vec!["--format"]),
        (vec!["--crack-depth-m", "-0.001"], vec!["crack_depth_m"]),
        (
            vec!["--crack-depth-m", "0.01"],
            vec!["crack_depth_m", "severs"],
        ),
        (vec!["--crack-angle-deg", "95"], vec!["crack_angle_deg"]),
        (
            vec!["--params-file", "/nonexistent/p.yaml"],
            vec!["/nonexistent/p.yaml"],
        ),
        (
            vec!["--params-file", &unknown],
            vec!["crak_depth_m", "unknown.yaml", "crack_depth_m"],
        ),
        (
            vec!["--params-file", &wrong_type],
            vec!["crack_depth_m", "type.yaml", "double"],
        ),
        (
            vec!["--params-file", &range],
            vec!["gear.module_m", "range.yaml"],
        ),
        (vec!["--params-file", &syntax], vec!["syntax.yaml", "YAML"]),
        (
            vec!["--params-file", &severed],
            vec!["crack_depth_m", "severed.yaml", "severs"],
        ),
        (vec!["--plot", "/tmp/plot.txt"], vec![".png or .svg"]),
        (vec!["--bogus"], vec!["--bogus"]),
    ];
    for (args, needles) in cases {
        let mut full = vec!["stiffness"];
        full.extend(&args);
        let out = run(&full);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(out.stdout.is_empty(), "{args:?} wrote to stdout");
        let err = stderr(&out);
        for needle in needles {
            assert!(err.contains(needle), "{args:?}: `{needle}` not in: {err}");
        }
    }
}

#[test]
fn plot_files_are_written() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["k.png", "k.svg"] {
        let path = dir.path().join(name);
        let out = run(&[
            "stiffness",
            "--crack-depth-m",
            "0.0012",
            "--plot",
            path.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        let bytes = std::fs::read(&path).unwrap();
        if name.ends_with("png") {
            assert_eq!(&bytes[1..4], b"PNG");
        } else {
            assert!(String::from_utf8_lossy(&bytes).contains("<svg"));
        }
    }
}

#[test]
fn closed_stdout_is_not_an_error() {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_gearbox_sim"))
        .args(["stiffness", "--step-deg", "0.001"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Faults beside the crack through `--set` and a params file: per-fault columns and the
/// `faults` summary; a missing tooth leaves rows with no load-carrying pair; bad fault
/// parameters are named (docs/design/faults.md).
#[test]
fn faults_add_their_breakdown() {
    let out = run(&[
        "stiffness",
        "--set",
        "spall.depth_m=0.0002",
        "--set",
        "spall.width_m=0.01",
        "--set",
        "missing_tooth.tooth=7",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3000);
    let spall_k = col("spall_pair_k_n_per_m");
    let healthy = col("k_mesh_healthy_n_per_m");
    let mesh = col("k_mesh_n_per_m");
    // The spalled pair (driven tooth 0) is in contact from angle 0 for eps mesh cycles.
    assert_eq!(rows[0][col("spall_pair_in_contact")], "1");
    assert_eq!(rows[300][spall_k], "");
    let lower = rows
        .iter()
        .filter(|r| r[mesh].parse::<f64>().unwrap() < 0.99 * r[healthy].parse::<f64>().unwrap())
        .count();
    assert!(lower > 10, "{lower}");
    // Missing tooth 7: zero mesh stiffness for 0.37 of a 12 deg mesh cycle (~44 rows).
    let zero = rows.iter().filter(|r| r[mesh] == "0").count();
    assert!((40..=50).contains(&zero), "{zero}");

    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "faults.yaml",
        "/gearbox_sim:\n  ros__parameters:\n    chip.tooth: 3\n    chip.length_m: 0.001\n",
    );
    let out = run(&["stiffness", "--params-file", &file, "--format", "json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let doc: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(doc["faults"][0]["kind"], "chip");
    assert_eq!(doc["faults"][0]["tooth"], 3);
    assert!(doc["rows"][0].get("chip_tooth_beam_k_n_per_m").is_some());

    for (args, named) in [
        (vec!["--set", "spall.depth_m=0.01"], "spall"),
        (vec!["--set", "chip.tooth=30"], "chip.tooth"),
        (
            vec!["--set", "spall.depth_m=1e-4", "--set", "pitting.count=3"],
            "pitting.tooth",
        ),
        (vec!["--set", "spal.depth_m=1e-4"], "spall.depth_m"),
        (vec!["--set", "spall.depth_m"], "NAME=VALUE"),
    ] {
        let mut full = vec!["stiffness"];
        full.extend(args);
        let out = run(&full);
        assert_eq!(out.status.code(), Some(2), "{full:?}");
        assert!(stderr(&out).contains(named), "{full:?}: {}", stderr(&out));
    }
}

/// An eccentricity leaves the stiffness as it is and adds its transmission error (one sine per
/// revolution of the driven gear: the table spans one, 300 deg of driver angle); bad values
/// name the parameter.
#[test]
fn eccentricity_adds_its_transmission_error_not_a_stiffness_change() {
    let plain = run(&["stiffness"]);
    let out = run(&[
        "stiffness",
        "--set",
        "eccentricity.driven_m=2e-5",
        "--set",
        "eccentricity.driven_phase_rad=0.5",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(*header.last().unwrap(), "transmission_error_m");
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let plain_text = stdout(&plain);
    for (row, plain_row) in rows.iter().zip(plain_text.lines().skip(1)) {
        // Every stiffness cell is the healthy run's.
        assert_eq!(row[..row.len() - 1].join(","), plain_row);
    }
    let error: Vec<f64> = rows
        .iter()
        .map(|r| r.last().unwrap().parse().unwrap())
        .collect();
    assert!(
        (error[0] - 2e-5 * 0.5f64.sin()).abs() < 1e-15,
        "{}",
        error[0]
    );
    let peak = error.iter().copied().fold(0.0, f64::max);
    assert!((peak - 2e-5).abs() < 1e-9, "{peak}");

    let json = run(&[
        "stiffness",
        "--format",
        "json",
        "--set",
        "eccentricity.driver_m=1e-5",
    ]);
    let doc: serde_json::Value = serde_json::from_str(&stdout(&json)).unwrap();
    assert_eq!(doc["eccentricity"]["changes_stiffness"], false);
    assert_eq!(doc["eccentricity"]["driver_m"], 1e-5);
    assert!(doc["rows"][0].get("transmission_error_m").is_some());

    for (value, named) in [
        ("eccentricity.driven_m=-1e-6", "eccentricity.driven_m"),
        ("eccentricity.driver_m=0.0005", "eccentricity.driver_m"),
        (
            "eccentricity.driver_phase_rad=.nan",
            "eccentricity.driver_phase_rad",
        ),
    ] {
        let out = run(&["stiffness", "--set", value]);
        assert_eq!(out.status.code(), Some(2), "{value}");
        assert!(stderr(&out).contains(named), "{value}: {}", stderr(&out));
    }
}
