//! The node's parameters without DDS: start-up values from params files and `-p` (as rcl and
//! `ros2 launch` give them), errors that name the key and the file, the checks of run-time sets
//! (`ros2 param set` and the input topics), and the launch configs' params files.
//!
//! Oracles: rclcpp's parameter semantics (a declared parameter keeps its type; overrides from
//! files apply in order, `-p` last), the rcl params-file form (docs/design/ros.md), and the gearbox's own
//! limits (severed-tooth depth 2.94 mm at 60 deg for the seed's driven gear, docs/model.md).

use std::path::{Path, PathBuf};

use gearbox_sim_core::config::ParamValue;
use gearbox_sim_core::physics::GearSide;
use gearbox_sim_ros::node::NODE_PARAMETERS;
use gearbox_sim_ros::node::params::{
    ENGINE_RUNTIME_PARAMETERS, NodeSetup, RuntimeChange, check_runtime_change, to_param_value,
    to_ros_value,
};
use gearbox_sim_ros::ros::RosArgs;
use ros2_client::ParameterValue;

fn args(list: &[&str]) -> RosArgs {
    let mut argv = vec!["gearbox_sim", "--ros-args"];
    argv.extend_from_slice(list);
    RosArgs::parse(argv).unwrap().ros
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn defaults_are_the_seed_gearbox_at_real_time() {
    let setup = NodeSetup::from_ros_args(&RosArgs::default()).unwrap();
    assert_eq!(setup.gearbox.crack.depth_m, 0.0);
    assert_eq!(setup.gearbox.operating.load_torque_nm, 60.0);
    assert_eq!(setup.node.realtime_factor, 1.0);
    // Issue 9: the IMU band (0.4 x 5 kHz) holds the 1 kHz mesh line.
    assert_eq!(setup.node.topics.imu_rate_hz, 5000.0);
    assert_eq!(setup.node.topics.vibration_batch_s, 0.01);
    assert_eq!(setup.node.topics.driver_frame_id, "imu_link");
}

#[test]
fn every_parameter_is_declared_once_with_its_type() {
    let setup = NodeSetup::default();
    let specs = setup.parameter_specs();
    let mut names: Vec<&str> = specs.iter().map(|s| s.name.as_str()).collect();
    let count = names.len();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), count, "no duplicates");
    // use_sim_time is declared by RosNode itself (every ROS node has it).
    assert!(!names.contains(&"use_sim_time"));
    for required in [
        "crack_depth_m",
        "load_torque_nm",
        "driver_speed_rpm",
        "gear.module_m",
        "realtime_factor",
        "imu_rate_hz",
        "vibration_batch_s",
        "frame_id",
        "hardware_id",
        "record",
        "crack_growth.to_m",
        "diagnostics.fm4_warn",
    ] {
        assert!(names.contains(&required), "{required} declared");
    }
    let get = |n: &str| specs.iter().find(|s| s.name == n).unwrap().initial.clone();
    assert_eq!(get("crack_depth_m"), ParameterValue::Double(0.0));
    assert_eq!(get("gear.driver_teeth"), ParameterValue::Integer(30));
    assert_eq!(get("record"), ParameterValue::String(String::new()));
    assert_eq!(
        get("torque_steps.at_s"),
        ParameterValue::DoubleArray(vec![])
    );
    assert!(
        NODE_PARAMETERS
            .iter()
            .all(|p| p.description.contains("(default:"))
    );
}

#[test]
fn values_convert_both_ways_at_the_one_boundary() {
    let values = [
        ParameterValue::Boolean(true),
        ParameterValue::Integer(-3),
        ParameterValue::Double(0.5),
        ParameterValue::String("x".into()),
        ParameterValue::BooleanArray(vec![true]),
        ParameterValue::IntegerArray(vec![1, 2]),
        ParameterValue::DoubleArray(vec![1.5]),
        ParameterValue::StringArray(vec!["a".into()]),
    ];
    for v in values {
        assert_eq!(to_ros_value(&to_param_value(&v).unwrap()), v);
    }
    assert_eq!(to_param_value(&ParameterValue::NotSet), None);
    assert_eq!(to_param_value(&ParameterValue::ByteArray(vec![1])), None);
}

