//! `scenario check` and `scenario score` from the outside, without DDS: every shipped scenario
//! validates on the node's configuration; a bad file names the key and exits 2; a bag built
//! here with known truth and known reports (the layout `scenario run` records) scores the
//! known answers and gives exit code 0 or 1 by the pass criteria (docs/scenarios.md).

use std::path::{Path, PathBuf};
use std::process::Command;

use gearbox_sim_core::scenario::bench::{RunRecord, Watch};
use gearbox_sim_ros::msgs::builtin_interfaces::Time;
use gearbox_sim_ros::msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus};
use gearbox_sim_ros::msgs::gearbox_sim::GearboxState;
use gearbox_sim_ros::msgs::std_msgs::Header;
use gearbox_sim_ros::recording::{BagConfig, BagWriter, QosProfile};
use gearbox_sim_ros::scenario::{RUN_RECORD, SCENARIO_COPY};

const BIN: &str = env!("CARGO_BIN_EXE_gearbox_sim");

fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("launch_configs/scenarios")
}

#[test]
fn every_shipped_scenario_parses_and_validates() {
    let mut names: Vec<String> = std::fs::read_dir(scenarios_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "growth_varying_load.yaml",
            "healthy_soak.yaml",
            "non_integer_speed.yaml",
            "slow_growth_2mm.yaml",
            "sudden_crack_1p5mm.yaml"
        ]
    );
    for name in names {
        let output = Command::new(BIN)
            .args(["scenario", "check"])
            .arg(scenarios_dir().join(&name))
            .output()
            .unwrap();
        assert!(
            output.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&output.stderr)
        );
        assert!(String::from_utf8_lossy(&output.stdout).contains(": ok ("));
    }
}

#[test]
fn a_bad_scenario_names_the_key_and_the_file_and_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "name: x\nduration_s: 10\ntimeline: {crack_depth_m: [{at_s: 0, valu: 0}]}\n",
            "timeline.crack_depth_m[0].valu",
        ),
        // The timeline against the configured gear: 3.5 mm severs the seed's tooth.
        (
            "name: x\nduration_s: 10\ntimeline: {crack_depth_m: [{at_s: 0, value: 0.0035}]}\n",
            "timeline.crack_depth_m",
        ),
        // A node parameter of the scenario, named by the node's own check.
        (
            "name: x\nduration_s: 10\nparams: {load_torque_nm: -5.0}\n",
            "load_torque_nm",
        ),
    ];
    for (text, key) in cases {
        let file = dir.path().join("bad.yaml");
        std::fs::write(&file, text).unwrap();
        let output = Command::new(BIN)
            .args(["scenario", "check"])
            .arg(&file)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{err}");
        assert!(err.contains(key), "{key}: {err}");
    }
}

const SCENARIO: &str = r#"
name: synthetic
duration_s: 100
timeline:
  crack_depth_m:
    - {at_s: 0, value: 0}
    - {at_s: 40, value: 0.0015, change: step}
watch:
  - {topic: /diagnostics, status: "mon: gear"}
criteria:
  stale_timeout_s: 2
  severities:
    - {depth_m: 0.001, level: warn, max_delay_s: 5}
"#;

