//! [`BagWriter`]: a rosbag2 MCAP bag written from serde messages.

use std::collections::BTreeMap;
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

use mcap::records::MessageHeader;

use super::BagError;
use super::metadata::{BagFileInfo, BagMetadata, MetadataVersion, TopicInfo};
use super::qos::{QosProfile, qos_profiles_yaml};
use super::split::SplitConfig;
use crate::msgs::{RosType, to_cdr_le};

/// MCAP chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChunkCompression {
    /// Zstandard (what rosbag2's `zstd_fast`/`zstd_small` presets use).
    Zstd,
    /// LZ4 frames (faster, larger).
    Lz4,
    /// Uncompressed chunks.
    None,
}

/// Options of a bag.
#[derive(Debug, Clone, PartialEq)]
pub struct BagConfig {
    /// Format of `metadata.yaml` and of the channels' QoS metadata (default: version 8,
    /// readable by Humble through Jazzy).
    pub metadata_version: MetadataVersion,
    /// Chunk compression (default: zstd).
    pub compression: ChunkCompression,
    /// A chunk is closed before a message whose log time is this far past the chunk's first
    /// message, ns; bounds what a killed writer loses in time (default: 1_000_000_000 = 1 s).
    pub chunk_duration_ns: u64,
    /// A chunk is closed before its uncompressed message records would exceed this many
    /// bytes (a larger single message gets a chunk of its own) (default: 4_194_304 = 4 MiB).
    pub chunk_max_bytes: u64,
    /// `ros_distro` written in the metadata (default: "jazzy").
    pub ros_distro: String,
    /// When to start a new MCAP file (default: never, [`SplitConfig::default`]).
    pub split: SplitConfig,
}

impl Default for BagConfig {
    fn default() -> Self {
        BagConfig {
            metadata_version: MetadataVersion::V8,
            compression: ChunkCompression::Zstd,
            chunk_duration_ns: 1_000_000_000,
            chunk_max_bytes: 4 * 1024 * 1024,
            ros_distro: "jazzy".to_string(),
            split: SplitConfig::default(),
        }
    }
}

impl BagConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), BagError> {
        if self.chunk_duration_ns == 0 {
            return Err(BagError::InvalidConfig {
                field: "chunk_duration_ns",
                value: "0".into(),
                reason: "must be positive",
            });
        }
        if self.chunk_max_bytes < 1024 {
            return Err(BagError::InvalidConfig {
                field: "chunk_max_bytes",
                value: self.chunk_max_bytes.to_string(),
                reason: "must be at least 1024",
            });
        }
        self.split.validate()?;
        let distro_ok = !self.ros_distro.is_empty()
            && self
                .ros_distro
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
        if !distro_ok {
            return Err(BagError::InvalidConfig {
                field: "ros_distro",
                value: format!("{:?}", self.ros_distro),
                reason: "must be a non-empty lowercase distro name",
            });
        }
        Ok(())
    }
}

/// A topic added with [`BagWriter::add_topic`]; only messages of type `T` can be written to it.
pub struct Topic<T> {
    id: RawTopicId,
    _type: PhantomData<fn(&T)>,
}

impl<T> Clone for Topic<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Topic<T> {}

impl<T> Topic<T> {
    /// The untyped id, for [`BagWriter::write_serialized`].
    pub fn raw(self) -> RawTopicId {
        self.id
    }
}

/// A topic of any type, written with already-serialized CDR payloads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RawTopicId(usize);

/// Everything a bag records about a topic.
#[derive(Debug, Clone, PartialEq)]
pub struct RawTopic {
    /// Absolute topic name, e.g. `/gearbox/imu/data_raw`.
    pub name: String,
    /// ROS type, `pkg/msg/Type`.
    pub type_name: String,
    /// Full `ros2msg` definition text (the MCAP schema data).
    pub definition: String,
    /// RIHS01 hash, or empty when unknown.
    pub type_hash: String,
    /// Offered QoS profiles.
    pub offered_qos: Vec<QosProfile>,
}

