//! A writer killed mid-run loses at most its last chunk: truncations at many offsets, and
//! a real child process killed with SIGKILL, are repaired and counted back.
//!
//! Oracle: the MCAP specification's record framing and ChunkIndex records (chunk start
//! offset and length), from which the messages of every chunk fully on disk before a
//! truncation offset are known; a repaired bag must hold exactly those.

use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::process::{Command, Stdio};

use gearbox_sim_ros::msgs::builtin_interfaces::Time;
use gearbox_sim_ros::msgs::rosgraph_msgs::Clock;
use gearbox_sim_ros::msgs::std_msgs::Float64;
use gearbox_sim_ros::msgs::{RosType, from_cdr};
use gearbox_sim_ros::recording::{
    BagConfig, BagSummary, BagWriter, MetadataVersion, QosProfile, repair,
};
use yaml_rust2::YamlLoader;

const PERIOD_NS: u64 = 10_000_000;

/// Writes `count` Float64 (data = i) and Clock messages at 100 Hz, 200 ms chunks.
fn write_bag(dir: &Path, count: u64, version: MetadataVersion) {
    let config = BagConfig {
        chunk_duration_ns: 200_000_000,
        metadata_version: version,
        ..BagConfig::default()
    };
    write_bag_with(dir, count, config);
}

/// Writes `count` Float64 (data = i) and Clock messages at 100 Hz into a bag with `config`.
pub(crate) fn write_bag_with(dir: &Path, count: u64, config: BagConfig) -> BagSummary {
    let mut bag = BagWriter::create(dir, config).unwrap();
    let value = bag
        .add_topic::<Float64>("/value", &QosProfile::default())
        .unwrap();
    let clock = bag
        .add_topic::<Clock>("/clock", &QosProfile::clock())
        .unwrap();
    for i in 0..count {
        let t = i * PERIOD_NS;
        bag.write(value, &Float64 { data: i as f64 }, t).unwrap();
        bag.write(
            clock,
            &Clock {
                clock: Time::from_nanos(t as i64),
            },
            t,
        )
        .unwrap();
    }
    bag.finish().unwrap()
}

