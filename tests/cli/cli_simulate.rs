//! `gearbox_sim simulate` at the process boundary: the CSV contract, determinism (the same
//! inputs give byte-identical output), and usage errors (exit code 2, message naming the flag,
//! nothing on stdout).

use std::process::Command;

fn gearbox_sim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gearbox_sim"))
}

fn simulate(extra: &[&str]) -> std::process::Output {
    gearbox_sim()
        .args(["simulate", "--duration-s", "0.02", "--settling-s", "0.01"])
        .args(extra)
        .output()
        .expect("runs")
}

#[test]
fn csv_has_the_contract_columns_and_one_row_per_sample() {
    let out = simulate(&["--crack-depth-m", "1.2e-3"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).expect("utf-8");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    for column in [
        "t_s",
        "driver_point_x_m",
        "driver_point_y_m",
        "driven_point_x_m",
        "driven_point_y_m",
        "driver_point_vel_y_mps",
        "driver_point_accel_x_mps2",
        "driver_point_accel_y_mps2",
        "driven_point_accel_x_mps2",
        "driven_point_accel_y_mps2",
        "mesh_deflection_m",
        "mesh_force_n",
        "k_mesh_n_per_m",
        "driver_angle_rad",
        "driven_angle_rad",
        "pairs_in_contact",
        "crack_depth_m",
        "load_torque_nm",
    ] {
        assert!(header.contains(&column), "missing column {column}");
    }
    // At the defaults the model is band-limited and housed: the measured quantities under
    // plain names, the housing at each bearing, the bearing forces.
    for column in [
        "driver_accel_y_mps2",
        "driver_x_m",
        "driver_bearing_accel_y_mps2",
        "driven_bearing_point_accel_x_mps2",
    ] {
        assert!(header.contains(&column), "missing column {column}");
    }
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect();
    assert_eq!(rows.len(), 400, "0.02 s at 20 kHz");
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let t = header.iter().position(|c| *c == "t_s").expect("t_s");
    assert_eq!(rows[0][t], 0.0);
    assert!((rows[399][t] - 399.0 / 20_000.0).abs() < 1e-12);
    let depth = header
        .iter()
        .position(|c| *c == "crack_depth_m")
        .expect("depth");
    assert_eq!(rows[0][depth], 1.2e-3);
}

#[test]
fn same_inputs_give_byte_identical_output() {
    let flags = [
        "--crack-depth-m",
        "0.8e-3",
        "--torque-step-nm",
        "80",
        "--torque-step-at-s",
        "0.01",
    ];
    let a = simulate(&flags);
    let b = simulate(&flags);
    assert!(a.status.success());
    assert_eq!(a.stdout, b.stdout);
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("run.csv");
    let c = simulate(&[&flags[..], &["--out", path.to_str().expect("utf-8")]].concat());
    assert!(c.status.success());
    assert!(c.stdout.is_empty());
    assert_eq!(std::fs::read(&path).expect("written"), a.stdout);
}

#[test]
fn reference_and_fast_agree_through_the_cli() {
    let fast = simulate(&["--integrator", "fast"]);
    let reference = simulate(&["--integrator", "reference"]);
    let column = |out: &std::process::Output| -> Vec<f64> {
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .expect("header")
            .split(',')
            .map(str::to_owned)
            .collect();
        let i = header
            .iter()
            .position(|c| c == "driver_point_accel_y_mps2")
            .expect("column");
        lines
            .map(|l| l.split(',').nth(i).expect("cell").parse().expect("number"))
            .collect()
    };
    let (f, r) = (column(&fast), column(&reference));
    let scale = r.iter().map(|x| x.abs()).fold(0.0, f64::max);
    for (a, b) in f.iter().zip(&r) {
        assert!((a - b).abs() < 1e-8 * scale);
    }
}

/// Column `name` of a CSV text.
fn csv_column(text: &str, name: &str) -> Vec<f64> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let i = header
        .iter()
        .position(|c| *c == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    lines
        .map(|l| l.split(',').nth(i).expect("cell").parse().expect("number"))
        .collect()
}

// Issue 9 items 3 and 6: with the housing and band-limiting on, the plain names carry the
// band-limited values, the point samples stay under `point` names, the gear-body accelerations
// stay, and the housing has its columns per bearing and axis plus the bearing forces.
#[test]
fn housing_and_band_limited_columns_follow_the_configuration() {
    let dir = tempfile::tempdir().expect("tempdir");
    let params = dir.path().join("housing.yaml");
    std::fs::write(
        &params,
        "/**:\n  ros__parameters:\n    housing:\n      enabled: true\n    band_limit:\n      enabled: true\n",
    )
    .expect("written");
    let out = simulate(&["--params-file", params.to_str().expect("utf-8")]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).expect("utf-8");
    let header: Vec<&str> = text.lines().next().expect("header").split(',').collect();
    assert_eq!(header.len(), 55, "{header:?}");
    for location in ["driver_bearing", "driven_bearing"] {
        for axis in ["x", "y"] {
            for column in [
                format!("{location}_{axis}_m"),
                format!("{location}_accel_{axis}_mps2"),
                format!("{location}_point_{axis}_m"),
                format!("{location}_point_accel_{axis}_mps2"),
                format!("{location}_force_{axis}_n"),
            ] {
                assert!(header.contains(&column.as_str()), "missing {column}");
            }
        }
    }
    let rows = csv_column(&text, "t_s").len();
    assert_eq!(rows, 400);
    // Band-limited and point-sampled gear-body accelerations are different signals of the
    // same size (the point samples alias the content above 10 kHz into the band).
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let banded = csv_column(&text, "driver_accel_y_mps2");
    let point = csv_column(&text, "driver_point_accel_y_mps2");
    assert_ne!(banded, point);
    assert!(rms(&banded) > 0.0 && rms(&point) > rms(&banded));
    // The housing moves far less than the gear body, and it does move.
    let housing = csv_column(&text, "driver_bearing_accel_y_mps2");
    assert!(rms(&housing) > 0.0 && rms(&housing) < rms(&banded));
    // The bearing forces carry the mean mesh force: their y components are not zero.
    let force = csv_column(&text, "driver_bearing_force_y_n");
    assert!(force.iter().all(|f| f.abs() > 1.0));
}

#[test]
fn bad_values_exit_2_naming_the_flag_with_empty_stdout() {
    for (flags, needle) in [
        (vec!["--duration-s", "-1"], "--duration-s"),
        (vec!["--integrator", "euler"], "--integrator"),
        (vec!["--crack-depth-m", "0.01"], "crack_depth_m"),
        (vec!["--sample-rate-hz", "0"], "sample_rate_hz"),
        (vec!["--load-torque-nm", "-5"], "load_torque_nm"),
        (
            vec![
                "--crack-growth-to-m",
                "0.01",
                "--crack-growth-duration-s",
                "1",
            ],
            "--crack-growth-to-m",
        ),
        (
            vec!["--speed-ramp-to-rpm", "0", "--speed-ramp-s", "1"],
            "--speed-ramp-to-rpm",
        ),
        (vec!["--plot", "x.jpg"], "--plot"),
        (vec!["--no-such-flag"], "--no-such-flag"),
    ] {
        let out = simulate(&flags);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flags:?}: {stderr}");
        assert!(out.stdout.is_empty(), "{flags:?} wrote to stdout");
        assert!(stderr.contains(needle), "{flags:?}: {stderr}");
    }
}

