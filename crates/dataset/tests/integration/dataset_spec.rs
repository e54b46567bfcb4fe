//! The dataset spec and its expansion into runs: errors name the key, grids expand in
//! row-major order, each run depends only on the spec and its index, shards partition the runs.
//!
//! Oracles: the Cartesian product (the run count is the product of the grid sizes times
//! `repeats`), and the defining property of the sharding used by Kubernetes Indexed Jobs and
//! Slurm arrays here (run i belongs to shard i mod N): the shards are disjoint and cover all.

use gearbox_sim_core::config::ParamValue;
use gearbox_sim_dataset::{DatasetError, DatasetSpec, Shard, plan_run, plan_runs, run_config};

const SPEC: &str = "
name: t
seed: 11
duration_s: 0.5
parameters:
  features.window_revolutions: 4
groups:
  - label: healthy
    repeats: 3
    grid:
      crack_depth_m: [0.0]
      load_torque_nm: [40.0, 60.0, 80.0]
      sensor: [adxl1002, ideal]
    random:
      crack_angle_deg: {uniform: [45.0, 75.0]}
  - label: cracked
    grid:
      crack_depth_m: [0.001, 0.002]
      noise_seed: [5]
    random:
      crack_gear: {choice: [driver, driven]}
      driver_speed_rpm: {uniform_int: [1000, 2000]}
";

fn spec_error(text: &str) -> (String, String) {
    match DatasetSpec::parse(text) {
        Err(DatasetError::Spec { key, reason }) => (key, reason),
        other => panic!("expected a spec error, got {other:?}"),
    }
}

#[test]
fn run_count_is_the_grid_product_times_repeats() {
    let spec = DatasetSpec::parse(SPEC).unwrap();
    assert_eq!(spec.groups[0].run_count(), 3 * 2 * 3);
    assert_eq!(spec.groups[1].run_count(), 2);
    assert_eq!(spec.run_count(), 20);
    assert_eq!(plan_runs(&spec).len(), 20);
    assert!(plan_run(&spec, 20).is_none());
}

#[test]
fn grid_is_row_major_with_repeats_innermost() {
    let spec = DatasetSpec::parse(SPEC).unwrap();
    let runs = plan_runs(&spec);
    let value = |run: usize, axis: &str| {
        runs[run]
            .settings
            .iter()
            .find(|(a, _)| a == axis)
            .map(|(_, v)| v.clone())
            .unwrap()
    };
    // Runs 0..3 repeat grid point (0, 40, adxl1002); the last axis varies fastest.
    for r in 0..3 {
        assert_eq!(value(r, "load_torque_nm"), ParamValue::Double(40.0));
        assert_eq!(value(r, "sensor"), ParamValue::String("adxl1002".into()));
    }
    assert_eq!(value(3, "sensor"), ParamValue::String("ideal".into()));
    assert_eq!(value(6, "load_torque_nm"), ParamValue::Double(60.0));
    assert_eq!(value(17, "load_torque_nm"), ParamValue::Double(80.0));
    assert_eq!(runs[18].label, "cracked");
    assert_eq!(value(19, "crack_depth_m"), ParamValue::Double(0.002));
    // Repeats of one grid point draw different random values.
    assert_ne!(value(0, "crack_angle_deg"), value(1, "crack_angle_deg"));
    let angle = value(0, "crack_angle_deg").as_f64().unwrap();
    assert!((45.0..75.0).contains(&angle));
}

#[test]
fn a_run_depends_only_on_the_spec_and_its_index() {
    let spec = DatasetSpec::parse(SPEC).unwrap();
    let all = plan_runs(&spec);
    for index in [0u64, 7, 19] {
        assert_eq!(plan_run(&spec, index).unwrap(), all[index as usize]);
    }
    // Another spec seed changes the draws, not the grid.
    let other = DatasetSpec::parse(&SPEC.replace("seed: 11", "seed: 12")).unwrap();
    let a = &all[0];
    let b = plan_run(&other, 0).unwrap();
    assert_ne!(a.run_seed, b.run_seed);
    assert_eq!(a.settings[..3], b.settings[..3]);
    // Seeds differ between runs.
    let mut seeds: Vec<u64> = all.iter().map(|r| r.run_seed).collect();
    seeds.sort_unstable();
    seeds.dedup();
    assert_eq!(seeds.len(), all.len());
}

