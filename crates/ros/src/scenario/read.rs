//! Reading a bench run's bag back for scoring: the ground truth's crack depth over time and
//! each watched output's levels, on the run's simulated time axis.
//!
//! Times: a truth sample is at its header stamp, a watched message at its log time (the
//! simulated instant the bench received it), both minus the run's epoch.

use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use crate::msgs::RosType;
use crate::msgs::from_cdr;
use crate::msgs::gearbox_sim::GearboxState;
use crate::scenario::watch::WatchedMessage;
use gearbox_sim_core::scenario::bench::RunRecord;
use gearbox_sim_core::scenario::score::{Observation, TruthSample};

/// Why a bench bag could not be read.
#[derive(Debug, thiserror::Error)]
pub enum BenchBagError {
    /// A file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The directory holds no MCAP file.
    #[error("{0}: no .mcap file (not a bag directory?)")]
    NoMcap(PathBuf),
    /// An MCAP file could not be read to its end.
    #[error("{path}: MCAP: {reason} (try `gearbox_sim bag repair`)")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// The reader's message.
        reason: String,
    },
    /// A message did not decode.
    #[error("{path}: {reason}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// What failed.
        reason: String,
    },
    /// The bag has no ground truth.
    #[error("{0}: no gearbox_sim/msg/GearboxState (ground truth) messages")]
    NoTruth(PathBuf),
}

/// What the scorer reads from a bench bag.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RecordedRun {
    /// The ground truth, by time.
    pub truth: Vec<TruthSample>,
    /// Per watched output (in the record's order), its reports by time.
    pub outputs: Vec<Vec<Observation>>,
}

/// The MCAP files of a bag directory in their order (`<name>_<n>.mcap` by `n`).
fn mcap_files(dir: &Path) -> Result<Vec<PathBuf>, BenchBagError> {
    let entries = std::fs::read_dir(dir).map_err(|source| BenchBagError::Io {
        path: dir.to_owned(),
        source,
    })?;
    let mut files: Vec<(u64, PathBuf)> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .map(|p| {
            let index = p
                .file_stem()
                .and_then(|s| s.to_str())
                .and_then(|s| s.rsplit('_').next())
                .and_then(|n| n.parse().ok())
                .unwrap_or(0);
            (index, p)
        })
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(BenchBagError::NoMcap(dir.to_owned()));
    }
    Ok(files.into_iter().map(|(_, p)| p).collect())
}

/// Reads the truth and the watched outputs of `record` from the bag in `dir`.
pub fn read_run(dir: &Path, record: &RunRecord) -> Result<RecordedRun, BenchBagError> {
    let mut run = RecordedRun {
        truth: Vec::new(),
        outputs: vec![Vec::new(); record.watch.len()],
    };
    let epoch = record.epoch_ns;
    let seconds = |ns: i64| (ns - epoch) as f64 * 1e-9;
    for path in mcap_files(dir)? {
        let file = File::open(&path).map_err(|source| BenchBagError::Io {
            path: path.clone(),
            source,
        })?;
        for item in mcap::io::MessageReader::new(BufReader::new(file)) {
            let message = item.map_err(|e| BenchBagError::Mcap {
                path: path.clone(),
                reason: e.to_string(),
            })?;
            let channel = &message.channel;
            let type_name = channel.schema.as_ref().map(|s| s.name.as_str());
            let decode_error = |reason: String| BenchBagError::Decode {
                path: path.clone(),
                reason: format!("topic {}: {reason}", channel.topic),
            };
            if type_name == Some(GearboxState::TYPE_NAME) {
                let state: GearboxState =
                    from_cdr(&message.data).map_err(|e| decode_error(e.to_string()))?;
                let stamp = &state.header.stamp;
                let ns = i64::from(stamp.sec) * 1_000_000_000 + i64::from(stamp.nanosec);
                run.truth.push(TruthSample {
                    time_s: seconds(ns),
                    crack_depth_m: state.crack_depth_m,
                });
            }
            for (i, watch) in record.watch.iter().enumerate() {
                if channel.topic != watch.topic || type_name != Some(watch.kind.type_name()) {
                    continue;
                }
                let decoded = WatchedMessage::decode(&watch.kind, &channel.topic, &message.data)
                    .map_err(|e| decode_error(e.reason))?;
                if let Some(level) = decoded.level(&watch.kind, &record.bench_node) {
                    run.outputs[i].push(Observation {
                        time_s: seconds(message.log_time as i64),
                        level,
                    });
                }
            }
        }
    }
    if run.truth.is_empty() {
        return Err(BenchBagError::NoTruth(dir.to_owned()));
    }
    run.truth.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    for output in &mut run.outputs {
        output.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    }
    Ok(run)
}
