//! The fault labels of a run: which faults, on which gear and tooth, how severe, in the run's
//! labels, in the labels table and on every row of the features table (docs/datasets.md,
//! "Fault labels").
//!
//! Oracle: the spec itself. Each group sets its faults through the sweep's axes, so the labels
//! must give back exactly those values (the defaults of `gearbox_sim params` for the fields
//! the spec leaves out), several faults at once included, and a healthy run must have none.

use std::collections::BTreeMap;

use arrow_array::{Array, Float64Array, Int64Array, RecordBatch, StringArray, UInt32Array};
use gearbox_sim_core::physics::GearSide;
use gearbox_sim_dataset::writer::{FAULT_COLUMNS, fault_kinds, features_parquet, labels_parquet};
use gearbox_sim_dataset::{DatasetSpec, RunOutput, plan_runs, run_config, simulate_run};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

const SPEC: &str = "
name: fault_labels
seed: 4
duration_s: 0.12
raw_windows: false
parameters:
  features.window_revolutions: 2
  simulation.settling_time_s: 0.02
groups:
  - label: healthy
    grid:
      crack_depth_m: [0.0]
  - label: spall_and_chip
    grid:
      spall.depth_m: [0.0003]
      spall.tooth: [3]
      chip.length_m: [0.001]
      chip.gear: [driver]
      chip.tooth: [7]
  - label: crack_and_pits
    grid:
      crack_depth_m: [0.001]
      pitting.count: [20]
      pitting.tooth: [5]
  - label: missing
    grid:
      missing_tooth.tooth: [2]
";

/// The spec's runs, simulated once for both tests.
fn runs() -> &'static [RunOutput] {
    static RUNS: std::sync::OnceLock<Vec<RunOutput>> = std::sync::OnceLock::new();
    RUNS.get_or_init(|| {
        let spec = DatasetSpec::parse(SPEC).unwrap();
        plan_runs(&spec)
            .iter()
            .map(|plan| {
                let config = run_config(&spec, plan).unwrap();
                simulate_run(&config, plan, spec.duration_s, false, None).unwrap()
            })
            .collect()
    })
}

/// The one batch of a Parquet table written by the dataset writer.
fn read(parquet: Vec<u8>) -> RecordBatch {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let path = std::env::temp_dir().join(format!(
        "gearbox_sim_fault_labels_{}_{}.parquet",
        std::process::id(),
        NEXT.fetch_add(1, std::sync::atomic::Ordering::SeqCst)
    ));
    std::fs::write(&path, parquet).unwrap();
    let file = std::fs::File::open(&path).unwrap();
    let reader = ParquetRecordBatchReaderBuilder::try_new(file)
        .unwrap()
        .build()
        .unwrap();
    std::fs::remove_file(&path).unwrap();
    let batches: Vec<RecordBatch> = reader.map(Result::unwrap).collect();
    assert_eq!(batches.len(), 1);
    batches.into_iter().next().unwrap()
}

/// Column `name` of row `row` as text, whatever its type.
fn cell(batch: &RecordBatch, name: &str, row: usize) -> String {
    let column = batch
        .column_by_name(name)
        .unwrap_or_else(|| panic!("no column {name}"));
    let any = column.as_any();
    if let Some(c) = any.downcast_ref::<StringArray>() {
        c.value(row).to_string()
    } else if let Some(c) = any.downcast_ref::<Int64Array>() {
        c.value(row).to_string()
    } else if let Some(c) = any.downcast_ref::<UInt32Array>() {
        c.value(row).to_string()
    } else if let Some(c) = any.downcast_ref::<Float64Array>() {
        format!("{:e}", c.value(row))
    } else {
        panic!("column {name}: unexpected type {:?}", column.data_type())
    }
}