#[test]
fn a_noise_seed_axis_sets_the_sensor_seed() {
    let spec = DatasetSpec::parse(SPEC).unwrap();
    let run = plan_run(&spec, 18).unwrap();
    assert_eq!(run.noise_seed, 5);
    let config = run_config(&spec, &run).unwrap();
    assert_eq!(config.sensors.seed, 5);
    assert_eq!(config.crack.depth_m, 0.001);
    assert_eq!(config.features.window_revolutions, 4);
    let speed = config.operating.driver_speed_rpm;
    assert!((1000.0..=2000.0).contains(&speed) && speed.fract() == 0.0);
    let preset = run_config(&spec, &plan_run(&spec, 3).unwrap()).unwrap();
    assert_eq!(preset.sensors.driver.preset.to_string(), "ideal");
}

#[test]
fn shards_are_disjoint_and_cover_every_run() {
    for count in 1..=5u64 {
        let shards: Vec<Shard> = (0..count)
            .map(|k| Shard::parse(&format!("{k}/{count}")).unwrap())
            .collect();
        for run in 0..50u64 {
            let owners = shards.iter().filter(|s| s.contains(run)).count();
            assert_eq!(owners, 1, "run {run} with {count} shards");
        }
    }
    for bad in ["2/2", "1", "a/3", "0/0", "-1/2"] {
        assert!(
            matches!(Shard::parse(bad), Err(DatasetError::Shard { .. })),
            "{bad}"
        );
    }
}

#[test]
fn errors_name_the_offending_key() {
    let cases = [
        ("groups: []\n", "groups", "at least one"),
        ("seed: 1\n", "groups", "missing"),
        ("duration_s: -1\ngroups: [{}]\n", "duration_s", "(0, 86400]"),
        ("colour: red\ngroups: [{}]\n", "colour", "unknown key"),
        (
            "groups:\n  - grid: {crack_dept_m: [0.0]}\n",
            "groups[0].grid.crack_dept_m",
            "did you mean `crack_depth_m`",
        ),
        (
            "groups:\n  - {}\n  - random: {crack_angle_deg: {uniform: [50, 40]}}\n",
            "groups[1].random.crack_angle_deg.uniform",
            "low < high",
        ),
        (
            "groups:\n  - random: {crack_angle_deg: {gauss: [50, 40]}}\n",
            "groups[0].random.crack_angle_deg.gauss",
            "unknown draw",
        ),
        (
            "groups:\n  - repeats: 0\n",
            "groups[0].repeats",
            "integer >= 1",
        ),
        (
            "groups:\n  - grid: {crack_depth_m: []}\n",
            "groups[0].grid.crack_depth_m",
            "at least one value",
        ),
        (
            "parameters: {sensor: ideal}\ngroups: [{}]\n",
            "parameters.sensor",
            "",
        ),
    ];
    for (text, key, reason) in cases {
        let (got_key, got_reason) = spec_error(text);
        assert_eq!(got_key, key, "{text}");
        assert!(got_reason.contains(reason), "{text}: {got_reason}");
    }
}

#[test]
fn run_configurations_are_validated_with_the_run_and_key() {
    // 3.5 mm severs the tooth of the seed pair (limit 2.94 mm): rejected for run 1.
    let spec = DatasetSpec::parse("groups:\n  - grid: {crack_depth_m: [0.001, 0.0035]}\n").unwrap();
    assert!(run_config(&spec, &plan_run(&spec, 0).unwrap()).is_ok());
    match run_config(&spec, &plan_run(&spec, 1).unwrap()) {
        Err(DatasetError::RunConfig { run, key, .. }) => {
            assert_eq!(run, 1);
            assert!(key.contains("groups[0].crack_depth_m"), "{key}");
        }
        other => panic!("expected a run error, got {other:?}"),
    }
    let spec = DatasetSpec::parse("groups:\n  - grid: {sensor: [adxl999]}\n").unwrap();
    assert!(matches!(
        run_config(&spec, &plan_run(&spec, 0).unwrap()),
        Err(DatasetError::RunConfig { key, .. }) if key.contains("sensor")
    ));
}