#[test]
fn bench_prints_one_json_entry_per_mode() {
    let out = gearbox_sim()
        .args([
            "bench",
            "--format",
            "json",
            "--fast-duration-s",
            "0.05",
            "--reference-duration-s",
            "0.01",
            "--repeats",
            "1",
            "--stage-duration-s",
            "0.3",
        ])
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let stages: Vec<&str> = doc["stages"]
        .as_array()
        .expect("stages")
        .iter()
        .map(|s| {
            let rtf = s["realtime_factor"].as_f64().expect("rtf");
            let ratio = s["ratio_to_fast"].as_f64().expect("ratio");
            assert!(rtf > 0.0 && ratio > 0.0, "{s}");
            assert!(s["ratio_to_same_model"].as_f64().expect("same") > 0.0);
            s["stage"].as_str().expect("name")
        })
        .collect();
    assert_eq!(
        stages,
        [
            "engine",
            "engine_node_model",
            "engine_own_clock",
            "features",
            "csv",
            "bag",
            "dataset_run",
            "several_revolutions_speed",
            "non_whole_speed",
            "speed_ramp"
        ]
    );
    let modes = doc["modes"].as_array().expect("modes");
    let names: Vec<&str> = modes
        .iter()
        .map(|m| m["integrator"].as_str().expect("name"))
        .collect();
    assert_eq!(
        names,
        ["fast", "fast_node_model", "fast_seed_model", "reference"]
    );
    for m in modes {
        assert!(m["realtime_factor"].as_f64().expect("rtf") > 0.0);
        assert!(m["setup_s"].as_f64().expect("setup") >= 0.0);
        assert!(m["max_rel_error"].as_f64().expect("error") < 5e-4);
    }
}