#[test]
fn params_files_apply_in_order_and_p_wins() {
    let dir = tempfile::tempdir().unwrap();
    let first = write(
        dir.path(),
        "a.yaml",
        "/**:\n  ros__parameters: {load_torque_nm: 70.0, imu_rate_hz: 500.0}\n",
    );
    let second = write(
        dir.path(),
        "b.yaml",
        "/gb/sim:\n  ros__parameters:\n    load_torque_nm: 80.0\n    crack_growth: {to_m: 0.001, duration_s: 10.0}\n/other/sim:\n  ros__parameters: {crack_depth_m: 0.002}\n",
    );
    let a = args(&[
        "-r",
        "__node:=sim",
        "-r",
        "__ns:=/gb",
        "--params-file",
        first.to_str().unwrap(),
        "--params-file",
        second.to_str().unwrap(),
        // An integer where a double is declared converts, as rcl's typing gives `0` for it.
        "-p",
        "crack_depth_m:=0",
        "-p",
        "vibration_batch_s:=0.02",
    ]);
    let setup = NodeSetup::from_ros_args(&a).unwrap();
    assert_eq!(setup.gearbox.operating.load_torque_nm, 80.0);
    assert_eq!(setup.node.topics.imu_rate_hz, 500.0);
    assert_eq!(setup.node.topics.vibration_batch_s, 0.02);
    assert_eq!(
        setup.gearbox.crack.depth_m, 0.0,
        "the other node's section does not apply"
    );
    assert_eq!(setup.node.crack_growth.to_m, 0.001);
    let schedule = setup.node.schedule(&setup.gearbox).unwrap();
    assert_eq!(schedule.crack_depth_m.value_at(5.0), 0.0005);
}

#[test]
fn start_up_errors_name_the_key_and_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "/**:\n  ros__parameters: {crack_depht_m: 0.001}\n",
            "crack_depht_m",
        ),
        (
            "/**:\n  ros__parameters: {realtime_factor: -2.0}\n",
            "realtime_factor",
        ),
        (
            "/**:\n  ros__parameters: {imu_rate_hz: 'fast'}\n",
            "imu_rate_hz",
        ),
        (
            "/**:\n  ros__parameters: {crack_depth_m: 0.0031}\n",
            "crack_depth_m",
        ),
        (
            "/**:\n  ros__parameters: {crack_growth: {to_m: 0.0035, duration_s: 5.0}}\n",
            "crack_growth.to_m",
        ),
        (
            "/**:\n  ros__parameters: {torque_steps: {at_s: [1.0, 2.0], torque_nm: [50.0]}}\n",
            "torque_steps.torque_nm",
        ),
        (
            "/**:\n  ros__parameters: {gear: {driver_teeth: 3}}\n",
            "gear",
        ),
    ];
    for (i, (text, key)) in cases.iter().enumerate() {
        let path = write(dir.path(), &format!("bad{i}.yaml"), text);
        let err = NodeSetup::from_ros_args(&args(&["--params-file", path.to_str().unwrap()]))
            .unwrap_err()
            .to_string();
        assert!(err.contains(key), "{err} names {key}");
        assert!(
            err.contains(&format!("bad{i}.yaml")),
            "{err} names the file"
        );
    }
    let missing = NodeSetup::from_ros_args(&args(&["--params-file", "/nonexistent/p.yaml"]))
        .unwrap_err()
        .to_string();
    assert!(missing.contains("/nonexistent/p.yaml"), "{missing}");
    let cli = NodeSetup::from_ros_args(&args(&["-p", "load_torque_nm:=-5.0"]))
        .unwrap_err()
        .to_string();
    assert!(
        cli.contains("load_torque_nm") && cli.contains("command line"),
        "{cli}"
    );
}

