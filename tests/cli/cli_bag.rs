//! `simulate --bag` and `bag repair` from the outside: deterministic bytes, the metadata
//! version asked for, repair exit codes, and crash safety measured on a SIGKILLed writer.
//!
//! Crash safety (the contract in `recording`): each finished chunk is handed to the OS at
//! once, so a killed writer loses at most the chunk it was filling (`--bag-chunk-s` of log
//! time). The test measures it: `simulate` pushes each block to the bag before it writes that
//! block's CSV rows, so the last CSV row on disk at the kill is a lower bound of what reached
//! the bag writer; the repaired bag must reach to within one chunk of it, and its messages
//! must be exactly the first messages of an uninterrupted run (same seed, same bytes).

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_gearbox_sim");

fn simulate_bag(dir: &Path, extra: &[&str]) {
    let output = Command::new(BIN)
        .args(["simulate", "--duration-s", "0.3", "--bag"])
        .arg(dir)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(output.stdout.is_empty(), "no CSV on stdout with --bag");
}

/// (topic, sequence-ordered (log time, payload)) of every message of an MCAP file.
fn messages(path: &Path) -> BTreeMap<String, Vec<(u64, Vec<u8>)>> {
    let bytes = fs::read(path).unwrap();
    let mut out: BTreeMap<String, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        out.entry(message.channel.topic.clone())
            .or_default()
            .push((message.log_time, message.data.into_owned()));
    }
    out
}

#[test]
fn simulate_bag_is_byte_identical_across_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a");
    simulate_bag(&a, &["--seed", "4"]);
    // Same directory name, so the MCAP file names (and metadata) are comparable.
    let b = tmp.path().join("second").join("a");
    fs::create_dir_all(b.parent().unwrap()).unwrap();
    simulate_bag(&b, &["--seed", "4"]);
    assert_eq!(
        fs::read(a.join("a_0.mcap")).unwrap(),
        fs::read(b.join("a_0.mcap")).unwrap()
    );
    assert_eq!(
        fs::read(a.join("metadata.yaml")).unwrap(),
        fs::read(b.join("metadata.yaml")).unwrap()
    );
    let topics = messages(&a.join("a_0.mcap"));
    for topic in [
        "/gearbox/imu/data_raw",
        "/gearbox/vibration",
        "/gearbox/ground_truth",
        "/diagnostics",
        "/clock",
    ] {
        assert!(
            topics.contains_key(topic),
            "{topic} missing: {:?}",
            topics.keys()
        );
    }
    // Sim time: the bag starts at t = 0.
    assert_eq!(topics["/clock"][0].0, 0);
    // Another seed, other sensor noise.
    let c = tmp.path().join("c");
    simulate_bag(&c, &["--seed", "5"]);
    assert_ne!(
        messages(&c.join("c_0.mcap"))["/gearbox/vibration"],
        topics["/gearbox/vibration"]
    );
}

#[test]
fn bag_version_9_on_request() {
    let tmp = tempfile::tempdir().unwrap();
    let v9 = tmp.path().join("v9");
    simulate_bag(&v9, &["--bag-version", "9"]);
    let text = fs::read_to_string(v9.join("metadata.yaml")).unwrap();
    assert!(text.contains("version: 9"), "{text}");
    assert!(text.contains("history: keep_last"), "{text}");
    let output = Command::new(BIN)
        .args(["simulate", "--bag-version", "7", "--bag"])
        .arg(tmp.path().join("v7"))
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("--bag-version"));
}

#[test]
fn repair_exit_codes() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = Command::new(BIN)
        .args(["bag", "repair"])
        .arg(tmp.path().join("nope"))
        .output()
        .unwrap();
    assert_eq!(missing.status.code(), Some(2));
    let empty = tmp.path().join("empty");
    fs::create_dir(&empty).unwrap();
    let output = Command::new(BIN)
        .args(["bag", "repair"])
        .arg(&empty)
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("found 0"));
    let bag = tmp.path().join("whole");
    simulate_bag(&bag, &[]);
    let before = messages(&bag.join("whole_0.mcap"));
    let output = Command::new(BIN)
        .args(["bag", "repair"])
        .arg(&bag)
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(0));
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("status: complete"), "{stdout}");
    let total: usize = before.values().map(Vec::len).sum();
    assert!(
        stdout.contains(&format!("recovered: {total} messages")),
        "{stdout}"
    );
    assert_eq!(messages(&bag.join("whole_0.mcap")), before);
}

fn last_csv_time_s(path: &Path) -> Option<f64> {
    let text = fs::read_to_string(path).ok()?;
    // The last line may be cut mid-row: take the last complete one.
    let complete = &text[..text.rfind('\n')?];
    let line = complete.lines().last()?;
    line.split(',').next()?.parse().ok()
}