#[test]
fn the_default_spec_is_class_balanced_and_valid() {
    // The imbalance the seed paper (Sec. 1) says synthetic data should fix: every class of
    // launch_configs/dataset_balanced.yaml has the same number of runs, and every run's
    // configuration is valid (crack depths below the severed-tooth limit, known presets).
    let text = include_str!("../../../../launch_configs/dataset_balanced.yaml");
    let spec = DatasetSpec::parse(text).unwrap();
    let mut per_label = std::collections::BTreeMap::new();
    for run in plan_runs(&spec) {
        run_config(&spec, &run).unwrap();
        *per_label.entry(run.label.clone()).or_insert(0u64) += 1;
    }
    assert!(per_label.len() >= 4, "{per_label:?}");
    assert!(per_label.contains_key("healthy"));
    let counts: Vec<u64> = per_label.values().copied().collect();
    assert!(counts.iter().all(|&c| c == counts[0]), "{per_label:?}");
}

#[test]
fn the_readme_example_spec_is_valid() {
    // The example of docs/datasets.md ("The spec") must stay a valid spec.
    let readme = include_str!("../../../../docs/datasets.md");
    let section = &readme[readme.find("## The spec").unwrap()..];
    let start = section.find("```yaml\n").unwrap() + "```yaml\n".len();
    let text = &section[start..start + section[start..].find("```").unwrap()];
    let spec = DatasetSpec::parse(text).unwrap();
    assert_eq!(spec.run_count(), 3 * 2 * 3 + 2 * 6);
    for run in plan_runs(&spec) {
        let config = run_config(&spec, &run).unwrap();
        assert!(config.sensors.driven.enabled);
    }
}

#[test]
fn a_fixed_seed_parameter_gives_every_run_the_same_noise_seed() {
    let spec = DatasetSpec::parse("parameters: {seed: 42}\ngroups:\n  - repeats: 3\n").unwrap();
    for run in plan_runs(&spec) {
        assert_eq!(run.noise_seed, 42);
        assert_eq!(run_config(&spec, &run).unwrap().sensors.seed, 42);
    }
}

#[test]
fn the_multi_fault_spec_is_class_balanced_and_valid() {
    // launch_configs/dataset_faults.yaml: seven classes (healthy, crack, the four tooth faults
    // and the eccentricity of docs/design/faults.md) with the same number of runs; every run's
    // configuration is valid (each fault fits on its tooth) and carries exactly its class's
    // fault.
    let text = include_str!("../../../../launch_configs/dataset_faults.yaml");
    let spec = DatasetSpec::parse(text).unwrap();
    let mut per_label = std::collections::BTreeMap::new();
    for run in plan_runs(&spec) {
        let config = run_config(&spec, &run).unwrap();
        let mut active: Vec<&str> = config.faults.active().iter().map(|a| a.0).collect();
        if config.crack.depth_m > 0.0 {
            active.push("crack");
        }
        if !config.faults.eccentricity.is_zero() {
            active.push("eccentricity");
        }
        let expected: Vec<&str> = match run.label.as_str() {
            "healthy" => vec![],
            label => vec![label],
        };
        assert_eq!(active, expected, "run {} ({})", run.index, run.label);
        *per_label.entry(run.label.clone()).or_insert(0u64) += 1;
    }
    assert_eq!(per_label.len(), 7, "{per_label:?}");
    let counts: Vec<u64> = per_label.values().copied().collect();
    assert!(counts.iter().all(|&c| c == counts[0]), "{per_label:?}");
}

#[test]
fn the_multi_fault_spec_turns_the_nuisances_on_with_a_seed_per_run() {
    // docs/design/nuisances.md: every run of the shipped multi-fault spec has its speed, load
    // and sensor nuisances on, each run its own nuisance seed (derived from its run seed), and
    // the plan of a run is the same each time (reruns are identical).
    let text = include_str!("../../../../launch_configs/dataset_faults.yaml");
    let spec = DatasetSpec::parse(text).unwrap();
    assert!(gearbox_sim_dataset::nuisance::spec_has_nuisances(&spec));
    let mut seeds = std::collections::BTreeSet::new();
    for run in plan_runs(&spec) {
        let config = run_config(&spec, &run).unwrap();
        let n = &config.nuisance;
        assert!(n.speed_drift.rms_fraction > 0.0 && n.speed_jitter.rms_fraction > 0.0);
        assert!(n.load_noise.rms_fraction > 0.0 && !n.load_ripple.orders.is_empty());
        assert!(n.driver_sensor.gain_sigma > 0.0 && n.driven_sensor.gain_sigma > 0.0);
        assert_eq!(n.seed, run.run_seed >> 1);
        assert_eq!(run_config(&spec, &run).unwrap(), config);
        seeds.insert(n.seed);
    }
    assert_eq!(seeds.len() as u64, spec.run_count());
}
