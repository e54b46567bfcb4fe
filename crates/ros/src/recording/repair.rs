//! [`repair`]: restores a readable bag from one whose writer was killed.
//!
//! A killed writer leaves its last (or only) MCAP file without summary or footer, maybe with
//! a partial last chunk, and no `metadata.yaml`. A split bag (`<bag>_0.mcap`, `<bag>_1.mcap`,
//! ...) has every earlier file complete: the writer closes a file (summary, footer, flushed)
//! before it creates the next one. Repair keeps every complete file byte for byte (after
//! checking that its summary and statistics read), rewrites the complete chunks of the cut
//! file into a closed MCAP through a temporary file and a rename, drops a last file that
//! holds no complete message (a kill between files), and writes `metadata.yaml` listing every
//! file with its messages, start and duration.

use std::collections::BTreeMap;
use std::fs::{self, File};
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use mcap::sans_io::{LinearReaderOptions, SummaryReadEvent, SummaryReader, SummaryReaderOptions};
use yaml_rust2::YamlLoader;

use super::BagError;
use super::metadata::{BagFileInfo, BagMetadata, MetadataVersion};
use super::qos::parse_qos_profiles;
use super::split::SplitConfig;
use super::writer::{
    BagConfig, BagWriter, ChunkCompression, RawTopic, RawTopicId, write_atomically,
};

/// What [`repair`] did with one file of the bag.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileRepair {
    /// Complete (footer, summary with statistics): kept byte for byte.
    Kept,
    /// Complete, rewritten with the configuration asked for ([`repair_with`], a bag of one
    /// file).
    Rewritten,
    /// Cut short: its complete chunks rewritten into a closed MCAP.
    Repaired,
    /// The last file of a split bag held no complete message (the writer was killed between
    /// files, or before it closed the file's first chunk): removed, and not listed.
    RemovedEmpty,
}

impl FileRepair {
    /// The word the command prints.
    pub fn name(self) -> &'static str {
        match self {
            FileRepair::Kept => "kept",
            FileRepair::Rewritten => "rewritten",
            FileRepair::Repaired => "repaired",
            FileRepair::RemovedEmpty => "removed (no complete message)",
        }
    }
}

/// One file of the bag as [`repair`] found and left it.
#[derive(Debug, Clone, PartialEq)]
pub struct RepairedFile {
    /// The MCAP file.
    pub path: PathBuf,
    /// What repair did with it.
    pub action: FileRepair,
    /// Messages it holds after repair.
    pub message_count: u64,
}

/// What [`repair`] recovered and dropped.
#[derive(Debug, Clone, PartialEq)]
pub struct RepairReport {
    /// The bag's last MCAP file after repair (the one a killed writer was writing, or the file
    /// before it when that one was removed).
    pub mcap_path: PathBuf,
    /// Size before repair of the last MCAP file found, bytes.
    pub original_bytes: u64,
    /// Whether every file already ended with a footer and the closing magic.
    pub was_complete: bool,
    /// Messages in the repaired bag per topic (every file).
    pub recovered_per_topic: BTreeMap<String, u64>,
    /// Messages in the repaired bag in all.
    pub recovered_messages: u64,
    /// Bytes at the end of the last file that did not form a complete record (a chunk cut
    /// short).
    pub discarded_tail_bytes: u64,
    /// Why reading the last file stopped before its end, if it did.
    pub stop_reason: Option<String>,
    /// Every file found, in order, with what repair did with it.
    pub files: Vec<RepairedFile>,
}

/// Repairs the bag in `dir` in place, keeping its metadata version (read from the channels'
/// QoS metadata), its chunk compression and default chunking; complete files are kept as
/// they are.
pub fn repair(dir: impl AsRef<Path>) -> Result<RepairReport, BagError> {
    repair_inner(dir.as_ref(), None)
}

