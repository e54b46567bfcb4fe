//! Labelled datasets for fault-diagnosis ML: a sweep over crack depth, angle and gear, load,
//! speed, sensor preset and noise seed, each run simulated for a set duration and written as
//! Parquet tables (features with labels, raw windows, labels) plus a manifest.
//!
//! Layers: [`spec`] parses the YAML spec, [`sweep`] expands it into runs (pure: seeds derive
//! from the spec seed and the run index), [`run`] simulates one run (pure), [`writer`] encodes
//! its tables as Parquet bytes, [`manifest`] owns the directory (temporary names, renames,
//! records, manifest). [`execute`] runs a shard of the sweep on a pool of threads
//! ([`gearbox_sim_core::parallel`]).
//!
//! Determinism: a run's files depend only on the spec and its index, whatever `jobs` and
//! however sharded.

pub mod bag;
pub mod manifest;
pub mod nuisance;
pub mod run;
pub mod spec;
pub mod sweep;
pub mod writer;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use gearbox_sim_core::sim::{Block, Gearbox};

pub use bag::dataset_bag_writer;
pub use manifest::{DatasetDir, Manifest, RunRecord};
pub use run::{FeatureRow, RawWindow, RunLabels, RunOutput, simulate_run};
pub use spec::{DatasetSpec, Draw, GroupSpec};
pub use sweep::{RunPlan, Shard, plan_run, plan_runs, run_config};

/// Errors of the dataset generator; each names the key, run or file concerned.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// The spec is invalid at `key`.
    #[error("dataset spec: `{key}`: {reason}")]
    Spec {
        /// The key path, e.g. `groups[1].grid.crack_depth_m`.
        key: String,
        /// Why.
        reason: String,
    },
    /// A run's configuration is invalid.
    #[error("dataset spec: run {run}: `{key}`: {reason}")]
    RunConfig {
        /// Run index.
        run: u64,
        /// The key (and value) that caused it.
        key: String,
        /// Why.
        reason: String,
    },
    /// `--shard` is malformed.
    #[error("--shard {value}: {reason}")]
    Shard {
        /// The value given.
        value: String,
        /// Why.
        reason: String,
    },
    /// The output directory holds another spec.
    #[error(
        "{path}: the directory holds another spec (sha256 {existing_sha256}, given {given_sha256}); use a new --out"
    )]
    SpecMismatch {
        /// The existing `spec.yaml`.
        path: PathBuf,
        /// Its hash.
        existing_sha256: String,
        /// The given spec's hash.
        given_sha256: String,
    },
    /// The engine failed on a run.
    #[error("run {run}: {source}")]
    Engine {
        /// Run index.
        run: u64,
        /// The cause.
        source: gearbox_sim_core::sim::SimError,
    },
    /// The raw samples of a window were not all there (an engine invariant broke).
    #[error("run {run}: sensor {side}: raw samples of window {window} are missing")]
    WindowMismatch {
        /// Run index.
        run: u64,
        /// Sensor side.
        side: &'static str,
        /// Window index.
        window: u32,
    },
    /// A table could not be encoded.
    #[error("{table} table: {reason}")]
    Parquet {
        /// Which table.
        table: &'static str,
        /// Why.
        reason: String,
    },
    /// A run's bag could not be written.
    #[error("run {run}: bag: {source}")]
    Bag {
        /// Run index.
        run: u64,
        /// The cause.
        source: gearbox_sim_ros::recording::BagError,
    },
    /// A run record is unreadable.
    #[error("{path}: unreadable run record: {reason}")]
    Record {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// A file operation failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

impl DatasetError {
    /// Whether the user has to fix the spec or the command line (exit code 2).
    pub fn is_usage(&self) -> bool {
        matches!(
            self,
            DatasetError::Spec { .. }
                | DatasetError::RunConfig { .. }
                | DatasetError::Shard { .. }
                | DatasetError::SpecMismatch { .. }
        )
    }
}

/// Records a run's engine blocks as it is simulated (a rosbag per run, [`bag`]); a trait so
/// that [`execute`] and its tests can run without bags.
pub trait BlockRecorder {
    /// Records one block (called with every block of the run, in order).
    fn push(&mut self, block: &Block, engine: &Gearbox) -> Result<(), DatasetError>;
    /// Closes the recording; returns the files written (relative to its directory) with
    /// their SHA-256.
    fn finish(self: Box<Self>) -> Result<BTreeMap<String, String>, DatasetError>;
}

/// Opens the recorder of a run in a directory, for the engine just built.
pub type BagHook<'a> = &'a (
        dyn Fn(
    &RunPlan,
    &gearbox_sim_core::config::GearboxConfig,
    &Gearbox,
    &std::path::Path,
) -> Result<Box<dyn BlockRecorder>, DatasetError>
            + Sync
    );

/// What [`execute`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExecuteSummary {
    /// Runs of this shard.
    pub shard_runs: u64,
    /// Runs found complete and skipped.
    pub skipped: u64,
    /// Runs simulated now.
    pub completed: u64,
    /// Simulated seconds of the runs simulated now.
    pub simulated_s: f64,
    /// Bytes written by the runs simulated now.
    pub bytes: u64,
    /// The manifest, if the whole spec is now complete.
    pub manifest: Option<Manifest>,
}

