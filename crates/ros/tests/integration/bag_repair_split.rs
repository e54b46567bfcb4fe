//! Repair of split bags (`<bag>_0.mcap`, `<bag>_1.mcap`, ...): a writer killed in its last
//! file, between files, or after its last file; bad input refused, naming the file, with
//! nothing changed.
//!
//! Oracles: the bag as its writer finished it (the files' bytes, metadata.yaml's `files`
//! entries and counts) and the MCAP specification's ChunkIndex records of the last file, from
//! which the messages of every chunk fully on disk before a truncation offset are known. A
//! killed writer leaves no metadata.yaml (it writes it at finish), so every cut bag here has
//! none.

use std::collections::BTreeMap;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use gearbox_sim_ros::msgs::from_cdr;
use gearbox_sim_ros::msgs::std_msgs::Float64;
use gearbox_sim_ros::recording::{
    BagConfig, BagError, BagWriter, ChunkCompression, FileRepair, MetadataVersion, QosProfile,
    SplitConfig, repair, repair_with,
};
use yaml_rust2::{Yaml, YamlLoader};

use crate::bag_repair::{messages_in, run_child_writer_until, write_bag_with};

const PERIOD_NS: u64 = 10_000_000;
/// 0.5 s files at 100 Hz: 50 messages per topic and file.
const FILE_NS: u64 = 500_000_000;

fn split_config(compression: ChunkCompression, version: MetadataVersion) -> BagConfig {
    BagConfig {
        chunk_duration_ns: 100_000_000,
        compression,
        metadata_version: version,
        split: SplitConfig {
            max_duration_ns: Some(FILE_NS),
            max_bytes: None,
        },
        ..BagConfig::default()
    }
}

/// Writes `count` Float64 (data = i) and Clock messages at 100 Hz into a split bag of 0.5 s
/// files with 0.1 s chunks; returns its files.
fn write_split_bag(
    dir: &Path,
    count: u64,
    compression: ChunkCompression,
    version: MetadataVersion,
) -> Vec<PathBuf> {
    write_bag_with(dir, count, split_config(compression, version)).mcap_paths
}

/// Every file of a directory (name -> bytes).
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, fs::read(&p).unwrap())
        })
        .collect()
}

/// A copy of `from` (its files only) in a new directory `to`.
fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir(to).unwrap();
    for (name, bytes) in snapshot(from) {
        fs::write(to.join(name), bytes).unwrap();
    }
}

fn metadata(dir: &Path) -> Yaml {
    let text = fs::read_to_string(dir.join("metadata.yaml")).unwrap();
    YamlLoader::load_from_str(&text).unwrap().remove(0)["rosbag2_bagfile_information"].clone()
}

/// metadata.yaml's `files`: (path, starting time, duration, message count).
fn files_of(info: &Yaml) -> Vec<(String, i64, i64, i64)> {
    info["files"]
        .as_vec()
        .unwrap()
        .iter()
        .map(|f| {
            (
                f["path"].as_str().unwrap().to_string(),
                f["starting_time"]["nanoseconds_since_epoch"]
                    .as_i64()
                    .unwrap(),
                f["duration"]["nanoseconds"].as_i64().unwrap(),
                f["message_count"].as_i64().unwrap(),
            )
        })
        .collect()
}

fn topic_counts(info: &Yaml) -> BTreeMap<String, i64> {
    info["topics_with_message_count"]
        .as_vec()
        .unwrap()
        .iter()
        .map(|t| {
            (
                t["topic_metadata"]["name"].as_str().unwrap().to_string(),
                t["message_count"].as_i64().unwrap(),
            )
        })
        .collect()
}

fn name(path: &Path) -> String {
    path.file_name().unwrap().to_string_lossy().into_owned()
}

/// The `rosbag2` metadata record of an MCAP file, as metadata.yaml would hold it.
fn rosbag2_record_as_file_yaml(mcap_path: &Path) -> String {
    let bytes = fs::read(mcap_path).unwrap();
    let summary = mcap::read::Summary::read(&bytes).unwrap().unwrap();
    let index = summary
        .metadata_indexes
        .iter()
        .find(|m| m.name == "rosbag2")
        .unwrap();
    let record = mcap::read::metadata(&bytes, index).unwrap();
    let inner = &record.metadata["serialized_metadata"];
    let mut out = String::from("rosbag2_bagfile_information:\n");
    for line in inner.lines() {
        out.push_str("  ");
        out.push_str(line);
        out.push('\n');
    }
    out
}