/// Repairs the bag in `dir` in place, writing what it rewrites with `config`: a bag of one
/// file is rewritten even if complete; in a split bag the complete files are kept, so
/// `config` must have their metadata version, and only a cut last file is rewritten.
pub fn repair_with(dir: impl AsRef<Path>, config: &BagConfig) -> Result<RepairReport, BagError> {
    repair_inner(dir.as_ref(), Some(config))
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> BagError + '_ {
    move |source| BagError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The bag's MCAP files in order: the only one, or a split bag's `<bag>_0.mcap`,
/// `<bag>_1.mcap`, ... numbered without a gap.
fn bag_files(dir: &Path) -> Result<Vec<PathBuf>, BagError> {
    let entries = fs::read_dir(dir).map_err(io_error(dir))?;
    let mut found = Vec::new();
    for entry in entries {
        let path = entry.map_err(io_error(dir))?.path();
        if path.extension().is_some_and(|e| e == "mcap") {
            found.push(path);
        }
    }
    if found.len() <= 1 {
        return if found.is_empty() {
            Err(BagError::McapFileCount {
                path: dir.to_path_buf(),
                found: 0,
            })
        } else {
            Ok(found)
        };
    }
    let mut indexed = Vec::with_capacity(found.len());
    for path in found {
        let name = file_name(&path);
        let parsed = name
            .strip_suffix(".mcap")
            .and_then(|stem| stem.rsplit_once('_'))
            .filter(|(_, index)| !index.is_empty() && index.bytes().all(|b| b.is_ascii_digit()))
            .and_then(|(prefix, index)| Some((index.parse::<usize>().ok()?, prefix.to_string())));
        let Some((index, prefix)) = parsed else {
            return Err(BagError::SplitBag {
                path,
                reason: "one of several .mcap files, and not named <bag>_<index>.mcap as the \
                         files of a split bag are"
                    .into(),
            });
        };
        indexed.push((index, prefix, path));
    }
    indexed.sort();
    let prefix = indexed[0].1.clone();
    let mut files = Vec::with_capacity(indexed.len());
    for (expected, (index, file_prefix, path)) in indexed.into_iter().enumerate() {
        if file_prefix != prefix {
            return Err(BagError::SplitBag {
                path,
                reason: format!("not a file of the split bag {prefix}_<index>.mcap"),
            });
        }
        if index != expected {
            let (path, reason) = if index < expected {
                (path, format!("a second file numbered {index}"))
            } else {
                (
                    dir.join(format!("{prefix}_{expected}.mcap")),
                    format!(
                        "missing: the files of a split bag are numbered from 0 without a gap \
                         (found {prefix}_{index}.mcap)"
                    ),
                )
            };
            return Err(BagError::SplitBag { path, reason });
        }
        files.push(path);
    }
    Ok(files)
}

/// Refuses to rewrite a `metadata.yaml` that lists a file no longer there: that file's
/// messages would silently drop out of the bag.
fn check_listed_files(dir: &Path, files: &[PathBuf]) -> Result<(), BagError> {
    let path = dir.join("metadata.yaml");
    let Ok(text) = fs::read_to_string(&path) else {
        return Ok(());
    };
    let Some(doc) = YamlLoader::load_from_str(&text)
        .ok()
        .and_then(|docs| docs.into_iter().next())
    else {
        return Ok(());
    };
    let names: Vec<String> = files.iter().map(|f| file_name(f)).collect();
    if let Some(listed) = doc["rosbag2_bagfile_information"]["relative_file_paths"].as_vec() {
        for listed in listed.iter().filter_map(|p| p.as_str()) {
            if !names.iter().any(|n| n == listed) {
                return Err(BagError::SplitBag {
                    path: dir.join(listed),
                    reason: "listed in metadata.yaml but missing; repair would drop it from \
                             the bag (restore it, or remove metadata.yaml to repair what is left)"
                        .into(),
                });
            }
        }
    }
    Ok(())
}

/// How much of an MCAP file is whole.
struct Prefix {
    /// End offset of the last complete record (the file's length when complete).
    end: u64,
    /// The file's length.
    len: u64,
    /// Whether the file closes with a footer and the magic.
    complete: bool,
    /// The compression named by the first chunk, if a chunk header is whole.
    first_chunk_compression: Option<String>,
}

/// Walks the record framing (opcode u8, length u64 LE, body) up to the footer. With
/// `allow_empty`, a file that holds only a prefix of the magic (an unflushed header) is an
/// empty prefix rather than an error.
fn complete_prefix(path: &Path, allow_empty: bool) -> Result<Prefix, BagError> {
    let io_error = |source| BagError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut file = File::open(path).map_err(io_error)?;
    let len = file.metadata().map_err(io_error)?.len();
    let mut magic = [0u8; 8];
    let head = len.min(8) as usize;
    file.read_exact(&mut magic[..head]).map_err(io_error)?;
    if len < 8 && allow_empty && magic[..head] == mcap::MAGIC[..head] {
        return Ok(Prefix {
            end: 0,
            len,
            complete: false,
            first_chunk_compression: None,
        });
    }
    if len < 8 || magic != *mcap::MAGIC {
        return Err(BagError::NotMcap {
            path: path.to_path_buf(),
            reason: "missing the MCAP magic at the start".into(),
        });
    }
    let mut prefix = Prefix {
        end: 8,
        len,
        complete: false,
        first_chunk_compression: None,
    };
    loop {
        let position = prefix.end;
        if position + 9 > len {
            return Ok(prefix);
        }
        file.seek(SeekFrom::Start(position)).map_err(io_error)?;
        let mut frame = [0u8; 9];
        file.read_exact(&mut frame).map_err(io_error)?;
        let body_len = u64::from_le_bytes(frame[1..9].try_into().expect("8 bytes"));
        let end = match (position + 9).checked_add(body_len) {
            Some(end) if end <= len => end,
            _ => return Ok(prefix),
        };
        if frame[0] == mcap::records::op::CHUNK && prefix.first_chunk_compression.is_none() {
            prefix.first_chunk_compression = chunk_compression(&mut file, body_len)?;
        }
        prefix.end = end;
        if frame[0] == mcap::records::op::FOOTER {
            prefix.complete = len - end == 8 && {
                file.seek(SeekFrom::Start(end)).map_err(io_error)?;
                file.read_exact(&mut magic).map_err(io_error)?;
                magic == *mcap::MAGIC
            };
            if prefix.complete {
                prefix.end = len;
            }
            return Ok(prefix);
        }
    }
}

/// The compression field of a Chunk record whose body starts at the file's position:
/// start time, end time, uncompressed size (u64 each), CRC (u32), then the string.
fn chunk_compression(file: &mut File, body_len: u64) -> Result<Option<String>, BagError> {
    let mut fixed = [0u8; 32];
    if body_len < 32 || file.read_exact(&mut fixed).is_err() {
        return Ok(None);
    }
    let name_len = u32::from_le_bytes(fixed[28..32].try_into().expect("4 bytes")) as u64;
    if name_len > 64 || 32 + name_len > body_len {
        return Ok(None);
    }
    let mut name = vec![0u8; name_len as usize];
    if file.read_exact(&mut name).is_err() {
        return Ok(None);
    }
    Ok(String::from_utf8(name).ok())
}

/// Our compression setting for an MCAP compression name (`""` is uncompressed).
fn compression_of(name: &str) -> Option<ChunkCompression> {
    match name {
        "" => Some(ChunkCompression::None),
        "zstd" => Some(ChunkCompression::Zstd),
        "lz4" => Some(ChunkCompression::Lz4),
        _ => None,
    }
}

fn raw_topic(channel: &mcap::Channel<'_>) -> (RawTopic, Option<MetadataVersion>) {
    let (type_name, definition) = match &channel.schema {
        Some(schema) => (
            schema.name.clone(),
            String::from_utf8_lossy(&schema.data).into_owned(),
        ),
        None => (String::new(), String::new()),
    };
    let parsed = channel
        .metadata
        .get("offered_qos_profiles")
        .and_then(|text| YamlLoader::load_from_str(text).ok())
        .and_then(|docs| docs.into_iter().next())
        .and_then(|doc| parse_qos_profiles(&doc));
    let (offered_qos, version) = match parsed {
        Some((profiles, by_name)) if !profiles.is_empty() => {
            let version = if by_name {
                MetadataVersion::V9
            } else {
                MetadataVersion::V8
            };
            (profiles, Some(version))
        }
        Some((profiles, _)) => (profiles, None),
        None => (Vec::new(), None),
    };
    let topic = RawTopic {
        name: channel.topic.clone(),
        type_name,
        definition,
        type_hash: channel
            .metadata
            .get("topic_type_hash")
            .cloned()
            .unwrap_or_default(),
        offered_qos,
    };
    (topic, version)
}

/// A complete file, from its summary.
struct CompleteFile {
    info: BagFileInfo,
    /// Topics in channel-id order (the order they were added), with their message counts.
    topics: Vec<(RawTopic, u64)>,
    version: Option<MetadataVersion>,
    compression: Option<ChunkCompression>,
}

/// Reads the summary section of a complete file (footer, summary offsets, CRC).
fn read_summary(path: &Path) -> Result<mcap::Summary, BagError> {
    let mut file = File::open(path).map_err(io_error(path))?;
    let len = file.metadata().map_err(io_error(path))?.len();
    let mut reader =
        SummaryReader::new_with_options(SummaryReaderOptions::default().with_file_size(len));
    while let Some(event) = reader.next_event() {
        let event = event.map_err(|source| BagError::Mcap {
            path: path.to_path_buf(),
            source,
        })?;
        match event {
            SummaryReadEvent::ReadRequest(n) => {
                let read = file.read(reader.insert(n)).map_err(io_error(path))?;
                reader.notify_read(read);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let position = file.seek(to).map_err(io_error(path))?;
                reader.notify_seeked(position);
            }
        }
    }
    reader.finish().ok_or_else(|| BagError::Unreadable {
        path: path.to_path_buf(),
        reason: "it has a footer but no summary section".into(),
    })
}

/// Checks the footer's CRC of the summary section (MCAP specification: every byte from the
/// start of the summary section through the footer's `summary_offset_start`), when the
/// writer computed one.
fn check_summary_crc(path: &Path) -> Result<(), BagError> {
    let mut file = File::open(path).map_err(io_error(path))?;
    let len = file.metadata().map_err(io_error(path))?.len();
    // Footer record: opcode, length (u64), summary_start, summary_offset_start (u64 each),
    // summary_crc (u32); then the magic.
    let mut record = [0u8; 9 + 20];
    let footer_start = len.checked_sub(8 + record.len() as u64).filter(|s| *s >= 8);
    let footer_start = match footer_start {
        Some(start) => {
            file.seek(SeekFrom::Start(start)).map_err(io_error(path))?;
            file.read_exact(&mut record).map_err(io_error(path))?;
            start
        }
        None => 0,
    };
    if footer_start == 0
        || record[0] != mcap::records::op::FOOTER
        || u64::from_le_bytes(record[1..9].try_into().expect("8 bytes")) != 20
    {
        return Err(BagError::Unreadable {
            path: path.to_path_buf(),
            reason: "no 20-byte Footer record before the closing magic".into(),
        });
    }
    let summary_start = u64::from_le_bytes(record[9..17].try_into().expect("8 bytes"));
    let crc = u32::from_le_bytes(record[25..29].try_into().expect("4 bytes"));
    if crc == 0 {
        return Ok(());
    }
    let from = if summary_start == 0 {
        footer_start
    } else {
        summary_start
    };
    if from > footer_start {
        return Err(BagError::Unreadable {
            path: path.to_path_buf(),
            reason: format!("its footer puts the summary at {from}, past the footer"),
        });
    }
    file.seek(SeekFrom::Start(from)).map_err(io_error(path))?;
    let mut hasher = crc32fast::Hasher::new();
    let mut remaining = len - 8 - 4 - from;
    let mut buffer = vec![0u8; 64 * 1024];
    while remaining > 0 {
        let n = remaining.min(buffer.len() as u64) as usize;
        file.read_exact(&mut buffer[..n]).map_err(io_error(path))?;
        hasher.update(&buffer[..n]);
        remaining -= n as u64;
    }
    if hasher.finalize() != crc {
        return Err(BagError::Unreadable {
            path: path.to_path_buf(),
            reason: "the CRC of its summary section does not match the footer's".into(),
        });
    }
    Ok(())
}

/// Checks that a complete file's summary reads and that its statistics add up, and takes
/// its topics, counts and times from them.
fn read_complete(path: &Path) -> Result<CompleteFile, BagError> {
    check_summary_crc(path)?;
    let summary = read_summary(path)?;
    let unreadable = |reason: String| BagError::Unreadable {
        path: path.to_path_buf(),
        reason,
    };
    let stats = summary
        .stats
        .as_ref()
        .ok_or_else(|| unreadable("no Statistics record in its summary".into()))?;
    let mut channel_ids: Vec<u16> = summary.channels.keys().copied().collect();
    channel_ids.sort_unstable();
    let mut topics = Vec::with_capacity(channel_ids.len());
    let mut version = None;
    for id in &channel_ids {
        let (topic, channel_version) = raw_topic(&summary.channels[id]);
        version = version.or(channel_version);
        let count = stats.channel_message_counts.get(id).copied().unwrap_or(0);
        topics.push((topic, count));
    }
    let counted: u64 = stats.channel_message_counts.values().sum();
    if counted != stats.message_count
        || stats
            .channel_message_counts
            .keys()
            .any(|id| !summary.channels.contains_key(id))
    {
        return Err(unreadable(format!(
            "its statistics disagree: {} messages, {counted} counted per channel",
            stats.message_count
        )));
    }
    if stats.message_end_time < stats.message_start_time {
        return Err(unreadable(
            "its statistics end before they start (message_end_time < message_start_time)".into(),
        ));
    }
    let compression = summary
        .chunk_indexes
        .first()
        .and_then(|c| compression_of(&c.compression));
    Ok(CompleteFile {
        info: BagFileInfo {
            path: file_name(path),
            starting_time_ns: stats.message_start_time,
            duration_ns: stats.message_end_time - stats.message_start_time,
            message_count: stats.message_count,
        },
        topics,
        version,
        compression,
    })
}

/// The complete files before the cut one: their topics (in the order they first appear),
/// counts and times.
#[derive(Default)]
struct Earlier {
    files: Vec<BagFileInfo>,
    topics: Vec<RawTopic>,
    counts: BTreeMap<String, u64>,
    time_bounds_ns: Option<(u64, u64)>,
    version: Option<MetadataVersion>,
    compression: Option<ChunkCompression>,
}

impl Earlier {
    fn push(&mut self, file: CompleteFile) {
        for (topic, count) in file.topics {
            match self.counts.get_mut(&topic.name) {
                Some(total) => *total += count,
                None => {
                    self.counts.insert(topic.name.clone(), count);
                    self.topics.push(topic);
                }
            }
        }
        if file.info.message_count > 0 {
            let start = file.info.starting_time_ns;
            let end = start + file.info.duration_ns;
            self.time_bounds_ns = Some(match self.time_bounds_ns {
                None => (start, end),
                Some((lo, hi)) => (lo.min(start), hi.max(end)),
            });
        }
        self.version = self.version.or(file.version);
        self.compression = self.compression.or(file.compression);
        self.files.push(file.info);
    }

    /// The metadata of a bag made of these files alone.
    fn metadata(&self, version: MetadataVersion, ros_distro: &str) -> BagMetadata {
        let (start, end) = self.time_bounds_ns.unwrap_or((0, 0));
        BagMetadata {
            version,
            mcap_file_name: self
                .files
                .last()
                .map(|f| f.path.clone())
                .unwrap_or_default(),
            starting_time_ns: start,
            duration_ns: end - start,
            topics: self
                .topics
                .iter()
                .map(|t| t.info(self.counts[&t.name]))
                .collect(),
            ros_distro: ros_distro.to_string(),
            files: self.files.clone(),
        }
    }
}

/// Rewrites one file's readable messages into a new MCAP (temporary file, then a rename).
struct Rewrite<'a> {
    dir: &'a Path,
    mcap_path: &'a Path,
    temp_path: PathBuf,
    config: BagConfig,
    /// Whether the version comes from the caller or the earlier files (else: the first
    /// channel that shows one).
    version_fixed: bool,
    earlier: &'a Earlier,
    writer: Option<BagWriter>,
    by_channel: BTreeMap<u16, RawTopicId>,
    by_name: BTreeMap<String, RawTopicId>,
}