#[test]
fn operating_point_changes_at_run_time_geometry_does_not() {
    let mut setup = NodeSetup::default();
    assert_eq!(
        check_runtime_change(&mut setup, "crack_depth_m", &ParameterValue::Double(0.0012)),
        Ok(RuntimeChange::CrackDepth(0.0012))
    );
    assert_eq!(setup.gearbox.crack.depth_m, 0.0012);
    assert_eq!(
        check_runtime_change(&mut setup, "load_torque_nm", &ParameterValue::Double(80.0)),
        Ok(RuntimeChange::LoadTorque(80.0))
    );
    assert_eq!(
        check_runtime_change(
            &mut setup,
            "driver_speed_rpm",
            &ParameterValue::Double(1500.0)
        ),
        Ok(RuntimeChange::DriverSpeed(1500.0))
    );
    assert_eq!(
        check_runtime_change(
            &mut setup,
            "sensor.driver.noise_density_mps2_per_sqrt_hz",
            &ParameterValue::Double(1e-3)
        ),
        Ok(RuntimeChange::NoiseDensity(GearSide::Driver, 1e-3))
    );
    assert!(matches!(
        check_runtime_change(&mut setup, "diagnostics.fm4_warn", &ParameterValue::Double(4.0)),
        Ok(RuntimeChange::Thresholds(t)) if t.fm4_warn == 4.0
    ));
    for name in ENGINE_RUNTIME_PARAMETERS {
        assert!(
            NodeSetup::default()
                .parameter_specs()
                .iter()
                .any(|s| s.name == *name)
        );
    }

    let before = setup.clone();
    for (name, value, expect) in [
        (
            "gear.module_m",
            ParameterValue::Double(0.003),
            "cannot be changed at run time",
        ),
        (
            "gear.driver_teeth",
            ParameterValue::Integer(31),
            "cannot be changed at run time",
        ),
        (
            "crack_angle_deg",
            ParameterValue::Double(45.0),
            "cannot be changed at run time",
        ),
        (
            "realtime_factor",
            ParameterValue::Double(2.0),
            "cannot be changed at run time",
        ),
        (
            "crack_depth_m",
            ParameterValue::Double(f64::NAN),
            "crack_depth_m",
        ),
        (
            "crack_depth_m",
            ParameterValue::Double(f64::INFINITY),
            "crack_depth_m",
        ),
        (
            "crack_depth_m",
            ParameterValue::Double(-0.001),
            "crack_depth_m",
        ),
        // Beyond the severed-tooth limit (2.94 mm at 60 deg).
        (
            "crack_depth_m",
            ParameterValue::Double(0.003),
            "severs the tooth",
        ),
        (
            "load_torque_nm",
            ParameterValue::Double(1e7),
            "load_torque_nm",
        ),
        (
            "load_torque_nm",
            ParameterValue::String("heavy".into()),
            "load_torque_nm",
        ),
        (
            "diagnostics.fm4_warn",
            ParameterValue::Double(11.0),
            "fm4_warn",
        ),
        (
            "no_such_parameter",
            ParameterValue::Double(1.0),
            "not declared",
        ),
        (
            "crack_depth_m",
            ParameterValue::NotSet,
            "not a supported value",
        ),
    ] {
        let reason = check_runtime_change(&mut setup, name, &value).unwrap_err();
        assert!(reason.contains(expect), "{name} = {value:?}: {reason}");
        assert_eq!(setup, before, "a rejection keeps the last valid values");
    }
}