#[test]
fn a_killed_simulate_loses_at_most_the_open_chunk() {
    let tmp = tempfile::tempdir().unwrap();
    let bag = tmp.path().join("killed");
    let csv = tmp.path().join("rows.csv");
    let chunk_s = 0.25;
    let mut child = Command::new(BIN)
        .args([
            "simulate",
            "--duration-s",
            "600",
            "--seed",
            "9",
            "--bag-chunk-s",
            &chunk_s.to_string(),
            "--out",
        ])
        .arg(&csv)
        .arg("--bag")
        .arg(&bag)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(300);
    while last_csv_time_s(&csv).is_none_or(|t| t < 1.2) && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let reached_s = last_csv_time_s(&csv).expect("rows were written");
    assert!(reached_s >= 1.2, "the writer never got going");
    assert!(
        !bag.join("metadata.yaml").exists(),
        "a killed writer wrote no metadata"
    );

    let output = Command::new(BIN)
        .args(["bag", "repair"])
        .arg(&bag)
        .output()
        .unwrap();
    assert_eq!(
        output.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("status: repaired"), "{stdout}");
    let metadata = fs::read_to_string(bag.join("metadata.yaml")).unwrap();
    assert!(metadata.contains("version: 8"), "{metadata}");
    let recovered = messages(&bag.join("killed_0.mcap"));

    // What was recovered reaches to within one chunk of what the writer had been given.
    let vibration = &recovered["/gearbox/vibration"];
    let last_s = vibration.last().unwrap().0 as f64 * 1e-9;
    eprintln!(
        "killed at >= {reached_s} s simulated; recovered up to {last_s} s ({} vibration batches)",
        vibration.len()
    );
    assert!(
        last_s >= reached_s - chunk_s - 0.05,
        "recovered up to {last_s} s, the writer had reached {reached_s} s"
    );

    // And it is exactly the start of an uninterrupted run.
    let reference_dir = tmp.path().join("reference");
    let output = Command::new(BIN)
        .args(["simulate", "--seed", "9", "--duration-s"])
        .arg(format!("{}", reached_s + 0.5))
        .arg("--bag")
        .arg(&reference_dir)
        .output()
        .unwrap();
    assert!(output.status.success());
    let reference = messages(&reference_dir.join("reference_0.mcap"));
    let mut counted = 0;
    for (topic, got) in &recovered {
        let want = &reference[topic];
        assert!(got.len() <= want.len(), "{topic}");
        assert!(
            got[..] == want[..got.len()],
            "{topic}: not a prefix of the reference"
        );
        counted += got.len();
    }
    let in_metadata = format!("message_count: {counted}");
    assert!(metadata.contains(&in_metadata), "{metadata}");
}

#[test]
fn repair_of_a_split_bag_keeps_its_complete_files() {
    let tmp = tempfile::tempdir().unwrap();
    let bag = tmp.path().join("split");
    let output = Command::new(BIN)
        .args([
            "simulate",
            "--duration-s",
            "2.5",
            "--bag-max-duration-s",
            "1",
        ])
        .args(["--bag-chunk-s", "0.1"])
        .arg("--bag")
        .arg(&bag)
        .output()
        .unwrap();
    assert!(output.status.success());
    let names = ["split_0.mcap", "split_1.mcap", "split_2.mcap"];
    let complete: Vec<Vec<u8>> = names
        .iter()
        .map(|n| fs::read(bag.join(n)).unwrap())
        .collect();
    // As a SIGKILL in the last file leaves it: no metadata.yaml, the last file cut.
    fs::remove_file(bag.join("metadata.yaml")).unwrap();
    fs::write(bag.join(names[2]), &complete[2][..complete[2].len() / 2]).unwrap();
    let repair = |dir: &Path| {
        Command::new(BIN)
            .args(["bag", "repair"])
            .arg(dir)
            .output()
            .unwrap()
    };
    let output = repair(&bag);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert_eq!(output.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("status: repaired"), "{stdout}");
    for name in &names[..2] {
        assert!(stdout.contains(&format!("file: {name} kept ")), "{stdout}");
    }
    assert!(stdout.contains("file: split_2.mcap repaired "), "{stdout}");
    for (name, bytes) in names[..2].iter().zip(&complete) {
        assert!(
            fs::read(bag.join(name)).unwrap() == *bytes,
            "{name} changed"
        );
    }
    let metadata = fs::read_to_string(bag.join("metadata.yaml")).unwrap();
    assert!(
        metadata.contains("relative_file_paths: [split_0.mcap, split_1.mcap, split_2.mcap]"),
        "{metadata}"
    );
    let total: usize = names
        .iter()
        .map(|n| messages(&bag.join(n)).values().map(Vec::len).sum::<usize>())
        .sum();
    assert!(
        stdout.contains(&format!("recovered: {total} messages")),
        "{stdout}"
    );
    assert!(
        metadata.contains(&format!("  message_count: {total}\n")),
        "{metadata}"
    );

    // A cut file that is not the last: refused (exit 2), the file named, nothing changed.
    fs::write(bag.join(names[1]), &complete[1][..complete[1].len() / 2]).unwrap();
    let output = repair(&bag);
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("split_1.mcap") && stderr.contains("not the last file"),
        "{stderr}"
    );
    assert_eq!(
        fs::read(bag.join(names[1])).unwrap().len(),
        complete[1].len() / 2
    );
}