/// Options of [`execute`].
pub struct ExecuteOptions<'a> {
    /// Worker threads (at least 1).
    pub jobs: usize,
    /// Which runs.
    pub shard: Shard,
    /// Called after each run completes, with (runs done now, runs to do now).
    pub on_run: &'a (dyn Fn(u64, u64) + Sync),
    /// Writes a run's bag when the spec asks for bags.
    pub bag: Option<BagHook<'a>>,
}

/// Plans and validates every run of `shard` (before any file is touched).
pub fn plan_shard(
    spec: &DatasetSpec,
    shard: Shard,
) -> Result<Vec<(RunPlan, gearbox_sim_core::config::GearboxConfig)>, DatasetError> {
    (0..spec.run_count())
        .filter(|i| shard.contains(*i))
        .map(|index| {
            let plan = plan_run(spec, index).expect("index below run_count");
            let config = run_config(spec, &plan)?;
            Ok((plan, config))
        })
        .collect()
}

/// Validates every run of the shard, then simulates those not yet complete on `jobs` threads,
/// writing each into `dir`; writes the manifest if the whole spec is then complete.
pub fn execute(
    spec: &DatasetSpec,
    spec_text: &str,
    dir: &DatasetDir,
    options: &ExecuteOptions<'_>,
) -> Result<ExecuteSummary, DatasetError> {
    let mut todo = Vec::new();
    let mut summary = ExecuteSummary::default();
    // Every configuration is checked before any work starts.
    for (plan, config) in plan_shard(spec, options.shard)? {
        summary.shard_runs += 1;
        if dir.completed(plan.index)?.is_some() {
            summary.skipped += 1;
        } else {
            todo.push((plan, config));
        }
    }
    if spec.bags && options.bag.is_none() {
        return Err(DatasetError::Spec {
            key: "bags".into(),
            reason: "this build cannot write bags per run".into(),
        });
    }
    let done = AtomicUsize::new(0);
    let total = todo.len() as u64;
    (options.on_run)(0, total);
    // The ordered map reports the error of the lowest run index, so that the message does not
    // depend on timing.
    let records = gearbox_sim_core::parallel::try_map(todo.len(), options.jobs, |i| {
        let (plan, config) = &todo[i];
        let result = one_run(spec, dir, plan, config, options.bag);
        let finished = done.fetch_add(1, Ordering::Relaxed) as u64 + 1;
        (options.on_run)(finished, total);
        result
    })?;
    for record in records {
        summary.completed += 1;
        summary.simulated_s += record.simulated_s;
        summary.bytes += record.bytes;
    }
    summary.manifest = dir.write_manifest_if_complete(spec, spec_text)?;
    Ok(summary)
}

fn one_run(
    spec: &DatasetSpec,
    dir: &DatasetDir,
    plan: &RunPlan,
    config: &gearbox_sim_core::config::GearboxConfig,
    bag: Option<BagHook<'_>>,
) -> Result<RunRecord, DatasetError> {
    let mut extra = BTreeMap::new();
    let relative = DatasetDir::bag_dir(plan.index);
    let bag_dir = dir.root().join(&relative);
    let mut open_recorder = |engine: &Gearbox| -> Result<Box<dyn BlockRecorder>, DatasetError> {
        let hook = bag.expect("checked before the runs start");
        // A bag left by an interrupted attempt is redone.
        if bag_dir.exists() {
            std::fs::remove_dir_all(&bag_dir).map_err(|source| DatasetError::Io {
                path: bag_dir.clone(),
                source,
            })?;
        }
        hook(plan, config, engine, &bag_dir)
    };
    let recorder: Option<run::RecorderFactory<'_>> = if spec.bags {
        Some(&mut open_recorder)
    } else {
        None
    };
    let mut output = simulate_run(config, plan, spec.duration_s, spec.raw_windows, recorder)?;
    // One schema for every run of a spec that names nuisances (also where a run draws none).
    if output.labels.nuisance.is_none() && nuisance::spec_has_nuisances(spec) {
        output.labels.nuisance = Some(nuisance::labels(config, output.labels.duration_s));
    }
    for (file, hash) in &output.recorded_files {
        extra.insert(format!("{relative}/{file}"), hash.clone());
    }
    let mut tables = vec![("features", writer::features_parquet(&output)?)];
    if spec.raw_windows {
        tables.push(("raw", writer::raw_parquet(&output)?));
    }
    tables.push(("labels", writer::labels_parquet(&output)?));
    dir.write_run(
        plan,
        &tables,
        extra,
        (
            output.features.len() as u64,
            output.raw.len() as u64,
            output.labels.duration_s,
        ),
    )
}