impl RawTopic {
    /// The topic as metadata.yaml lists it, with `message_count` messages.
    pub(super) fn info(&self, message_count: u64) -> TopicInfo {
        TopicInfo {
            name: self.name.clone(),
            type_name: self.type_name.clone(),
            type_hash: self.type_hash.clone(),
            offered_qos: self.offered_qos.clone(),
            message_count,
        }
    }
}

struct TopicState {
    info: RawTopic,
    channel_id: u16,
    message_count: u64,
    next_sequence: u32,
}

struct OpenChunk {
    first_log_time_ns: u64,
    record_bytes: u64,
}

/// What a finished bag holds.
#[derive(Debug, Clone, PartialEq)]
pub struct BagSummary {
    /// The bag directory.
    pub dir: PathBuf,
    /// The MCAP file.
    pub mcap_path: PathBuf,
    /// Messages per topic name.
    pub messages_per_topic: BTreeMap<String, u64>,
    /// Total messages.
    pub message_count: u64,
    /// Earliest log time, ns.
    pub starting_time_ns: u64,
    /// Latest minus earliest log time, ns.
    pub duration_ns: u64,
    /// Chunks written.
    pub chunk_count: u64,
    /// Every MCAP file of the bag, in order (one unless the bag was split).
    pub mcap_paths: Vec<PathBuf>,
}

/// MCAP Message record overhead: opcode, length, channel id, sequence, two times.
const MESSAGE_RECORD_OVERHEAD_BYTES: u64 = 1 + 8 + 2 + 4 + 8 + 8;

/// Writes a rosbag2 bag directory: `<dir>/<dir name>_0.mcap` and, at [`finish`](Self::finish),
/// `<dir>/metadata.yaml`. Dropped without `finish`, the MCAP library still closes the file
/// but no `metadata.yaml` is written: [`super::repair`] writes it.
pub struct BagWriter {
    dir: PathBuf,
    /// Where the MCAP is being written.
    write_path: PathBuf,
    /// Where it ends up (differs from `write_path` when repairing: temp file + rename).
    final_path: PathBuf,
    mcap_file_name: String,
    config: BagConfig,
    mcap: mcap::Writer<BufWriter<File>>,
    topics: Vec<TopicState>,
    chunk: Option<OpenChunk>,
    chunk_count: u64,
    time_bounds_ns: Option<(u64, u64)>,
    /// Files finished before the current one (split bags).
    finished_files: Vec<BagFileInfo>,
    /// The current file: log-time bounds, messages, size after its last closed chunk.
    file_bounds_ns: Option<(u64, u64)>,
    file_messages: u64,
    file_closed_bytes: u64,
}

impl BagWriter {
    /// Creates the bag directory `dir` (which must not exist, or be empty) and its MCAP file.
    pub fn create(dir: impl AsRef<Path>, config: BagConfig) -> Result<Self, BagError> {
        let dir = dir.as_ref().to_path_buf();
        config.validate()?;
        if dir.exists() {
            let mut entries = fs::read_dir(&dir).map_err(|source| BagError::Io {
                path: dir.clone(),
                source,
            })?;
            if entries.next().is_some() {
                return Err(BagError::DirectoryNotEmpty { path: dir });
            }
        }
        fs::create_dir_all(&dir).map_err(|source| BagError::Io {
            path: dir.clone(),
            source,
        })?;
        let mcap_file_name = format!("{}_0.mcap", bag_name(&dir));
        let path = dir.join(&mcap_file_name);
        Self::open(dir, mcap_file_name, path.clone(), path, config)
    }