#[test]
fn labels_name_every_fault_its_gear_tooth_and_severity() {
    let runs = runs();
    let by_label: BTreeMap<&str, &RunOutput> =
        runs.iter().map(|r| (r.labels.label.as_str(), r)).collect();

    let healthy = &by_label["healthy"].labels;
    assert!(healthy.faults.is_empty(), "{:?}", healthy.faults);
    assert_eq!(fault_kinds(healthy), "none");

    let both = &by_label["spall_and_chip"].labels;
    assert_eq!(fault_kinds(both), "spall+chip");
    let spall = both.faults.iter().find(|f| f.kind == "spall").unwrap();
    assert_eq!((spall.gear, spall.tooth), (GearSide::Driven, Some(3)));
    // The spec's depth; length and width are the defaults (1 mm, 5 mm).
    assert_eq!(
        (spall.depth_m, spall.length_m, spall.width_m),
        (3e-4, 1e-3, 5e-3)
    );
    let chip = both.faults.iter().find(|f| f.kind == "chip").unwrap();
    assert_eq!((chip.gear, chip.tooth), (GearSide::Driver, Some(7)));
    assert_eq!((chip.length_m, chip.width_m), (1e-3, 10e-3));

    let pitted = &by_label["crack_and_pits"].labels;
    assert_eq!(fault_kinds(pitted), "crack+pitting");
    let crack = &pitted.faults[0];
    assert_eq!(
        (crack.kind, crack.gear, crack.tooth, crack.depth_m),
        ("crack", GearSide::Driven, Some(0), 1e-3)
    );
    let pits = pitted.faults.iter().find(|f| f.kind == "pitting").unwrap();
    assert_eq!((pits.tooth, pits.count, pits.depth_m), (Some(5), 20, 1e-4));

    let missing = &by_label["missing"].labels;
    assert_eq!(fault_kinds(missing), "missing_tooth");
    assert_eq!(missing.faults[0].tooth, Some(2));
}

#[test]
fn the_labels_and_features_tables_carry_the_fault_columns() {
    let runs = runs();
    for run in runs {
        let labels = read(labels_parquet(run).unwrap());
        let features = read(features_parquet(run).unwrap());
        assert!(features.num_rows() > 0, "{}: no window", run.labels.label);
        for (kind, fields) in FAULT_COLUMNS {
            let fault = run.labels.faults.iter().find(|f| f.kind == *kind);
            let gear = fault.map_or("none", |f| f.gear.as_str());
            let tooth = fault.and_then(|f| f.tooth).map_or(-1, i64::from);
            for table in [&labels, &features] {
                for row in 0..table.num_rows() {
                    assert_eq!(cell(table, &format!("{kind}_gear"), row), gear);
                    assert_eq!(
                        cell(table, &format!("{kind}_tooth"), row),
                        tooth.to_string()
                    );
                    assert_eq!(cell(table, "fault_kinds", row), fault_kinds(&run.labels));
                    assert_eq!(
                        cell(table, "fault_count", row),
                        run.labels.faults.len().to_string()
                    );
                    for (column, _) in fields.iter() {
                        let value = cell(table, column, row);
                        if fault.is_none() {
                            assert!(value == "0" || value == "0e0", "{column}: {value}");
                        }
                    }
                }
            }
        }
    }
    // Spot values, as a pandas user reads them.
    let both = runs
        .iter()
        .find(|r| r.labels.label == "spall_and_chip")
        .unwrap();
    let labels = read(labels_parquet(both).unwrap());
    assert_eq!(cell(&labels, "spall_depth_m", 0), "3e-4");
    assert_eq!(cell(&labels, "chip_length_m", 0), "1e-3");
    assert_eq!(cell(&labels, "chip_gear", 0), "driver");
    let pitted = runs
        .iter()
        .find(|r| r.labels.label == "crack_and_pits")
        .unwrap();
    let labels = read(labels_parquet(pitted).unwrap());
    assert_eq!(cell(&labels, "pitting_count", 0), "20");
    assert_eq!(cell(&labels, "crack_depth_m", 0), "1e-3");
}
