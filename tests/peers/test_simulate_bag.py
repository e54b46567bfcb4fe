"""Bags written by `gearbox_sim simulate --bag` read by independent decoders.

`simulate --bag` records every topic the node publishes (TopicBuilder) with sim-time stamps
and /clock. Checks: rosbags (AnyReader, Jazzy typestore, our types registered from the bag's
embedded definitions; it recomputes RIHS01 and must agree with the bag), mcap +
mcap-ros2-support (decoding from the embedded definitions), the two decoders agreeing field
by field on every message, `pymcap-cli doctor`, and metadata.yaml holding the keys rosbag2
requires for its version (rosbag2_storage yaml.hpp, Jazzy: >=3 compression_*, >=5 files,
>=6 custom_data, >=7 type_description_hash, >=8 ros_distro; QoS a string in v8, a list in v9).
A bag cut short (as a killed writer leaves it) is restored by `gearbox_sim bag repair`.
"""

import dataclasses
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from test_bags import embedded_types
from ruamel.yaml import YAML
from conftest import built

REPO = Path(__file__).resolve().parents[2]
DURATION_S = 1.0
TOPICS = {
    "/gearbox/imu/data_raw": "sensor_msgs/msg/Imu",
    "/gearbox/vibration": "gearbox_sim/msg/VibrationBatch",
    "/gearbox/fault_features": "gearbox_sim/msg/GearFaultFeatures",
    "/gearbox/ground_truth": "gearbox_sim/msg/GearboxState",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
    "/clock": "rosgraph_msgs/msg/Clock",
    "/gearbox/spectrum": "gearbox_sim/msg/GearSpectrum",
}


def binary():
    return built("gearbox_sim", "GEARBOX_SIM_BIN")


