//! rosbag2 recording: bag directories holding one MCAP file, or several for a split bag
//! (profile `ros2`, CDR payloads, one `ros2msg` schema per type), plus `metadata.yaml`, and
//! repair of a bag whose writer was killed.
//!
//! Conventions:
//! - Times are nanoseconds given by the caller (sim or wall time, the caller decides);
//!   nothing here reads a clock, so the same messages give a byte-identical file.
//! - Chunks are bounded by the span of log times they cover and by their uncompressed size;
//!   each finished chunk is handed to the OS at once, so a writer killed mid-run loses at
//!   most the chunk it was filling ([`repair`] restores the rest).
//! - Formats follow rosbag2 Jazzy (`rosbag2_storage_mcap`, `rosbag2_storage/yaml.hpp`).

pub mod metadata;
pub mod qos;
mod repair;
pub mod split;
pub mod topic_bag;
pub mod topic_recorder;
mod writer;

use std::path::PathBuf;

pub use metadata::{BagFileInfo, BagMetadata, MetadataVersion, TopicInfo};
pub use qos::{Durability, History, QosProfile, Reliability};
pub use repair::{FileRepair, RepairReport, RepairedFile, repair, repair_with};
pub use split::SplitConfig;
pub use topic_bag::{TopicBag, TopicBagLayout};
pub use topic_recorder::{RecorderError, TopicRecorder, offline_topic_settings};
pub use writer::{BagConfig, BagSummary, BagWriter, ChunkCompression, RawTopic, RawTopicId, Topic};

use crate::msgs::{CdrError, DefinitionError};

/// Errors of bag writing and repair; each names the file or field concerned.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    /// A configuration field is out of range.
    #[error("invalid BagConfig.{field} = {value}: {reason}")]
    InvalidConfig {
        field: &'static str,
        value: String,
        reason: &'static str,
    },
    /// The bag directory exists and is not empty.
    #[error("{path}: bag directory exists and is not empty")]
    DirectoryNotEmpty { path: PathBuf },
    /// A file operation failed.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The MCAP library failed on a file.
    #[error("{path}: MCAP: {source}")]
    Mcap {
        path: PathBuf,
        source: mcap::McapError,
    },
    /// A topic name is not a valid absolute ROS name.
    #[error("topic name {topic:?}: {reason}")]
    BadTopicName { topic: String, reason: &'static str },
    /// The topic was already added.
    #[error("topic {topic:?} added twice")]
    DuplicateTopic { topic: String },
    /// A topic id does not belong to this writer.
    #[error("topic id {id} is unknown to this writer")]
    UnknownTopic { id: usize },
    /// A type definition or hash could not be produced.
    #[error("type {type_name}: {source}")]
    Definition {
        type_name: String,
        source: DefinitionError,
    },
    /// A message could not be encoded.
    #[error("topic {topic:?}: {source}")]
    Cdr { topic: String, source: CdrError },
    /// No (or more than one) MCAP file in a bag directory.
    #[error("{path}: expected exactly one .mcap file, found {found}")]
    McapFileCount { path: PathBuf, found: usize },
    /// The MCAP is not a readable rosbag2 file at all (no header).
    #[error("{path}: not an MCAP file: {reason}")]
    NotMcap { path: PathBuf, reason: String },
    /// The files of a split bag do not form one bag a killed writer could have left (names,
    /// numbering, a cut file before the last, a file metadata.yaml lists that is missing).
    #[error("{path}: {reason}")]
    SplitBag { path: PathBuf, reason: String },
    /// A complete MCAP file (it has a footer) whose summary or statistics do not read.
    #[error("{path}: unreadable: {reason}")]
    Unreadable { path: PathBuf, reason: String },
}