#[test]
fn torque_steps_and_crack_growth_make_the_schedule() {
    let mut setup = NodeSetup::default();
    for (name, value) in [
        ("torque_steps.at_s", ParamValue::DoubleArray(vec![1.0, 2.0])),
        (
            "torque_steps.torque_nm",
            ParamValue::IntegerArray(vec![90, 30]),
        ),
        ("crack_growth.to_m", ParamValue::Double(0.002)),
        ("crack_growth.start_s", ParamValue::Double(10.0)),
        ("crack_growth.duration_s", ParamValue::Double(100.0)),
    ] {
        setup
            .apply(
                name,
                &value,
                &gearbox_sim_core::config::ValueSource::CommandLine,
            )
            .unwrap();
    }
    setup
        .validate(&gearbox_sim_core::config::ValueSource::CommandLine)
        .unwrap();
    let s = setup.node.schedule(&setup.gearbox).unwrap();
    assert_eq!(s.load_torque_nm.value_at(0.5), 60.0);
    assert_eq!(s.load_torque_nm.value_at(1.0), 90.0);
    assert_eq!(s.load_torque_nm.value_at(2.5), 30.0);
    assert_eq!(s.crack_depth_m.value_at(5.0), 0.0);
    assert!((s.crack_depth_m.value_at(60.0) - 0.001).abs() < 1e-15);
    assert_eq!(s.crack_depth_m.value_at(500.0), 0.002);
}

#[test]
fn the_node_schedule_is_the_scenario_schedule() {
    // One builder: the node's `crack_growth.*` / `torque_steps.*` are a Scenario, and its
    // schedule is the one `simulate` gets from the same scenario.
    use gearbox_sim_core::config::ValueSource;
    use gearbox_sim_core::scenario::{CrackGrowth, Scenario, TorqueSteps};
    let mut setup = NodeSetup::default();
    for (name, value) in [
        ("torque_steps.at_s", ParamValue::DoubleArray(vec![0.0, 2.0])),
        (
            "torque_steps.torque_nm",
            ParamValue::DoubleArray(vec![90.0, 30.0]),
        ),
        ("crack_growth.to_m", ParamValue::Double(0.002)),
        ("crack_growth.duration_s", ParamValue::Double(100.0)),
    ] {
        setup
            .apply(name, &value, &ValueSource::CommandLine)
            .unwrap();
    }
    let scenario = Scenario {
        crack_growth: Some(CrackGrowth {
            to_m: 0.002,
            duration_s: 100.0,
            start_s: 0.0,
        }),
        torque_steps: TorqueSteps {
            at_s: vec![0.0, 2.0],
            torque_nm: vec![90.0, 30.0],
        },
        speed_ramp: None,
    };
    assert_eq!(setup.node.scenario(), scenario);
    assert_eq!(
        setup.node.schedule(&setup.gearbox).unwrap(),
        scenario
            .schedule(&setup.gearbox, &ValueSource::Configuration)
            .unwrap()
    );
    // A zero duration turns the growth off, but its fields are still checked.
    setup
        .apply(
            "crack_growth.duration_s",
            &ParamValue::Double(0.0),
            &ValueSource::CommandLine,
        )
        .unwrap();
    assert_eq!(setup.node.scenario().crack_growth, None);
    setup
        .apply(
            "crack_growth.to_m",
            &ParamValue::Double(-1.0),
            &ValueSource::CommandLine,
        )
        .unwrap();
    let err = setup.validate(&ValueSource::CommandLine).unwrap_err();
    assert!(err.to_string().contains("crack_growth.to_m"), "{err}");
    // Step instants before the first output sample are rejected by the scenario's rule.
    let mut setup = NodeSetup::default();
    for (name, value) in [
        ("torque_steps.at_s", ParamValue::DoubleArray(vec![-1.0])),
        (
            "torque_steps.torque_nm",
            ParamValue::DoubleArray(vec![50.0]),
        ),
    ] {
        setup
            .apply(name, &value, &ValueSource::CommandLine)
            .unwrap();
    }
    let err = setup.validate(&ValueSource::CommandLine).unwrap_err();
    assert!(err.to_string().contains("torque_steps.at_s"), "{err}");
}