#[test]
fn a_complete_split_bag_is_kept_byte_for_byte() {
    let temp = tempfile::tempdir().unwrap();
    let dir = temp.path().join("whole");
    let paths = write_split_bag(&dir, 230, ChunkCompression::Zstd, MetadataVersion::V8);
    assert_eq!(paths.len(), 5);
    let written = snapshot(&dir);
    let report = repair(&dir).unwrap();
    assert!(report.was_complete);
    assert_eq!(report.recovered_messages, 460);
    assert_eq!(report.recovered_per_topic["/value"], 230);
    assert_eq!(report.mcap_path, paths[4]);
    assert_eq!(report.discarded_tail_bytes, 0);
    let actions: Vec<(FileRepair, u64)> = report
        .files
        .iter()
        .map(|f| (f.action, f.message_count))
        .collect();
    assert_eq!(
        actions,
        [100, 100, 100, 100, 60].map(|n| (FileRepair::Kept, n))
    );
    assert!(snapshot(&dir) == written, "a complete bag changed");

    // Killed after its last file was closed, before metadata.yaml: written back, same bytes.
    fs::remove_file(dir.join("metadata.yaml")).unwrap();
    repair(&dir).unwrap();
    assert!(
        snapshot(&dir) == written,
        "metadata.yaml differs from the writer's"
    );
}

#[test]
fn a_split_bag_whose_last_file_is_missing_lists_the_files_left() {
    let temp = tempfile::tempdir().unwrap();
    let dir = temp.path().join("gone");
    let paths = write_split_bag(&dir, 230, ChunkCompression::Zstd, MetadataVersion::V8);
    let original = metadata(&dir);
    // Killed after closing file 3 and before creating file 4: no file 4, no metadata.yaml.
    fs::remove_file(&paths[4]).unwrap();
    fs::remove_file(dir.join("metadata.yaml")).unwrap();
    let kept = snapshot(&dir);
    let report = repair(&dir).unwrap();
    assert!(report.was_complete);
    assert_eq!(report.files.len(), 4);
    assert_eq!(report.recovered_messages, 400);
    let info = metadata(&dir);
    assert_eq!(files_of(&info), files_of(&original)[..4]);
    assert_eq!(info["message_count"].as_i64(), Some(400));
    assert_eq!(info["starting_time"], original["starting_time"]);
    // The last message kept is the one of 1.99 s.
    assert_eq!(
        info["duration"]["nanoseconds"].as_i64(),
        Some(199 * PERIOD_NS as i64)
    );
    assert_eq!(
        topic_counts(&info),
        BTreeMap::from([("/clock".into(), 200), ("/value".into(), 200)])
    );
    let names: Vec<&str> = info["relative_file_paths"]
        .as_vec()
        .unwrap()
        .iter()
        .map(|p| p.as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        paths[..4].iter().map(|p| name(p)).collect::<Vec<_>>()
    );
    let mut after = snapshot(&dir);
    after.remove("metadata.yaml");
    assert!(after == kept);
}

/// Offsets in the last file where records end: the header's end and the first chunk's start.
fn header_and_first_chunk(bytes: &[u8]) -> (usize, usize) {
    let mut position = 8;
    let mut header_end = None;
    loop {
        let op = bytes[position];
        let len = u64::from_le_bytes(bytes[position + 1..position + 9].try_into().unwrap());
        if op == mcap::records::op::CHUNK {
            return (header_end.unwrap(), position);
        }
        position += 9 + len as usize;
        header_end.get_or_insert(position);
    }
}