    /// A writer into `write_path` that renames it to `final_path` at finish.
    pub(super) fn open(
        dir: PathBuf,
        mcap_file_name: String,
        write_path: PathBuf,
        final_path: PathBuf,
        config: BagConfig,
    ) -> Result<Self, BagError> {
        config.validate()?;
        let mcap = new_mcap(&write_path, &config)?;
        Ok(BagWriter {
            dir,
            write_path,
            final_path,
            mcap_file_name,
            config,
            mcap,
            topics: Vec::new(),
            chunk: None,
            chunk_count: 0,
            time_bounds_ns: None,
            finished_files: Vec::new(),
            file_bounds_ns: None,
            file_messages: 0,
            file_closed_bytes: 0,
        })
    }

    /// Makes this writer the last file of a split bag whose earlier, complete files are
    /// `files` (repair): the metadata lists them before this file and counts their messages
    /// (`counts`, per topic name) and times, and each topic's sequence numbers go on after its
    /// earlier messages, as the writer that was killed numbered them. Call after adding the
    /// topics.
    pub(super) fn continue_after(
        &mut self,
        files: Vec<BagFileInfo>,
        counts: &BTreeMap<String, u64>,
        time_bounds_ns: Option<(u64, u64)>,
    ) {
        for state in &mut self.topics {
            let count = counts.get(&state.info.name).copied().unwrap_or(0);
            state.message_count = count;
            // The writer's numbering wraps at u32, as MCAP's sequence field does.
            state.next_sequence = count as u32;
        }
        self.finished_files = files;
        self.time_bounds_ns = time_bounds_ns;
    }

    /// The MCAP file this bag ends up in.
    pub fn mcap_path(&self) -> &Path {
        &self.final_path
    }

    /// Adds a topic of type `T` with the QoS its publisher offers.
    pub fn add_topic<T: RosType>(
        &mut self,
        topic: &str,
        qos: &QosProfile,
    ) -> Result<Topic<T>, BagError> {
        let definition_error = |source| BagError::Definition {
            type_name: T::TYPE_NAME.to_string(),
            source,
        };
        let raw = RawTopic {
            name: topic.to_string(),
            type_name: T::TYPE_NAME.to_string(),
            definition: T::full_definition().map_err(definition_error)?,
            type_hash: T::type_hash().map_err(definition_error)?,
            offered_qos: vec![*qos],
        };
        Ok(Topic {
            id: self.add_raw_topic(raw)?,
            _type: PhantomData,
        })
    }

    /// The id and type name of the topic called `name`, if it was added.
    pub fn find_topic(&self, name: &str) -> Option<(RawTopicId, &str)> {
        self.topics
            .iter()
            .position(|t| t.info.name == name)
            .map(|i| (RawTopicId(i), self.topics[i].info.type_name.as_str()))
    }

    /// Adds a topic described by hand (e.g. copied from another bag).
    pub fn add_raw_topic(&mut self, topic: RawTopic) -> Result<RawTopicId, BagError> {
        validate_topic_name(&topic.name)?;
        if self.topics.iter().any(|t| t.info.name == topic.name) {
            return Err(BagError::DuplicateTopic { topic: topic.name });
        }
        let channel_id =
            register_topic(&mut self.mcap, &topic, &self.config).map_err(|source| {
                BagError::Mcap {
                    path: self.write_path.clone(),
                    source,
                }
            })?;
        self.topics.push(TopicState {
            info: topic,
            channel_id,
            message_count: 0,
            next_sequence: 0,
        });
        Ok(RawTopicId(self.topics.len() - 1))
    }

    /// Writes `message` on `topic`, received (log time) and published at `time_ns`.
    pub fn write<T: RosType>(
        &mut self,
        topic: Topic<T>,
        message: &T,
        time_ns: u64,
    ) -> Result<(), BagError> {
        self.write_message(topic.id, message, time_ns)
    }

