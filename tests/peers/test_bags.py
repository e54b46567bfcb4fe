"""Bags written by gearbox_sim read field by field by independent decoders.

The Rust fixture (tests/bag_peer_fixture.rs) writes two bags (metadata v8 and v9) with
Imu, Clock, DiagnosticArray, Float64 and our three types, and expected.json with every
message as written. Readers: rosbags (AnyReader, Jazzy typestore, our types registered
from the bag's embedded definitions; it also recomputes RIHS01 hashes), mcap +
mcap-ros2-support (read_ros2_messages, decoding from the embedded definitions), and
`pymcap-cli doctor` (MCAP specification conformance).

A split bag (`gearbox_sim simulate --bag-max-duration-s`) as a killed writer leaves it (no
metadata.yaml; the last file cut short, or holding only its header) is restored by
`gearbox_sim bag repair` and read by the same readers: its messages are the first ones of the
uninterrupted bag, its complete files unchanged, metadata.yaml's `files` agree with the files.
"""

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from ruamel.yaml import YAML
from conftest import built

REPO = Path(__file__).resolve().parents[2]
BAGS = ["peer_v8", "peer_v9"]
RULE = "\n" + "=" * 80 + "\n"


@pytest.fixture(scope="module")
def bag_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("bags")
    cargo = os.environ.get("CARGO", "cargo")
    result = subprocess.run(
        [cargo, "test", "--quiet", "-p", "gearbox_sim_ros", "--test", "integration", "--",
         "--exact", "bag_peer_fixture::write_peer_bags"],
        cwd=REPO, env={**os.environ, "GEARBOX_SIM_PEER_BAG_DIR": str(root)},
        capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    return root


def expected_messages(root, name):
    return json.loads((root / f"{name}.expected.json").read_text())


def assert_same(actual, expected, path="msg"):
    """Compares a decoded message (object, list, numpy array, scalar) with JSON."""
    if isinstance(expected, dict):
        for key, value in expected.items():
            assert_same(getattr(actual, key), value, f"{path}.{key}")
    elif isinstance(expected, list):
        actual = list(actual)
        assert len(actual) == len(expected), f"{path}: length {len(actual)}"
        for i, (a, e) in enumerate(zip(actual, expected)):
            assert_same(a, e, f"{path}[{i}]")
    elif isinstance(expected, bool):
        assert bool(actual) is expected, path
    elif isinstance(expected, float):
        # float32 arrays: compare to float32 precision.
        assert math.isclose(float(actual), expected, rel_tol=1e-6, abs_tol=1e-12), \
            f"{path}: {actual} != {expected}"
    else:
        assert actual == expected, f"{path}: {actual!r} != {expected!r}"


def jazzy_typestore_with_embedded_types(mcap_path):
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with open(mcap_path, "rb") as f:
        summary = make_reader(f).get_summary()
    for schema in summary.schemas.values():
        if schema.name.startswith("gearbox_sim/"):
            typestore.register(embedded_types(schema.name, schema.data.decode()))
    return typestore


def embedded_types(schema_name, text):
    """The root type of a ros2msg schema and its gearbox_sim dependencies (GearboxState's
    GearFault); the standard ones are in the Jazzy store already."""
    root, *deps = text.split(RULE)
    types = get_types_from_msg(root, schema_name)
    for dep in deps:
        header, _, body = dep.partition("\n")
        pkg, typ = header.removeprefix("MSG: ").split("/")
        if pkg == "gearbox_sim":
            types.update(get_types_from_msg(body, f"{pkg}/msg/{typ}"))
    return types


@pytest.mark.parametrize("name", BAGS)
def test_rosbags_reads_every_field(bag_root, name):
    bag = bag_root / name
    typestore = jazzy_typestore_with_embedded_types(bag / f"{name}_0.mcap")
    expected = expected_messages(bag_root, name)
    seen = []
    with AnyReader([bag], default_typestore=typestore) as reader:
        assert reader.message_count == len(expected)
        for connection in reader.connections:
            # rosbags recomputes RIHS01 from the definitions: ours must agree.
            assert connection.digest == typestore.hash_rihs01(connection.msgtype), \
                connection.msgtype
        for connection, timestamp, raw in reader.messages():
            seen.append((connection.topic, timestamp,
                         reader.deserialize(raw, connection.msgtype)))
    key = lambda item: (item[1], item[0])  # noqa: E731
    seen.sort(key=key)
    expected.sort(key=lambda e: (e["log_time"], e["topic"]))
    assert [s[0] for s in seen] == [e["topic"] for e in expected]
    for (topic, timestamp, msg), want in zip(seen, expected):
        assert timestamp == want["log_time"]
        assert_same(msg, want["msg"], topic)


@pytest.mark.parametrize("name", BAGS)
def test_mcap_ros2_support_reads_every_field(bag_root, name):
    mcap_path = bag_root / name / f"{name}_0.mcap"
    expected = expected_messages(bag_root, name)
    seen = [(m.channel.topic, m.log_time_ns, m.ros_msg)
            for m in read_ros2_messages(str(mcap_path))]
    assert len(seen) == len(expected)
    for (topic, log_time, msg), want in zip(seen, expected):
        assert (topic, log_time) == (want["topic"], want["log_time"])
        assert_same(msg, want["msg"], topic)
    with open(mcap_path, "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary.statistics.message_count == len(expected)
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    assert "serialized_metadata" in metadata["rosbag2"]


@pytest.mark.parametrize("name", BAGS)
def test_pymcap_cli_doctor_passes(bag_root, name):
    mcap_path = bag_root / name / f"{name}_0.mcap"
    cli = Path(sys.executable).parent / "pymcap-cli"
    command = str(cli) if cli.exists() else "pymcap-cli"
    result = subprocess.run([command, "doctor", str(mcap_path)],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "passed MCAP" in result.stdout, result.stdout


def gearbox_sim():
    return built("gearbox_sim", "GEARBOX_SIM_BIN")


@pytest.fixture(scope="module")
def split_bag(tmp_path_factory):
    """An uninterrupted split bag of three files (1 s each, 0.1 s chunks)."""
    bag = tmp_path_factory.mktemp("split") / "split"
    result = subprocess.run(
        [gearbox_sim(), "simulate", "--duration-s", "2.5", "--bag", bag,
         "--bag-max-duration-s", "1", "--bag-chunk-s", "0.1"],
        capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in bag.glob("*.mcap")) == [f"split_{i}.mcap" for i in range(3)]
    return bag


def bag_info(bag):
    text = (bag / "metadata.yaml").read_text()
    return YAML(typ="safe").load(text)["rosbag2_bagfile_information"]


def rosbags_messages(bag):
    """(topic, log time, raw CDR) of every message, in log-time order, each decoded by rosbags
    (the bag's own types registered from its embedded definitions)."""
    typestore = jazzy_typestore_with_embedded_types(next(bag.glob("*_0.mcap")))
    out = []
    with AnyReader([bag], default_typestore=typestore) as reader:
        for connection, timestamp, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            out.append((connection.topic, timestamp, bytes(raw)))
        assert reader.message_count == len(out)
    return out


def per_topic(messages):
    topics = {}
    for topic, timestamp, raw in messages:
        topics.setdefault(topic, []).append((timestamp, raw))
    return topics


def killed_copy(split_bag, tmp_path, keep_last_bytes):
    """The bag as a writer killed in its last file leaves it: no metadata.yaml, the last file
    cut to its first `keep_last_bytes(data)` bytes."""
    cut = tmp_path / "split"
    shutil.copytree(split_bag, cut)
    (cut / "metadata.yaml").unlink()
    last = cut / "split_2.mcap"
    data = last.read_bytes()
    last.write_bytes(data[:keep_last_bytes(data)])
    return cut


def repair(bag):
    result = subprocess.run([gearbox_sim(), "bag", "repair", bag], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


def assert_files_agree_with_metadata(bag):
    """metadata.yaml lists exactly the files on disk; each entry's count, start and duration
    are those of the file's messages (mcap reader), and the totals add up."""
    info = bag_info(bag)
    names = sorted(p.name for p in bag.glob("*.mcap"))
    assert info["relative_file_paths"] == names
    assert [f["path"] for f in info["files"]] == names
    starts, ends = [], []
    for entry in info["files"]:
        with open(bag / entry["path"], "rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            times = [m.log_time for _, _, m in reader.iter_messages()]
        assert summary.statistics.message_count == entry["message_count"] == len(times)
        assert entry["starting_time"]["nanoseconds_since_epoch"] == min(times)
        assert entry["duration"]["nanoseconds"] == max(times) - min(times)
        assert sum(1 for _ in read_ros2_messages(bag / entry["path"])) == len(times)
        starts.append(min(times))
        ends.append(max(times))
    assert info["message_count"] == sum(f["message_count"] for f in info["files"])
    assert info["message_count"] == sum(t["message_count"]
                                        for t in info["topics_with_message_count"])
    assert info["starting_time"]["nanoseconds_since_epoch"] == min(starts)
    assert info["duration"]["nanoseconds"] == max(ends) - min(starts)
    return info


def test_split_bag_killed_in_its_last_file_is_repaired_and_read(split_bag, tmp_path):
    cut = killed_copy(split_bag, tmp_path, lambda data: len(data) * 3 // 5)
    stdout = repair(cut)
    assert "status: repaired" in stdout
    assert "file: split_0.mcap kept" in stdout and "file: split_1.mcap kept" in stdout
    assert "file: split_2.mcap repaired" in stdout
    for name in ["split_0.mcap", "split_1.mcap"]:
        assert (cut / name).read_bytes() == (split_bag / name).read_bytes(), name
    info = assert_files_agree_with_metadata(cut)
    whole = per_topic(rosbags_messages(split_bag))
    repaired = per_topic(rosbags_messages(cut))
    assert set(repaired) == set(whole)
    lost = 0
    for topic, messages in repaired.items():
        # Exactly the first messages of the uninterrupted bag, bytes and times.
        assert messages == whole[topic][:len(messages)], topic
        lost += len(whole[topic]) - len(messages)
    assert lost > 0
    assert info["message_count"] == sum(map(len, repaired.values()))
    cli = Path(sys.executable).parent / "pymcap-cli"
    command = str(cli) if cli.exists() else "pymcap-cli"
    result = subprocess.run([command, "doctor", str(cut / "split_2.mcap")],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


def header_end(data):
    """End of the first record after the magic (the MCAP Header)."""
    length = int.from_bytes(data[9:17], "little")
    return 8 + 9 + length


@pytest.mark.parametrize("keep", ["nothing", "header"])
def test_split_bag_killed_between_files_is_repaired_and_read(split_bag, tmp_path, keep):
    cut = killed_copy(split_bag, tmp_path, (lambda d: 0) if keep == "nothing" else header_end)
    stdout = repair(cut)
    assert "file: split_2.mcap removed" in stdout, stdout
    assert not (cut / "split_2.mcap").exists()
    info = assert_files_agree_with_metadata(cut)
    assert info["relative_file_paths"] == ["split_0.mcap", "split_1.mcap"]
    whole = bag_info(split_bag)
    assert info["files"] == whole["files"][:2]
    messages = rosbags_messages(cut)
    assert len(messages) == sum(f["message_count"] for f in whole["files"][:2])
    first_two = [m for m in rosbags_messages(split_bag)
                 if m[1] < whole["files"][2]["starting_time"]["nanoseconds_since_epoch"]]
    assert sorted(messages) == sorted(first_two)