/// The (namespace, params file) of every `<node>` of a launch file, read the way the peer test
/// reads them (attributes of one line each).
fn launch_nodes(path: &Path) -> Vec<(String, String, PathBuf)> {
    let text = std::fs::read_to_string(path).unwrap();
    let attr = |line: &str, name: &str| -> Option<String> {
        let start = line.find(&format!("{name}=\""))? + name.len() + 2;
        Some(line[start..start + line[start..].find('"')?].to_string())
    };
    let mut nodes = Vec::new();
    let mut current: Option<(String, String)> = None;
    for line in text.lines() {
        if line.trim_start().starts_with("<node ") {
            current = Some((
                attr(line, "name").unwrap(),
                attr(line, "namespace").unwrap(),
            ));
        }
        if line.trim_start().starts_with("<param from=")
            && let Some((name, ns)) = current.take()
        {
            let from = attr(line, "from")
                .unwrap()
                .replace("$(dirname)", path.parent().unwrap().to_str().unwrap());
            nodes.push((name, ns, PathBuf::from(from)));
        }
    }
    nodes
}

#[test]
fn every_launch_config_resolves_to_a_valid_setup() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../launch_configs");
    let mut depths = Vec::new();
    let mut files = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if !path.to_string_lossy().ends_with(".launch.xml") {
            continue;
        }
        files += 1;
        let nodes = launch_nodes(&path);
        assert!(!nodes.is_empty(), "{} has nodes", path.display());
        for (name, ns, params) in nodes {
            // What launch_ros runs: <exec> --ros-args -r __node:=.. -r __ns:=/.. --params-file ..
            let a = args(&[
                "-r",
                &format!("__node:={name}"),
                "-r",
                &format!("__ns:=/{ns}"),
                "--params-file",
                params.to_str().unwrap(),
            ]);
            let setup =
                NodeSetup::from_ros_args(&a).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_ne!(
                setup.node.topics.hardware_id, "gearbox_sim",
                "{ns}: own hardware_id"
            );
            depths.push((ns, setup.gearbox.crack.depth_m, setup));
        }
    }
    assert_eq!(files, 5);
    let depth = |ns: &str| depths.iter().find(|d| d.0 == ns).unwrap().1;
    assert_eq!(depth("fleet/gearbox_1"), 0.0);
    assert_eq!(depth("fleet/gearbox_2"), 0.0008);
    assert_eq!(depth("fleet/gearbox_3"), 0.0016);
    let cracked = depths
        .iter()
        .find(|d| d.2.node.topics.hardware_id.contains("cracked"))
        .unwrap();
    assert_eq!(cracked.1, 0.0012);
    let growth = depths
        .iter()
        .find(|d| d.2.node.crack_growth.duration_s > 0.0)
        .unwrap();
    assert_eq!(growth.2.node.crack_growth.to_m, 0.0025);
    let steps = depths
        .iter()
        .find(|d| !d.2.node.torque_steps.at_s.is_empty())
        .unwrap();
    let schedule = steps.2.node.schedule(&steps.2.gearbox).unwrap();
    assert_eq!(schedule.load_torque_nm.value_at(15.0), 90.0);
}

#[test]
fn params_files_are_typed_by_the_same_rcl_rules_as_p_values() {
    // rcl_yaml_param_parser (get_value): YAML 1.1 booleans such as `on`, and integers as C
    // strtoll reads them (hex), exactly as `-p` values are typed.
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "rcl.yaml",
        "/**:\n  ros__parameters:\n    sensor: {driven: {enabled: on}}\n    features: {window_revolutions: 0x10}\n    hardware_id: '42'\n",
    );
    let from_file =
        NodeSetup::from_ros_args(&args(&["--params-file", file.to_str().unwrap()])).unwrap();
    let from_p = NodeSetup::from_ros_args(&args(&[
        "-p",
        "sensor.driven.enabled:=on",
        "-p",
        "features.window_revolutions:=0x10",
        "-p",
        "hardware_id:='42'",
    ]))
    .unwrap();
    assert!(from_file.gearbox.sensors.driven.enabled);
    assert_eq!(from_file.gearbox.features.window_revolutions, 16);
    assert_eq!(from_file.node.topics.hardware_id, "42");
    assert_eq!(from_file, from_p);
}