/// The `/value` payloads of a bag's MCAP in file order.
fn values_in(mcap_path: &Path) -> Vec<f64> {
    let bytes = std::fs::read(mcap_path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/value")
        .map(|m| from_cdr::<Float64>(&m.data).unwrap().data)
        .collect()
}

/// (topic, sequence, log time, publish time, payload) of every message in file order.
pub(crate) fn messages_in(mcap_path: &Path) -> Vec<(String, u32, u64, u64, Vec<u8>)> {
    let bytes = std::fs::read(mcap_path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .map(|m| {
            (
                m.channel.topic.clone(),
                m.sequence,
                m.log_time,
                m.publish_time,
                m.data.to_vec(),
            )
        })
        .collect()
}

fn metadata_count(dir: &Path) -> i64 {
    let text = std::fs::read_to_string(dir.join("metadata.yaml")).unwrap();
    let yaml = YamlLoader::load_from_str(&text).unwrap().remove(0);
    yaml["rosbag2_bagfile_information"]["message_count"]
        .as_i64()
        .unwrap()
}

#[test]
fn truncation_at_many_offsets_keeps_every_complete_chunk() {
    let temp = tempfile::tempdir().unwrap();
    let source = temp.path().join("source");
    write_bag(&source, 500, MetadataVersion::V8);
    let full = std::fs::read(source.join("source_0.mcap")).unwrap();
    let summary = mcap::read::Summary::read(&full).unwrap().unwrap();
    let chunks: Vec<(u64, u64)> = summary
        .chunk_indexes
        .iter()
        .map(|c| {
            // Messages per chunk: both topics have one message per 10 ms in the time range.
            let messages = 2 * ((c.message_end_time - c.message_start_time) / PERIOD_NS + 1);
            (c.chunk_start_offset + c.chunk_length, messages)
        })
        .collect();
    assert_eq!(chunks.len(), 25);
    let data_end = chunks.last().unwrap().0 as usize;
    let mut offsets: Vec<usize> = (8..data_end).step_by(data_end / 97).collect();
    for (end, _) in &chunks {
        offsets.extend([*end as usize - 1, *end as usize, *end as usize + 1]);
    }
    offsets.sort_unstable();
    offsets.dedup();
    for offset in offsets {
        let dir = temp.path().join(format!("cut_{offset}"));
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(dir.join("cut_0.mcap"), &full[..offset]).unwrap();
        let report = repair(&dir).unwrap();
        let expected: u64 = chunks
            .iter()
            .filter(|(end, _)| *end as usize <= offset)
            .map(|(_, messages)| messages)
            .sum();
        assert_eq!(report.recovered_messages, expected, "cut at {offset}");
        assert!(!report.was_complete);
        assert_eq!(report.original_bytes, offset as u64);
        let values = values_in(&dir.join("cut_0.mcap"));
        let prefix: Vec<f64> = (0..expected / 2).map(|i| i as f64).collect();
        assert!(values == prefix, "cut at {offset}: wrong values recovered");
        assert_eq!(metadata_count(&dir), expected as i64);
        assert!(!dir.join(".cut_0.mcap.repair.tmp").exists());
    }
}

#[test]
fn repairing_a_complete_bag_changes_nothing_it_holds() {
    let temp = tempfile::tempdir().unwrap();
    let dir = temp.path().join("whole");
    write_bag(&dir, 120, MetadataVersion::V9);
    let before_yaml = std::fs::read_to_string(dir.join("metadata.yaml")).unwrap();
    let before = messages_in(&dir.join("whole_0.mcap"));
    let report = repair(&dir).unwrap();
    assert!(report.was_complete);
    assert_eq!(report.discarded_tail_bytes, 0);
    assert_eq!(report.stop_reason, None);
    assert_eq!(report.recovered_per_topic["/value"], 120);
    assert_eq!(report.recovered_per_topic["/clock"], 120);
    // Same messages with the same times and sequence numbers, same metadata version
    // (detected from the channels' QoS metadata).
    assert!(messages_in(&dir.join("whole_0.mcap")) == before);
    assert_eq!(
        std::fs::read_to_string(dir.join("metadata.yaml")).unwrap(),
        before_yaml
    );
}

const CHILD_DIR_VAR: &str = "GEARBOX_SIM_BAG_KILL_CHILD_DIR";

/// In the child process: writes messages forever (bounded), printing how many messages
/// are in completed chunks each time a chunk is closed. In the parent: does nothing.
#[test]
fn child_writer_for_kill_test() {
    let Ok(dir) = std::env::var(CHILD_DIR_VAR) else {
        return;
    };
    let config = BagConfig {
        chunk_duration_ns: 100_000_000,
        ..BagConfig::default()
    };
    let mut bag = BagWriter::create(&dir, config).unwrap();
    let value = bag
        .add_topic::<Float64>("/value", &QosProfile::default())
        .unwrap();
    let mut stdout = std::io::stdout();
    for i in 0..2_000_000u64 {
        // A chunk closes before the message at each multiple of 10 (100 ms at 10 ms).
        if i > 0 && i % 10 == 0 {
            bag.write(value, &Float64 { data: i as f64 }, i * PERIOD_NS)
                .unwrap();
            writeln!(stdout, "flushed {i}").unwrap();
            stdout.flush().unwrap();
        } else {
            bag.write(value, &Float64 { data: i as f64 }, i * PERIOD_NS)
                .unwrap();
        }
    }
    panic!("the parent should have killed this writer");
}

/// Runs the child writer test `test` (this test binary, `env_var` = `dir`) until it reports
/// `flushed N` with N >= `messages`, then kills it with SIGKILL (`Child::kill` on Unix: no
/// destructor, no summary, maybe a partial chunk); returns that N.
pub(crate) fn run_child_writer_until(test: &str, env_var: &str, dir: &Path, messages: u64) -> u64 {
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", test, "--nocapture"])
        .env(env_var, dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let mut flushed = 0u64;
    while flushed < messages {
        let line = lines.next().expect("child output").unwrap();
        if let Some(count) = line.strip_prefix("flushed ") {
            flushed = count.parse().unwrap();
        }
    }
    child.kill().unwrap();
    child.wait().unwrap();
    flushed
}

#[test]
fn a_writer_killed_with_sigkill_loses_only_its_last_chunk() {
    let temp = tempfile::tempdir().unwrap();
    let dir = temp.path().join("killed");
    let flushed = run_child_writer_until(
        "bag_repair::child_writer_for_kill_test",
        CHILD_DIR_VAR,
        &dir,
        3000,
    );

    let report = repair(&dir).unwrap();
    assert!(!report.was_complete);
    // Every chunk reported closed before the kill is back, as a gap-free prefix.
    assert!(report.recovered_messages >= flushed, "{report:?}");
    let values = values_in(&dir.join("killed_0.mcap"));
    assert_eq!(values.len() as u64, report.recovered_messages);
    assert!(values.iter().enumerate().all(|(i, v)| *v == i as f64));
    assert_eq!(metadata_count(&dir), report.recovered_messages as i64);
    let yaml_text = std::fs::read_to_string(dir.join("metadata.yaml")).unwrap();
    assert!(yaml_text.contains(&Float64::type_hash().unwrap()));
}