impl Rewrite<'_> {
    fn is_open(&self) -> bool {
        self.writer.is_some()
    }

    /// The writer, opened on first use with the earlier files' topics and counts.
    fn writer(&mut self, version: Option<MetadataVersion>) -> Result<&mut BagWriter, BagError> {
        if self.writer.is_none() {
            let mut config = self.config.clone();
            if !self.version_fixed
                && let Some(version) = version
            {
                config.metadata_version = version;
            }
            let mut writer = BagWriter::open(
                self.dir.to_path_buf(),
                file_name(self.mcap_path),
                self.temp_path.clone(),
                self.mcap_path.to_path_buf(),
                config,
            )?;
            for topic in &self.earlier.topics {
                let id = writer.add_raw_topic(topic.clone())?;
                self.by_name.insert(topic.name.clone(), id);
            }
            if !self.earlier.files.is_empty() {
                writer.continue_after(
                    self.earlier.files.clone(),
                    &self.earlier.counts,
                    self.earlier.time_bounds_ns,
                );
            }
            self.writer = Some(writer);
        }
        Ok(self.writer.as_mut().expect("just opened"))
    }

    fn topic(&mut self, channel: &Arc<mcap::Channel<'_>>) -> Result<RawTopicId, BagError> {
        if let Some(id) = self.by_channel.get(&channel.id) {
            return Ok(*id);
        }
        let (topic, version) = raw_topic(channel);
        self.writer(version)?;
        let id = match self.by_name.get(&topic.name) {
            Some(id) => *id,
            None => {
                let name = topic.name.clone();
                let id = self.writer(None)?.add_raw_topic(topic)?;
                self.by_name.insert(name, id);
                id
            }
        };
        self.by_channel.insert(channel.id, id);
        Ok(id)
    }
}