#[test]
fn stderr_reports_saturated_samples_per_sensor_and_axis_and_warns_when_any() {
    // The IIS3DWB at +-16 g with 1 m/s^2/sqrt(Hz) of white noise: sigma = 1 x sqrt(6300 Hz)
    // = 79 m/s^2 = 8 g per sample, so about 5 % of the samples of every axis lie beyond
    // 2 sigma = 16 g whatever the vibration adds (2400 samples at 26.667 kHz in 0.09 s).
    let dir = tempfile::tempdir().unwrap();
    let params = dir.path().join("noisy.yaml");
    std::fs::write(
        &params,
        "/**:\n  ros__parameters:\n    sensor.driver.noise_density_mps2_per_sqrt_hz: 1.0\n",
    )
    .unwrap();
    let out = gearbox_sim()
        .args(["simulate", "--duration-s", "0.09", "--settling-s", "0.01"])
        .args(["--sensor", "iis3dwb", "--params-file"])
        .arg(&params)
        .output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let summary = stderr
        .lines()
        .find(|l| l.starts_with("gearbox_sim: sensor driver (iis3dwb at driver_bearing, +-16 g)"))
        .unwrap_or_else(|| panic!("no summary line: {stderr}"));
    // "...: N samples; saturated: x n (p %), y n (p %), z n (p %)"
    let samples: u64 = summary
        .split(": ")
        .nth(2)
        .and_then(|s| s.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{summary}"));
    assert!(samples >= 2400, "{summary}");
    let counts: Vec<u64> = summary
        .split("saturated: ")
        .nth(1)
        .unwrap()
        .split(", ")
        .map(|part| part.split(' ').nth(1).unwrap().parse().unwrap())
        .collect();
    assert_eq!(counts.len(), 3, "{summary}");
    for n in counts {
        assert!(n * 50 > samples && n < samples, "{summary}");
    }
    assert!(
        stderr.contains("gearbox_sim: warning: the driver sensor clipped at its +-16 g full scale"),
        "{stderr}"
    );

    // The ideal sensor has no range: a summary, no warning.
    let out = simulate(&["--sensor", "ideal"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains(
            "gearbox_sim: sensor driver (ideal at driver_bearing, no range): 400 samples; saturated: x 0 (0.000 %), y 0 (0.000 %), z 0 (0.000 %)"
        ),
        "{stderr}"
    );
    assert!(!stderr.contains("warning"), "{stderr}");
    // Without a sensor, no sensor lines.
    let out = simulate(&[]);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("sensor"));
}

/// Issue 9 item 4: with every preset at its datasheet range, sensors on the housing at both
/// bearings, fewer than 0.1 % of the samples clip at the seed's operating point (60 N m,
/// 2000 rpm) and at twice its torque and 1.25 times its speed.
#[test]
fn no_preset_clips_at_the_defaults_nor_at_twice_the_torque_and_more_speed() {
    let dir = tempfile::tempdir().unwrap();
    for preset in ["iis3dwb", "adxl1002"] {
        let params = dir.path().join(format!("{preset}.yaml"));
        std::fs::write(
            &params,
            format!(
                "/**:\n  ros__parameters:\n    sensor.driven.enabled: true\n    sensor.driven.preset: {preset}\n"
            ),
        )
        .unwrap();
        for (torque, speed) in [("60", "2000"), ("120", "2500")] {
            let out = gearbox_sim()
                .args(["simulate", "--duration-s", "0.2", "--settling-s", "0.05"])
                .args(["--sensor", preset, "--load-torque-nm", torque])
                .args(["--driver-speed-rpm", speed, "--params-file"])
                .arg(&params)
                .output()
                .expect("runs");
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert!(out.status.success(), "{stderr}");
            let summaries: Vec<&str> = stderr
                .lines()
                .filter(|l| l.starts_with("gearbox_sim: sensor "))
                .collect();
            assert_eq!(summaries.len(), 2, "{stderr}");
            for line in summaries {
                // "...: N samples; saturated: x n (p %), y n (p %), z n (p %)"
                let percentages: Vec<f64> = line
                    .split('(')
                    .skip(2)
                    .map(|part| part.split(' ').next().unwrap().parse().unwrap())
                    .collect();
                assert_eq!(percentages.len(), 3, "{line}");
                assert!(
                    percentages.iter().all(|&p| p < 0.1),
                    "{preset} at {torque} N m, {speed} rpm: {line}"
                );
            }
        }
    }
}

/// Faults beside the crack reach the dynamics through `--set` (docs/design/faults.md): with
/// the driven gear's tooth 0 missing, a revolution of the driven gear (25 ms at 2000 rpm) has
/// samples with no mesh stiffness and no mesh force; healthy, none.
#[test]
fn a_missing_tooth_set_on_the_command_line_reaches_the_dynamics() {
    let zero_stiffness_rows = |extra: &[&str]| {
        let out = gearbox_sim()
            .args(["simulate", "--duration-s", "0.03", "--settling-s", "0.01"])
            .args(extra)
            .output()
            .expect("runs");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).expect("utf-8");
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().expect("header").split(',').collect();
        let k = header
            .iter()
            .position(|h| *h == "k_mesh_n_per_m")
            .expect("k column");
        let f = header
            .iter()
            .position(|h| *h == "mesh_force_n")
            .expect("force column");
        lines
            .map(|l| l.split(',').collect::<Vec<_>>())
            .filter(|r| r[k].parse::<f64>().unwrap() == 0.0)
            .inspect(|r| assert_eq!(r[f].parse::<f64>().unwrap(), 0.0))
            .count()
    };
    assert_eq!(zero_stiffness_rows(&[]), 0);
    assert!(zero_stiffness_rows(&["--set", "missing_tooth.tooth=0"]) > 0);
}