/// A bench bag: truth at 100 Hz (header stamps, epoch `epoch_ns`), the bench's own status and
/// the node's status at 10 Hz (log times), the node's level a function of time, silent
/// from `stop_s`.
fn write_bag(dir: &Path, epoch_ns: i64, stop_s: f64, level: impl Fn(f64) -> u8) {
    let mut bag = BagWriter::create(dir, BagConfig::default()).unwrap();
    let qos = QosProfile::default();
    let truth = bag
        .add_topic::<GearboxState>("/ground_truth", &qos)
        .unwrap();
    let diagnostics = bag
        .add_topic::<DiagnosticArray>("/diagnostics", &qos)
        .unwrap();
    let status = |name: &str, level: u8| DiagnosticStatus {
        level,
        name: name.into(),
        ..DiagnosticStatus::default()
    };
    for i in 0..10_000 {
        let t = i as f64 * 0.01;
        let ns = epoch_ns + i * 10_000_000;
        let state = GearboxState {
            header: Header {
                stamp: Time::from_nanos(ns),
                frame_id: String::new(),
            },
            crack_depth_m: if t >= 40.0 { 0.0015 } else { 0.0 },
            ..GearboxState::default()
        };
        bag.write(truth, &state, ns as u64).unwrap();
        if i % 10 == 5 {
            // The bench's own ERROR must not count for the node.
            let own = DiagnosticArray {
                status: vec![status("gearbox_sim: gear mesh", 2)],
                ..DiagnosticArray::default()
            };
            bag.write(diagnostics, &own, ns as u64).unwrap();
            if t < stop_s {
                let node = DiagnosticArray {
                    status: vec![status("mon: gear", level(t))],
                    ..DiagnosticArray::default()
                };
                bag.write(diagnostics, &node, ns as u64 + 1_000).unwrap();
            }
        }
    }
    bag.finish().unwrap();
    std::fs::write(dir.join(SCENARIO_COPY), SCENARIO).unwrap();
    let record = RunRecord {
        epoch_ns,
        simulated_s: 100.0,
        bench_node: "gearbox_sim".into(),
        watch: vec![Watch::parse_arg("/diagnostics=diagnostics,status=mon: gear").unwrap()],
    };
    std::fs::write(dir.join(RUN_RECORD), record.to_yaml()).unwrap();
}

fn score(dir: &Path) -> (Option<i32>, serde_json::Value) {
    let output = Command::new(BIN)
        .args(["scenario", "score"])
        .arg(dir)
        .args(["--format", "json", "--plot"])
        .arg(dir.join("timeline.png"))
        .output()
        .unwrap();
    let report = serde_json::from_slice(&output.stdout).unwrap_or_else(|e| {
        panic!("{e}: {}", String::from_utf8_lossy(&output.stderr));
    });
    (output.status.code(), report)
}

#[test]
fn a_recorded_bag_scores_its_known_answers() {
    let root = tempfile::tempdir().unwrap();
    // WARN 2 s after the crossing, on a wall-clock epoch: delay 2 s (within the 0.1 s period).
    let dir = root.path().join("delayed");
    write_bag(&dir, 1_700_000_000_000_000_000, 1e9, |t| {
        u8::from(t >= 42.0)
    });
    let (code, report) = score(&dir);
    let s = &report["outputs"][0]["score"];
    let delay = s["severities"][0]["first_alarm_delay_s"].as_f64().unwrap();
    assert!((2.0..=2.1).contains(&delay), "{delay}");
    assert_eq!(s["severities"][0]["false_alarms"], 0);
    assert_eq!(code, Some(0), "{report}");
    assert!(dir.join("timeline.png").exists());

    // Always ERROR: the healthy 40 s are one false alarm; then silent from 70 s.
    let dir = root.path().join("error_then_silent");
    write_bag(&dir, 0, 70.0, |_| 2);
    let (code, report) = score(&dir);
    let s = &report["outputs"][0]["score"];
    assert_eq!(s["severities"][0]["false_alarms"], 1);
    let interval = &s["severities"][0]["false_alarm_intervals"][0];
    assert!((interval["end_s"].as_f64().unwrap() - 40.0).abs() < 1e-9);
    let silent = &s["silent_periods"][0];
    assert!(
        (silent["start_s"].as_f64().unwrap() - 69.951).abs() < 1e-3,
        "{silent}"
    );
    assert_eq!(silent["end_s"], 100.0);
    assert_eq!(code, Some(1));

    // A bag without the bench's record is not a bench bag: exit 2, naming the file.
    std::fs::remove_file(dir.join(RUN_RECORD)).unwrap();
    let output = Command::new(BIN)
        .args(["scenario", "score"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains(RUN_RECORD));
}