/// What rewriting the last file gave.
struct Rewritten {
    /// The finished writer's totals, or None when nothing was written (no writer opened).
    summary: Option<super::writer::BagSummary>,
    file_messages: u64,
    stop_reason: Option<String>,
}

/// Rewrites the readable messages of `path` (cut short when `!complete`). In a split bag
/// (`earlier` not empty) the writer opens only at the first message, so a file without one
/// leaves nothing behind.
fn rewrite_file(
    dir: &Path,
    path: &Path,
    complete: bool,
    config: BagConfig,
    version_fixed: bool,
    earlier: &Earlier,
) -> Result<Rewritten, BagError> {
    let split = !earlier.files.is_empty();
    let mut rewrite = Rewrite {
        dir,
        mcap_path: path,
        temp_path: dir.join(format!(".{}.repair.tmp", file_name(path))),
        config,
        version_fixed,
        earlier,
        writer: None,
        by_channel: BTreeMap::new(),
        by_name: BTreeMap::new(),
    };
    let input = File::open(path).map_err(io_error(path))?;
    // Prevalidated chunk CRCs: a damaged chunk yields none of its messages.
    let options = LinearReaderOptions::default()
        .with_skip_end_magic(!complete)
        .with_prevalidate_chunk_crcs(true);
    let mut reader = mcap::io::MessageReader::new_with_options(BufReader::new(input), options);
    let mut file_messages = 0u64;
    let mut stop_reason = None;
    for item in reader.by_ref() {
        match item {
            Ok(message) => {
                let topic = rewrite.topic(&message.channel)?;
                rewrite.writer(None)?.write_serialized(
                    topic,
                    &message.data,
                    message.log_time,
                    message.publish_time,
                )?;
                file_messages += 1;
            }
            Err(error) => {
                stop_reason = Some(error.to_string());
                break;
            }
        }
    }
    // A bag of one file keeps the topics whose channel was read but that had no complete
    // message yet (and is rewritten even when empty); a split bag's last file only if it
    // holds a message.
    if !split || rewrite.is_open() {
        for channel_id in 0..=u16::MAX {
            if let Some(channel) = reader.get_channel(channel_id) {
                rewrite.topic(&channel)?;
            }
        }
    }
    if !split {
        rewrite.writer(None)?;
    }
    let summary = rewrite.writer.take().map(BagWriter::finish).transpose()?;
    Ok(Rewritten {
        summary,
        file_messages,
        stop_reason,
    })
}