    /// [`BagWriter::write`] on an untyped id, for callers that keep the topic's type
    /// elsewhere (the topic catalogue); `message` must be of the type the topic was added with.
    pub fn write_message<T: RosType>(
        &mut self,
        topic: RawTopicId,
        message: &T,
        time_ns: u64,
    ) -> Result<(), BagError> {
        let payload = to_cdr_le(message).map_err(|source| BagError::Cdr {
            topic: self
                .topics
                .get(topic.0)
                .map(|t| t.info.name.clone())
                .unwrap_or_default(),
            source,
        })?;
        self.write_serialized(topic, &payload, time_ns, time_ns)
    }

    /// Writes a CDR payload (with its encapsulation header) on `topic`.
    pub fn write_serialized(
        &mut self,
        topic: RawTopicId,
        cdr_payload: &[u8],
        log_time_ns: u64,
        publish_time_ns: u64,
    ) -> Result<(), BagError> {
        let record_bytes = cdr_payload.len() as u64 + MESSAGE_RECORD_OVERHEAD_BYTES;
        let state = self
            .topics
            .get_mut(topic.0)
            .ok_or(BagError::UnknownTopic { id: topic.0 })?;
        let header = MessageHeader {
            channel_id: state.channel_id,
            sequence: state.next_sequence,
            log_time: log_time_ns,
            publish_time: publish_time_ns,
        };
        if self.config.split.is_split() && self.file_messages > 0 {
            let (first, _) = self.file_bounds_ns.unwrap_or((log_time_ns, log_time_ns));
            let too_long = self
                .config
                .split
                .max_duration_ns
                .is_some_and(|max| log_time_ns.saturating_sub(first) >= max);
            let open_bytes = self.chunk.as_ref().map_or(0, |c| c.record_bytes);
            let too_big = self
                .config
                .split
                .max_bytes
                .is_some_and(|max| self.file_closed_bytes + open_bytes + record_bytes > max);
            if too_long || too_big {
                self.next_file()?;
            }
        }
        let state = &self.topics[topic.0];
        let header = MessageHeader {
            channel_id: state.channel_id,
            ..header
        };
        if let Some(chunk) = &self.chunk {
            let span_ns = log_time_ns.abs_diff(chunk.first_log_time_ns);
            let too_long = span_ns >= self.config.chunk_duration_ns;
            let too_big = chunk.record_bytes + record_bytes > self.config.chunk_max_bytes;
            if too_long || too_big {
                self.end_chunk()?;
            }
        }
        self.mcap
            .write_to_known_channel(&header, cdr_payload)
            .map_err(|source| BagError::Mcap {
                path: self.write_path.clone(),
                source,
            })?;
        let state = &mut self.topics[topic.0];
        state.next_sequence = state.next_sequence.wrapping_add(1);
        state.message_count += 1;
        let chunk = self.chunk.get_or_insert(OpenChunk {
            first_log_time_ns: log_time_ns,
            record_bytes: 0,
        });
        chunk.record_bytes += record_bytes;
        self.time_bounds_ns = Some(widen(self.time_bounds_ns, log_time_ns));
        self.file_bounds_ns = Some(widen(self.file_bounds_ns, log_time_ns));
        self.file_messages += 1;
        Ok(())
    }

    /// Closes the current file (chunk, metadata record, summary) and opens the next one with
    /// every topic (split bags).
    fn next_file(&mut self) -> Result<(), BagError> {
        if self.chunk.is_some() {
            self.end_chunk()?;
        }
        self.close_file()?;
        let closed_path = self.write_path.clone();
        let index = self.finished_files.len();
        self.mcap_file_name = format!("{}_{index}.mcap", bag_name(&self.dir));
        self.write_path = self.dir.join(&self.mcap_file_name);
        self.final_path = self.write_path.clone();
        let mcap = new_mcap(&self.write_path, &self.config)?;
        let mut closed = std::mem::replace(&mut self.mcap, mcap).into_inner();
        closed.flush().map_err(|source| BagError::Io {
            path: closed_path,
            source,
        })?;
        for state in &mut self.topics {
            state.channel_id =
                register_topic(&mut self.mcap, &state.info, &self.config).map_err(|source| {
                    BagError::Mcap {
                        path: self.write_path.clone(),
                        source,
                    }
                })?;
        }
        self.file_bounds_ns = None;
        self.file_messages = 0;
        self.file_closed_bytes = 0;
        Ok(())
    }