def simulate_bag(directory, *extra):
    result = subprocess.run(
        [str(binary()), "simulate", "--duration-s", str(DURATION_S), "--crack-depth-m", "0.001",
         "--load-torque-nm", "50", "--seed", "3", "--bag", str(directory),
         "--bag-chunk-s", "0.2", *extra],
        capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return directory


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp("simulate_bags")
    return {8: simulate_bag(root / "v8"), 9: simulate_bag(root / "v9", "--bag-version", "9")}


def mcap_file(bag):
    files = list(bag.glob("*.mcap"))
    assert len(files) == 1
    return files[0]


def typestore_for(mcap_path):
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with open(mcap_path, "rb") as f:
        summary = make_reader(f).get_summary()
    for schema in summary.schemas.values():
        if schema.name.startswith("gearbox_sim/"):
            typestore.register(embedded_types(schema.name, schema.data.decode()))
    return typestore


def read_rosbags(bag):
    typestore = typestore_for(mcap_file(bag))
    out = []
    with AnyReader([bag], default_typestore=typestore) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        for connection in reader.connections:
            assert connection.digest == typestore.hash_rihs01(connection.msgtype), \
                connection.msgtype
        for connection, timestamp, raw in reader.messages():
            out.append((connection.topic, timestamp,
                        reader.deserialize(raw, connection.msgtype)))
    return topics, out


def same(a, b, path):
    """Compares a rosbags message (dataclasses, numpy arrays) with a mcap_ros2 one."""
    if dataclasses.is_dataclass(a):
        # Message fields only: ROS field names are lowercase, constants (DiagnosticStatus.OK)
        # uppercase, and mcap_ros2 objects do not carry constants.
        for field in dataclasses.fields(a):
            if field.name == "__msgtype__" or field.name.isupper():
                continue
            same(getattr(a, field.name), getattr(b, field.name), f"{path}.{field.name}")
    elif isinstance(a, (list, tuple, np.ndarray)):
        a, b = list(a), list(b)
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{path}[{i}]")
    elif isinstance(a, (float, np.floating)):
        assert (math.isnan(a) and math.isnan(b)) or float(a) == float(b), f"{path}: {a} {b}"
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


@pytest.mark.parametrize("version", [8, 9])
def test_rosbags_and_mcap_ros2_agree_on_every_field(bags, version):
    bag = bags[version]
    topics, from_rosbags = read_rosbags(bag)
    assert topics == TOPICS
    from_mcap = [(m.channel.topic, m.log_time_ns, m.ros_msg)
                 for m in read_ros2_messages(str(mcap_file(bag)))]
    assert len(from_rosbags) == len(from_mcap)
    key = lambda item: (item[1], item[0])  # noqa: E731
    for (ta, la, a), (tb, lb, b) in zip(sorted(from_rosbags, key=key, reverse=False),
                                        sorted(from_mcap, key=key)):
        assert (ta, la) == (tb, lb)
    # Same order within a topic (sequence order) in both readers.
    for topic in TOPICS:
        a = [m for t, _, m in from_rosbags if t == topic]
        b = [m for t, _, m in from_mcap if t == topic]
        assert len(a) == len(b) > 0, topic
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{topic}[{i}]")


def test_messages_carry_the_simulated_run(bags):
    _, messages = read_rosbags(bags[8])
    by_topic = {}
    for topic, log_time, msg in messages:
        by_topic.setdefault(topic, []).append((log_time, msg))
    # Sim time from 0; one /clock tick per 10 ms vibration batch.
    clock = by_topic["/clock"]
    assert clock[0][0] == 0
    assert len(clock) == round(DURATION_S / 0.01)
    # Every sensor sample once, contiguous, at the ADXL1002 preset's 20 kHz.
    batches = [m for _, m in by_topic["/gearbox/vibration"]]
    assert all(b.sample_rate_hz == 20000.0 for b in batches)
    assert all(b.header.frame_id == "imu_link" for b in batches)
    index = 0
    for b in batches:
        assert b.first_sample_index == index
        index += len(b.accel_y_mps2)
    assert index == round(DURATION_S * 20000)
    # The ground truth is the configuration given on the command line.
    truths = [m for _, m in by_topic["/gearbox/ground_truth"]]
    assert all(t.crack_depth_m == 0.001 and t.load_torque_nm == 50.0 for t in truths)
    assert all(t.cracked_gear == "driven" for t in truths)
    # Log time = the stamp for sim-time bags (content complete at its stamp or later).
    for topic, log_time, msg in messages:
        if hasattr(msg, "header"):
            stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            assert stamp <= log_time, topic


@pytest.mark.parametrize("version", [8, 9])
def test_metadata_has_what_rosbag2_requires(bags, version):
    bag = bags[version]
    info = YAML(typ="safe").load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == version
    for key in ["storage_identifier", "duration", "starting_time", "message_count",
                "topics_with_message_count", "compression_format", "compression_mode",
                "relative_file_paths", "files", "custom_data", "ros_distro"]:
        assert key in info, key
    assert info["storage_identifier"] == "mcap"
    assert info["relative_file_paths"] == [mcap_file(bag).name]
    with open(mcap_file(bag), "rb") as f:
        summary = make_reader(f).get_summary()
    channels = {c.topic: c for c in summary.channels.values()}
    total = 0
    for entry in info["topics_with_message_count"]:
        meta = entry["topic_metadata"]
        qos = meta["offered_qos_profiles"]
        if version == 8:
            assert isinstance(qos, str) and "history: " in qos
        else:
            assert isinstance(qos, list) and qos[0]["history"] in ("keep_last", "keep_all")
        channel = channels[meta["name"]]
        assert meta["type_description_hash"] == channel.metadata["topic_type_hash"]
        assert meta["type_description_hash"].startswith("RIHS01_")
        assert entry["message_count"] == summary.statistics.channel_message_counts[channel.id]
        total += entry["message_count"]
    assert info["message_count"] == total == summary.statistics.message_count


@pytest.mark.parametrize("version", [8, 9])
def test_pymcap_cli_doctor_passes(bags, version):
    cli = Path(sys.executable).parent / "pymcap-cli"
    command = [sys.executable, str(cli)] if cli.exists() else ["pymcap-cli"]
    result = subprocess.run([*command, "doctor", str(mcap_file(bags[version]))],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "passed MCAP" in result.stdout, result.stdout


def test_repaired_truncated_bag_reads(bags, tmp_path):
    """A bag cut in its middle (no summary, no footer, a partial chunk) as a SIGKILL leaves
    it: after `bag repair` rosbags reads it and its messages are the first ones of the
    complete bag."""
    whole = bags[8]
    cut = tmp_path / "cut"
    cut.mkdir()
    data = mcap_file(whole).read_bytes()
    (cut / "cut_0.mcap").write_bytes(data[: len(data) * 2 // 3])
    result = subprocess.run([str(binary()), "bag", "repair", str(cut)],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "status: repaired" in result.stdout
    _, repaired = read_rosbags(cut)
    _, complete = read_rosbags(whole)
    assert 0 < len(repaired) < len(complete)
    for topic in TOPICS:
        a = [m for t, _, m in repaired if t == topic]
        b = [m for t, _, m in complete if t == topic]
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{topic}[{i}]")
    shutil.rmtree(cut)
