//! `simulate --sensor/--seed` and `features` at the process boundary.

use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gearbox_sim"))
        .args(args)
        .output()
        .expect("run gearbox_sim")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn simulate(dir: &std::path::Path, name: &str, extra: &[&str]) -> std::path::PathBuf {
    let path = dir.join(name);
    let mut args = vec![
        "simulate",
        "--duration-s",
        "0.45",
        "--settling-s",
        "0.05",
        "--crack-depth-m",
        "0.0016",
        "--out",
        path.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let out = run(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    path
}

#[test]
fn sensor_columns_and_seed() {
    let dir = tempfile::tempdir().unwrap();
    let a = simulate(
        dir.path(),
        "a.csv",
        &["--sensor", "adxl1002", "--seed", "5"],
    );
    let b = simulate(
        dir.path(),
        "b.csv",
        &["--sensor", "adxl1002", "--seed", "5"],
    );
    let c = simulate(
        dir.path(),
        "c.csv",
        &["--sensor", "adxl1002", "--seed", "6"],
    );
    let text_a = std::fs::read_to_string(&a).unwrap();
    assert_eq!(
        text_a,
        std::fs::read_to_string(&b).unwrap(),
        "same seed, same bytes"
    );
    assert_ne!(text_a, std::fs::read_to_string(&c).unwrap());
    let header: Vec<&str> = text_a.lines().next().unwrap().split(',').collect();
    for axis in ["x", "y", "z"] {
        assert!(header.contains(&format!("sensor_driver_accel_{axis}_mps2").as_str()));
    }
    assert_eq!(text_a.lines().count(), 1 + 9000);
    // The IIS3DWB's own clock: 26.667 kHz rows.
    let d = simulate(dir.path(), "d.csv", &["--sensor", "iis3dwb"]);
    let rows = std::fs::read_to_string(&d).unwrap().lines().count() - 1;
    assert!((rows as f64 - 0.45 * 26_667.0).abs() <= 1.0, "{rows}");
    let bad = run(&["simulate", "--duration-s", "0.01", "--sensor", "bogus"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("--sensor") && stderr(&bad).contains("iis3dwb"));
    assert!(bad.stdout.is_empty());
}

#[test]
fn features_of_a_simulated_recording() {
    let dir = tempfile::tempdir().unwrap();
    let csv = simulate(dir.path(), "s.csv", &["--sensor", "ideal"]);
    let out = run(&[
        "features",
        "--input",
        csv.to_str().unwrap(),
        "--window-revolutions",
        "8",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["channel"], "sensor_driver_accel_y_mps2");
    let windows = doc["windows"].as_array().unwrap();
    assert_eq!(windows.len(), 2, "0.45 s holds two 0.2 s windows");
    assert_eq!(windows[0]["sample_count"], 4000);
    assert!((windows[0]["mesh_frequency_hz"].as_f64().unwrap() - 1000.0).abs() < 1e-6);
    assert!(
        windows[1]["fm4"].as_f64().unwrap() > 3.0,
        "a 1.6 mm crack is peaky"
    );
    // Without an angle column, a constant shaft frequency gives the same spectral features.
    let by_rate = run(&[
        "features",
        "--input",
        csv.to_str().unwrap(),
        "--window-revolutions",
        "8",
        "--column",
        "driver_point_accel_y_mps2",
        "--shaft-hz",
        "40",
        "--angle-column",
        "driven_angle_rad",
        "--format",
        "csv",
    ]);
    assert!(by_rate.status.success(), "{}", stderr(&by_rate));
    let text = String::from_utf8(by_rate.stdout).unwrap();
    assert_eq!(text.lines().count(), 3);
    assert!(
        text.lines()
            .next()
            .unwrap()
            .contains("mesh_harmonic_amplitudes_1")
    );
}

#[test]
fn bad_feature_inputs_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let no_time = dir.path().join("no_time.csv");
    std::fs::write(&no_time, "x\n1\n2\n").unwrap();
    let bad_number = dir.path().join("bad_number.csv");
    let mut text = String::from("t_s,driver_accel_y_mps2,driven_angle_rad\n");
    for i in 0..100 {
        text.push_str(&format!(
            "{},{},{}\n",
            i as f64 / 20000.0,
            if i == 80 {
                "oops".into()
            } else {
                "1.0".to_string()
            },
            i as f64 * 0.01
        ));
    }
    std::fs::write(&bad_number, text).unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--input", "/nonexistent.csv"], "/nonexistent.csv"),
        (vec!["--input", no_time.to_str().unwrap()], "t_s"),
        (vec!["--input", bad_number.to_str().unwrap()], "line 82"),
        (
            vec!["--input", bad_number.to_str().unwrap(), "--column", "nope"],
            "nope",
        ),
        (
            vec!["--input", bad_number.to_str().unwrap(), "--shaft-hz", "-3"],
            "--shaft-hz",
        ),
    ];
    for (args, needle) in cases {
        let mut full = vec!["features"];
        full.extend(&args);
        let out = run(&full);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(needle), "{args:?}: {}", stderr(&out));
        assert!(out.stdout.is_empty());
    }
}

/// Runs gearbox_sim with stdout a pipe, reads its first line and closes the pipe (as `| head
/// -1` does); returns the exit code, that line and stderr. The outputs used here are far
/// larger than a pipe's buffer, so the command is still writing when the pipe closes.
fn first_line_then_close(args: &[&str]) -> (Option<i32>, String, String) {
    use std::io::BufRead;
    let mut child = Command::new(env!("CARGO_BIN_EXE_gearbox_sim"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn gearbox_sim");
    let mut reader = std::io::BufReader::new(child.stdout.take().expect("stdout"));
    let mut line = String::new();
    reader.read_line(&mut line).expect("first line");
    drop(reader);
    let out = child.wait_with_output().expect("wait");
    (out.status.code(), line, stderr(&out))
}

/// Regression (issue 11): `features --format csv ... | head` exited 1 with "Broken pipe".
/// A closed stdout is success (exit 0, no message) for every command; `simulate` alongside.
#[test]
fn a_closed_stdout_exits_0() {
    let dir = tempfile::tempdir().unwrap();
    // 300 windows of one revolution (40 Hz shaft, 20 kHz): about 400 KB of CSV rows.
    let input = dir.path().join("sine.csv");
    let mut text = String::from("t_s,x\n");
    for n in 0..150_000 {
        let t = f64::from(n) / 20_000.0;
        let x = (std::f64::consts::TAU * 1000.0 * t).sin()
            + 0.1 * (std::f64::consts::TAU * 40.0 * t).sin();
        text.push_str(&format!("{t:.6},{x}\n"));
    }
    std::fs::write(&input, text).unwrap();
    let input = input.to_str().unwrap();
    for format in ["csv", "json"] {
        let (code, line, err) = first_line_then_close(&[
            "features",
            "--input",
            input,
            "--column",
            "x",
            "--shaft-hz",
            "40",
            "--window-revolutions",
            "1",
            "--format",
            format,
        ]);
        assert_eq!(code, Some(0), "features --format {format}: {err}");
        assert!(err.is_empty(), "{err}");
        assert!(!line.is_empty());
    }
    let (code, line, err) = first_line_then_close(&["simulate", "--duration-s", "0.5"]);
    assert_eq!(code, Some(0), "simulate: {err}");
    assert!(line.starts_with("t_s,"), "{line}");
}