    /// Writes the `rosbag2` metadata record and the summary section of the current MCAP file;
    /// returns the metadata it wrote.
    fn finish_mcap(&mut self) -> Result<BagMetadata, BagError> {
        let metadata = self.metadata();
        let mcap_error = |path: &Path| {
            let path = path.to_path_buf();
            move |source| BagError::Mcap { path, source }
        };
        self.mcap
            .write_metadata(&mcap::records::Metadata {
                name: "rosbag2".to_string(),
                metadata: BTreeMap::from([(
                    "serialized_metadata".to_string(),
                    metadata.to_inner_yaml(),
                )]),
            })
            .map_err(mcap_error(&self.write_path))?;
        self.mcap.finish().map_err(mcap_error(&self.write_path))?;
        Ok(metadata)
    }

    /// Finishes the current MCAP file (the `rosbag2` metadata record, the summary) and notes
    /// it among the bag's files.
    fn close_file(&mut self) -> Result<(), BagError> {
        self.finish_mcap()?;
        let (start, end) = self.file_bounds_ns.unwrap_or((0, 0));
        self.finished_files.push(BagFileInfo {
            path: self.mcap_file_name.clone(),
            starting_time_ns: start,
            duration_ns: end - start,
            message_count: self.file_messages,
        });
        Ok(())
    }

    /// Closes the current chunk and hands it to the OS.
    fn end_chunk(&mut self) -> Result<(), BagError> {
        self.mcap.flush().map_err(|source| BagError::Mcap {
            path: self.write_path.clone(),
            source,
        })?;
        self.chunk = None;
        self.chunk_count += 1;
        if self.config.split.max_bytes.is_some() {
            self.file_closed_bytes = fs::metadata(&self.write_path)
                .map_err(|source| BagError::Io {
                    path: self.write_path.clone(),
                    source,
                })?
                .len();
        }
        Ok(())
    }

    /// The metadata of what has been written so far.
    pub fn metadata(&self) -> BagMetadata {
        let (start, end) = self.time_bounds_ns.unwrap_or((0, 0));
        BagMetadata {
            version: self.config.metadata_version,
            mcap_file_name: self.mcap_file_name.clone(),
            starting_time_ns: start,
            duration_ns: end - start,
            topics: self
                .topics
                .iter()
                .map(|t| t.info.info(t.message_count))
                .collect(),
            ros_distro: self.config.ros_distro.clone(),
            files: if self.finished_files.is_empty() {
                Vec::new()
            } else {
                let (start, end) = self.file_bounds_ns.unwrap_or((0, 0));
                let mut files = self.finished_files.clone();
                files.push(BagFileInfo {
                    path: self.mcap_file_name.clone(),
                    starting_time_ns: start,
                    duration_ns: end - start,
                    message_count: self.file_messages,
                });
                files
            },
        }
    }