#[test]
fn a_split_bag_cut_in_its_last_file_keeps_the_others_and_every_complete_chunk() {
    let temp = tempfile::tempdir().unwrap();
    let source = temp.path().join("source");
    let paths = write_split_bag(&source, 230, ChunkCompression::Zstd, MetadataVersion::V8);
    let original = metadata(&source);
    let original_files = files_of(&original);
    let last = fs::read(&paths[4]).unwrap();
    let last_messages = messages_in(&paths[4]);
    assert_eq!(last_messages.len(), 60);
    let summary = mcap::read::Summary::read(&last).unwrap().unwrap();
    let chunks: Vec<(usize, usize)> = summary
        .chunk_indexes
        .iter()
        .map(|c| {
            // Both topics have one message per 10 ms in the chunk's time range.
            let messages = 2 * ((c.message_end_time - c.message_start_time) / PERIOD_NS + 1);
            (
                (c.chunk_start_offset + c.chunk_length) as usize,
                messages as usize,
            )
        })
        .collect();
    assert_eq!(chunks.len(), 3);
    let data_end = chunks.last().unwrap().0;
    let (header_end, first_chunk) = header_and_first_chunk(&last);
    let mut offsets: Vec<usize> = (0..data_end).step_by(data_end / 37).collect();
    offsets.extend([0, 5, 8, header_end, first_chunk, data_end + 10]);
    for (end, _) in &chunks {
        offsets.extend([*end - 1, *end, *end + 1]);
    }
    offsets.sort_unstable();
    offsets.dedup();
    let earlier: BTreeMap<String, Vec<u8>> = snapshot(&source)
        .into_iter()
        .filter(|(n, _)| *n != name(&paths[4]) && n != "metadata.yaml")
        .collect();
    let mut removed_cases = 0;
    for offset in offsets {
        let dir = temp.path().join(format!("cut_{offset}"));
        fs::create_dir(&dir).unwrap();
        for (n, bytes) in &earlier {
            fs::write(dir.join(n), bytes).unwrap();
        }
        let cut_path = dir.join(name(&paths[4]));
        fs::write(&cut_path, &last[..offset]).unwrap();
        let report = repair(&dir).unwrap_or_else(|e| panic!("cut at {offset}: {e}"));
        let kept: usize = chunks
            .iter()
            .filter(|(end, _)| *end <= offset)
            .map(|(_, n)| n)
            .sum();
        assert!(!report.was_complete);
        assert_eq!(report.original_bytes, offset as u64);
        assert_eq!(
            report.recovered_messages,
            400 + kept as u64,
            "cut at {offset}"
        );
        assert_eq!(report.recovered_per_topic["/value"], 200 + kept as u64 / 2);
        assert!(
            !dir.join(format!(".{}.repair.tmp", name(&cut_path)))
                .exists()
        );
        for (n, bytes) in &earlier {
            if n.ends_with(".mcap") {
                assert!(fs::read(dir.join(n)).unwrap() == *bytes, "{n} changed");
            }
        }
        let info = metadata(&dir);
        let files = files_of(&info);
        assert_eq!(files[..4], original_files[..4], "cut at {offset}");
        assert_eq!(info["message_count"].as_i64(), Some(400 + kept as i64));
        assert_eq!(
            topic_counts(&info),
            BTreeMap::from([
                ("/clock".into(), 200 + kept as i64 / 2),
                ("/value".into(), 200 + kept as i64 / 2)
            ])
        );
        assert_eq!(info["starting_time"], original["starting_time"]);
        if kept == 0 {
            // Nothing complete in the last file: it goes, the bag is the four others.
            removed_cases += 1;
            assert!(!cut_path.exists(), "cut at {offset}");
            assert_eq!(files.len(), 4);
            assert_eq!(report.files[4].action, FileRepair::RemovedEmpty);
            assert_eq!(report.mcap_path, dir.join(name(&paths[3])));
            continue;
        }
        assert_eq!(report.files[4].action, FileRepair::Repaired);
        assert_eq!(report.files[4].message_count, kept as u64);
        // The first `kept` messages of the last file, sequence numbers and times included.
        let repaired = messages_in(&cut_path);
        assert!(repaired[..] == last_messages[..kept], "cut at {offset}");
        let last_time = last_messages[kept - 1].2 as i64;
        let start = original_files[4].1;
        assert_eq!(
            files[4],
            (name(&paths[4]), start, last_time - start, kept as i64)
        );
        assert_eq!(info["duration"]["nanoseconds"].as_i64(), Some(last_time));
        // The file's own rosbag2 record says what metadata.yaml says.
        assert_eq!(
            rosbag2_record_as_file_yaml(&cut_path),
            fs::read_to_string(dir.join("metadata.yaml")).unwrap()
        );
        // Repairing again keeps everything.
        let before = snapshot(&dir);
        let again = repair(&dir).unwrap();
        assert!(again.was_complete);
        assert!(
            snapshot(&dir) == before,
            "cut at {offset}: second repair changed it"
        );
    }
    // Empty, part of the magic, magic, header, header and schemas: all removed.
    assert!(removed_cases >= 5, "{removed_cases}");
}