/// The fault severities at run time: each accepted set hands the engine the whole validated
/// fault set; each rejection names the parameter and its value and leaves the setup as it was
/// (docs/node.md, "Parameters").
#[test]
fn fault_severities_are_set_at_run_time_and_bad_ones_are_named() {
    let mut setup = NodeSetup::default();
    let Ok(RuntimeChange::Faults(faults)) =
        check_runtime_change(&mut setup, "spall.depth_m", &ParameterValue::Double(2e-4))
    else {
        panic!("spall.depth_m is settable at run time");
    };
    assert_eq!(faults.spall.depth_m, 2e-4);
    assert_eq!(setup.gearbox.faults.spall.depth_m, 2e-4);
    let Ok(RuntimeChange::Faults(faults)) = check_runtime_change(
        &mut setup,
        "missing_tooth.tooth",
        &ParameterValue::Integer(4),
    ) else {
        panic!("missing_tooth.tooth is settable at run time");
    };
    assert_eq!(
        (faults.spall.depth_m, faults.missing_tooth.tooth),
        (2e-4, 4)
    );
    for name in [
        "spall.length_m",
        "spall.width_m",
        "pitting.count",
        "pitting.depth_m",
        "chip.length_m",
        "chip.width_m",
    ] {
        assert!(ENGINE_RUNTIME_PARAMETERS.contains(&name), "{name}");
    }

    let before = setup.clone();
    for (name, value, expect) in [
        // Deeper than the tooth is thick.
        (
            "spall.depth_m",
            ParameterValue::Double(0.01),
            "spall.depth_m = 0.01",
        ),
        (
            "spall.depth_m",
            ParameterValue::Double(f64::NAN),
            "spall.depth_m",
        ),
        // Past the base circle.
        (
            "chip.length_m",
            ParameterValue::Double(0.05),
            "chip.length_m = 0.05",
        ),
        (
            "missing_tooth.tooth",
            ParameterValue::Integer(99),
            "does not exist",
        ),
        // Tooth 0 of the driven gear carries the spall.
        (
            "missing_tooth.tooth",
            ParameterValue::Integer(0),
            "give each fault its own tooth",
        ),
        (
            "pitting.count",
            ParameterValue::String("many".into()),
            "pitting.count",
        ),
        (
            "spall.tooth",
            ParameterValue::Integer(3),
            "cannot be changed at run time",
        ),
        (
            "chip.gear",
            ParameterValue::String("driver".into()),
            "cannot be changed at run time",
        ),
    ] {
        let err = check_runtime_change(&mut setup, name, &value).unwrap_err();
        assert!(err.contains(expect), "{name}: {err}");
        assert_eq!(setup, before, "{name}: a rejected set changes nothing");
    }
}

/// The nuisances (docs/design/nuisances.md) are off by default in the node, taken at start-up
/// from `-p` or a params file (a bad one is refused, named), and fixed while it runs.
#[test]
fn nuisances_are_off_by_default_and_start_up_parameters() {
    let setup = NodeSetup::from_ros_args(&RosArgs::default()).unwrap();
    assert!(!setup.gearbox.nuisance.any_on());
    let mut setup = NodeSetup::from_ros_args(&args(&[
        "-p",
        "nuisance.speed_jitter.rms_fraction:=0.002",
        "-p",
        "nuisance.seed:=7",
    ]))
    .unwrap();
    assert_eq!(setup.gearbox.nuisance.speed_jitter.rms_fraction, 0.002);
    assert_eq!(setup.gearbox.nuisance.seed, 7);
    let err = check_runtime_change(
        &mut setup,
        "nuisance.load_noise.rms_fraction",
        &ParameterValue::Double(0.01),
    )
    .unwrap_err();
    assert!(err.contains("cannot be changed at run time"), "{err}");
    let err = NodeSetup::from_ros_args(&args(&["-p", "nuisance.load_noise.rms_fraction:=0.5"]))
        .unwrap_err()
        .to_string();
    assert!(err.contains("nuisance.load_noise.rms_fraction"), "{err}");
}