    /// Closes the last chunk, writes the `rosbag2` metadata record and the summary section
    /// (with Statistics), then `metadata.yaml`.
    pub fn finish(mut self) -> Result<BagSummary, BagError> {
        if self.chunk.is_some() {
            self.end_chunk()?;
        }
        let metadata = self.finish_mcap()?;
        let mut file = self.mcap.into_inner();
        file.flush().map_err(|source| BagError::Io {
            path: self.write_path.clone(),
            source,
        })?;
        drop(file);
        if self.write_path != self.final_path {
            fs::rename(&self.write_path, &self.final_path).map_err(|source| BagError::Io {
                path: self.final_path.clone(),
                source,
            })?;
        }
        write_atomically(&self.dir.join("metadata.yaml"), &metadata.to_file_yaml())?;
        let mcap_paths = if metadata.files.is_empty() {
            vec![self.final_path.clone()]
        } else {
            metadata
                .files
                .iter()
                .map(|f| self.dir.join(&f.path))
                .collect()
        };
        Ok(BagSummary {
            dir: self.dir,
            mcap_path: self.final_path,
            messages_per_topic: metadata
                .topics
                .iter()
                .map(|t| (t.name.clone(), t.message_count))
                .collect(),
            message_count: metadata.message_count(),
            starting_time_ns: metadata.starting_time_ns,
            duration_ns: metadata.duration_ns,
            chunk_count: self.chunk_count,
            mcap_paths,
        })
    }
}

/// Opens an MCAP writer on `path` with the bag's options.
fn new_mcap(path: &Path, config: &BagConfig) -> Result<mcap::Writer<BufWriter<File>>, BagError> {
    let file = File::create(path).map_err(|source| BagError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    mcap::WriteOptions::new()
        .profile("ros2")
        .library(concat!("gearbox_sim-", env!("CARGO_PKG_VERSION")))
        .compression(match config.compression {
            ChunkCompression::Zstd => Some(mcap::Compression::Zstd),
            ChunkCompression::Lz4 => Some(mcap::Compression::Lz4),
            ChunkCompression::None => None,
        })
        // Chunks are closed by this writer (time and size bounds), not by the library.
        .chunk_size(None)
        // One thread: deterministic output and no load on the shared cores.
        .compression_threads(0)
        .create(BufWriter::new(file))
        .map_err(|source| BagError::Mcap {
            path: path.to_path_buf(),
            source,
        })
}

/// Adds a topic's schema and channel to an MCAP file; returns the channel id.
fn register_topic(
    mcap: &mut mcap::Writer<BufWriter<File>>,
    topic: &RawTopic,
    config: &BagConfig,
) -> Result<u16, mcap::McapError> {
    let schema_id = mcap.add_schema(&topic.type_name, "ros2msg", topic.definition.as_bytes())?;
    let qos = qos_profiles_yaml(&topic.offered_qos, config.metadata_version.qos_by_name());
    let metadata = BTreeMap::from([
        ("offered_qos_profiles".to_string(), qos),
        ("topic_type_hash".to_string(), topic.type_hash.clone()),
    ]);
    mcap.add_channel(schema_id, &topic.name, "cdr", &metadata)
}

/// `bounds` widened to include `t`.
fn widen(bounds: Option<(u64, u64)>, t: u64) -> (u64, u64) {
    match bounds {
        None => (t, t),
        Some((lo, hi)) => (lo.min(t), hi.max(t)),
    }
}

/// The bag's name: its directory's last component.
pub(super) fn bag_name(dir: &Path) -> String {
    dir.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "bag".to_string())
}

/// Writes `text` to `path` through a temporary file and a rename.
pub(super) fn write_atomically(path: &Path, text: &str) -> Result<(), BagError> {
    let temp = path.with_extension("yaml.tmp");
    let io_error = |path: &Path| {
        let path = path.to_path_buf();
        move |source| BagError::Io { path, source }
    };
    let mut file = File::create(&temp).map_err(io_error(&temp))?;
    file.write_all(text.as_bytes()).map_err(io_error(&temp))?;
    file.sync_all().map_err(io_error(&temp))?;
    fs::rename(&temp, path).map_err(io_error(path))?;
    Ok(())
}

/// Topic names are fully qualified ROS names ([`gearbox_sim_core::config::ros_names::validate_full_topic_name`]).
fn validate_topic_name(topic: &str) -> Result<(), BagError> {
    gearbox_sim_core::config::ros_names::validate_full_topic_name(topic).map_err(|e| {
        BagError::BadTopicName {
            topic: topic.to_string(),
            reason: e.reason,
        }
    })
}