fn repair_inner(dir: &Path, config: Option<&BagConfig>) -> Result<RepairReport, BagError> {
    if let Some(config) = config {
        config.validate()?;
    }
    let paths = bag_files(dir)?;
    check_listed_files(dir, &paths)?;
    let (last_path, earlier_paths) = paths.split_last().expect("bag_files finds at least one");
    let split = !earlier_paths.is_empty();
    let mut earlier = Earlier::default();
    let mut files = Vec::with_capacity(paths.len());
    for path in earlier_paths {
        if !complete_prefix(path, false)?.complete {
            return Err(BagError::SplitBag {
                path: path.clone(),
                reason: "cut short (no footer), but it is not the last file of the bag: a \
                         killed writer leaves only its last file open"
                    .into(),
            });
        }
        let file = read_complete(path)?;
        files.push(RepairedFile {
            path: path.clone(),
            action: FileRepair::Kept,
            message_count: file.info.message_count,
        });
        earlier.push(file);
    }
    let prefix = complete_prefix(last_path, split)?;
    let mut version = earlier.version;
    if let (Some(config), Some(kept)) = (config, earlier.version)
        && config.metadata_version != kept
    {
        return Err(BagError::SplitBag {
            path: dir.to_path_buf(),
            reason: format!(
                "its complete files carry metadata version {} in their channels and are kept \
                 as they are: the bag cannot be repaired as version {}",
                kept.number(),
                config.metadata_version.number()
            ),
        });
    }
    let mut report = RepairReport {
        mcap_path: last_path.clone(),
        original_bytes: prefix.len,
        was_complete: prefix.complete,
        recovered_per_topic: BTreeMap::new(),
        recovered_messages: 0,
        discarded_tail_bytes: prefix.len - prefix.end,
        stop_reason: None,
        files,
    };
    let rewrite_last = !prefix.complete || (config.is_some() && !split);
    if !rewrite_last {
        // Every file complete: keep them all, write metadata.yaml from their summaries.
        let file = read_complete(last_path)?;
        version = version.or(file.version);
        report.files.push(RepairedFile {
            path: last_path.clone(),
            action: FileRepair::Kept,
            message_count: file.info.message_count,
        });
        earlier.push(file);
        finish_from_summaries(dir, &earlier, version, config, &mut report)?;
        return Ok(report);
    }
    let mut writer_config = match config {
        Some(config) => config.clone(),
        None => BagConfig {
            metadata_version: version.unwrap_or(MetadataVersion::V8),
            compression: earlier
                .compression
                .or_else(|| {
                    prefix
                        .first_chunk_compression
                        .as_deref()
                        .and_then(compression_of)
                })
                .unwrap_or(ChunkCompression::Zstd),
            ..BagConfig::default()
        },
    };
    // The rewritten file is one file, whatever the bag's limits were.
    writer_config.split = SplitConfig::default();
    let version_fixed = config.is_some() || version.is_some();
    let rewritten = if prefix.end == 0 {
        // Only part of the magic reached the disk (a split bag's last file).
        Rewritten {
            summary: None,
            file_messages: 0,
            stop_reason: Some(format!(
                "the file holds {} bytes, not even the MCAP magic",
                prefix.len
            )),
        }
    } else {
        rewrite_file(
            dir,
            last_path,
            prefix.complete,
            writer_config,
            version_fixed,
            &earlier,
        )?
    };
    report.stop_reason = rewritten.stop_reason;
    match rewritten.summary {
        Some(summary) => {
            report.files.push(RepairedFile {
                path: last_path.clone(),
                action: if prefix.complete {
                    FileRepair::Rewritten
                } else {
                    FileRepair::Repaired
                },
                message_count: rewritten.file_messages,
            });
            report.recovered_messages = summary.message_count;
            report.recovered_per_topic = summary.messages_per_topic;
        }
        None => {
            // A split bag whose last file holds no complete message: the bag is its earlier
            // files; metadata.yaml first, then the empty file goes.
            finish_from_summaries(dir, &earlier, version, config, &mut report)?;
            fs::remove_file(last_path).map_err(io_error(last_path))?;
            report.files.push(RepairedFile {
                path: last_path.clone(),
                action: FileRepair::RemovedEmpty,
                message_count: 0,
            });
            report.mcap_path = earlier_paths.last().expect("split").clone();
        }
    }
    Ok(report)
}

/// Writes metadata.yaml for a bag made of complete files only and fills the report's totals.
fn finish_from_summaries(
    dir: &Path,
    files: &Earlier,
    version: Option<MetadataVersion>,
    config: Option<&BagConfig>,
    report: &mut RepairReport,
) -> Result<(), BagError> {
    let defaults = BagConfig::default();
    let config = config.unwrap_or(&defaults);
    let version = version.unwrap_or(config.metadata_version);
    let mut metadata = files.metadata(version, &config.ros_distro);
    if metadata.files.len() == 1 {
        // A bag of one file: the single-file form (same text, as the writer writes it).
        metadata.files.clear();
    }
    write_atomically(&dir.join("metadata.yaml"), &metadata.to_file_yaml())?;
    report.recovered_per_topic = files.counts.clone();
    report.recovered_messages = files.counts.values().sum();
    Ok(())
}