#[test]
fn the_repaired_last_file_keeps_the_bags_compression_and_version() {
    let temp = tempfile::tempdir().unwrap();
    let dir = temp.path().join("lz4");
    let paths = write_split_bag(&dir, 230, ChunkCompression::Lz4, MetadataVersion::V9);
    let last = fs::read(&paths[4]).unwrap();
    fs::write(&paths[4], &last[..last.len() * 2 / 3]).unwrap();
    fs::remove_file(dir.join("metadata.yaml")).unwrap();
    let report = repair(&dir).unwrap();
    assert_eq!(report.files[4].action, FileRepair::Repaired);
    let repaired = fs::read(&paths[4]).unwrap();
    let summary = mcap::read::Summary::read(&repaired).unwrap().unwrap();
    assert!(summary.chunk_indexes.iter().all(|c| c.compression == "lz4"));
    let text = fs::read_to_string(dir.join("metadata.yaml")).unwrap();
    assert!(text.contains("version: 9"), "{text}");
    assert!(text.contains("history: keep_last"), "{text}");
}

/// Runs `repair` on a damaged copy of a good split bag and checks that it fails naming
/// `culprit` with `words` in the message, and that no file changed.
fn refused(
    temp: &Path,
    case: &str,
    damage: impl FnOnce(&Path, &[PathBuf]),
    culprit: &str,
    words: &str,
) -> BagError {
    let good = temp.join("good");
    if !good.exists() {
        write_split_bag(&good, 230, ChunkCompression::Zstd, MetadataVersion::V8);
    }
    let dir = temp.join(case);
    copy_dir(&good, &dir);
    let paths: Vec<PathBuf> = (0..5).map(|i| dir.join(format!("good_{i}.mcap"))).collect();
    damage(&dir, &paths);
    let before = snapshot(&dir);
    let error = repair(&dir).unwrap_err();
    let text = error.to_string();
    assert!(
        text.contains(&dir.join(culprit).display().to_string()) && text.contains(words),
        "{case}: {text}"
    );
    assert!(
        snapshot(&dir) == before,
        "{case}: a refused repair changed files"
    );
    error
}

#[test]
fn bad_split_bags_are_refused_naming_the_file_and_left_as_they_are() {
    let temp = tempfile::tempdir().unwrap();
    let temp = temp.path();
    let cut = |path: &Path| {
        let bytes = fs::read(path).unwrap();
        fs::write(path, &bytes[..bytes.len() / 2]).unwrap();
    };
    let error = refused(
        temp,
        "middle_cut",
        |dir, paths| {
            fs::remove_file(dir.join("metadata.yaml")).unwrap();
            cut(&paths[2]);
        },
        "good_2.mcap",
        "not the last file",
    );
    assert!(matches!(error, BagError::SplitBag { .. }));
    refused(
        temp,
        "gap",
        |dir, paths| {
            fs::remove_file(dir.join("metadata.yaml")).unwrap();
            fs::remove_file(&paths[1]).unwrap();
        },
        "good_1.mcap",
        "missing",
    );
    refused(
        temp,
        "listed_but_missing",
        |_, paths| fs::remove_file(&paths[4]).unwrap(),
        "good_4.mcap",
        "listed in metadata.yaml",
    );
    refused(
        temp,
        "stray",
        |dir, _| fs::write(dir.join("notes.mcap"), b"not a bag").unwrap(),
        "notes.mcap",
        "<bag>_<index>.mcap",
    );
    refused(
        temp,
        "garbage_last",
        |dir, paths| {
            fs::remove_file(dir.join("metadata.yaml")).unwrap();
            fs::write(&paths[4], vec![b'x'; 100]).unwrap();
        },
        "good_4.mcap",
        "not an MCAP file",
    );
    let error = refused(
        temp,
        "summary_damaged",
        |_, paths| {
            // One byte of file 1's summary section (its offset is in the footer).
            let mut bytes = fs::read(&paths[1]).unwrap();
            let footer = bytes.len() - 8 - 20;
            let start = u64::from_le_bytes(bytes[footer..footer + 8].try_into().unwrap());
            bytes[start as usize + 20] ^= 0xff;
            fs::write(&paths[1], bytes).unwrap();
        },
        "good_1.mcap",
        "CRC of its summary",
    );
    assert!(matches!(error, BagError::Unreadable { .. }));

    // The complete files keep their version: another one cannot be asked for.
    let dir = temp.join("version");
    copy_dir(&temp.join("good"), &dir);
    let before = snapshot(&dir);
    let config = BagConfig {
        metadata_version: MetadataVersion::V9,
        ..BagConfig::default()
    };
    let text = repair_with(&dir, &config).unwrap_err().to_string();
    assert!(
        text.contains("version 8") && text.contains("version 9"),
        "{text}"
    );
    assert!(snapshot(&dir) == before);
}

const CHILD_DIR_VAR: &str = "GEARBOX_SIM_SPLIT_BAG_KILL_CHILD_DIR";

/// In the child process: writes a split bag forever (bounded), printing how many messages
/// are in closed chunks each time one closes. In the parent: does nothing.
#[test]
fn child_split_writer_for_kill_test() {
    let Ok(dir) = std::env::var(CHILD_DIR_VAR) else {
        return;
    };
    let mut bag = BagWriter::create(
        &dir,
        split_config(ChunkCompression::Zstd, MetadataVersion::V8),
    )
    .unwrap();
    let value = bag
        .add_topic::<Float64>("/value", &QosProfile::default())
        .unwrap();
    let mut stdout = std::io::stdout();
    for i in 0..2_000_000u64 {
        bag.write(value, &Float64 { data: i as f64 }, i * PERIOD_NS)
            .unwrap();
        // Writing message i (i a multiple of 10) closed the chunk of messages ..i.
        if i > 0 && i % 10 == 0 {
            writeln!(stdout, "flushed {i}").unwrap();
            stdout.flush().unwrap();
        }
    }
    panic!("the parent should have killed this writer");
}

#[test]
fn a_split_writer_killed_with_sigkill_loses_only_its_last_chunk() {
    let temp = tempfile::tempdir().unwrap();
    let dir = temp.path().join("killed");
    // 3000 messages: 60 files of 0.5 s.
    let flushed = run_child_writer_until(
        "bag_repair_split::child_split_writer_for_kill_test",
        CHILD_DIR_VAR,
        &dir,
        3000,
    );
    assert!(!dir.join("metadata.yaml").exists());

    let report = repair(&dir).unwrap();
    assert!(report.recovered_messages >= flushed, "{report:?}");
    assert!(report.files.len() >= 60, "{} files", report.files.len());
    // Every file's values in order: one gap-free run 0, 1, 2, ...
    let info = metadata(&dir);
    let files = files_of(&info);
    let mut values = Vec::new();
    for (path, _, _, count) in &files {
        let in_file: Vec<f64> = messages_in(&dir.join(path))
            .iter()
            .map(|m| from_cdr::<Float64>(&m.4).unwrap().data)
            .collect();
        assert_eq!(in_file.len() as i64, *count, "{path}");
        values.extend(in_file);
    }
    assert_eq!(values.len() as u64, report.recovered_messages);
    assert!(values.iter().enumerate().all(|(i, v)| *v == i as f64));
    assert_eq!(
        info["message_count"].as_i64(),
        Some(report.recovered_messages as i64)
    );
}
