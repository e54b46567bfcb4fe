"""The Foxglove WebSocket server read by a second independent client: Foxglove's own
JavaScript library, `FoxgloveClient` of the npm package @foxglove/ws-protocol 0.8.0, over the
`ws` package 8.23.2 (pinned in tests/peers/js/package-lock.json; tests/run_all.sh installs them
with `npm ci` into target/peer-js).

tests/peers/js/foxglove_client.cjs connects with subprotocol `foxglove.sdk.v1` (the one the
`foxglove` crate 0.30.3 negotiates besides v1.1; it refuses the library's default name
`foxglove.websocket.v1` with HTTP 400), lets FoxgloveClient parse serverInfo, advertise and the
binary messageData frames, subscribes to `vibration` and `imu/data_raw` and prints what it got
as JSON. Here the schemas are checked against msg/ and Jazzy's definitions, and the payloads
decoded with `rosbags` from the advertised schemas and re-encoded byte for byte.

Runs inside the private network namespace (tests/peers/netns.sh); the server binds 127.0.0.1.
"""

import base64
import json
import math
import os
import shutil
import subprocess
from pathlib import Path

import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from conftest import built

REPO = Path(__file__).resolve().parents[2]
PEER_JS = Path(os.environ.get("GEARBOX_PEER_JS", REPO / "target" / "peer-js"))
CLIENT = REPO / "tests" / "peers" / "js" / "foxglove_client.cjs"
RULE = "\n" + "=" * 80 + "\n"
NS = "/gearbox_js"
VIBRATION = f"{NS}/vibration"
IMU = f"{NS}/imu/data_raw"
COUNT = 25


@pytest.fixture(scope="module")
def binary():
    return built("gearbox_sim", "GEARBOX_SIM_BIN")


@pytest.fixture(scope="module")
def node_js():
    node = shutil.which("node")
    if node is None:
        pytest.fail("node missing: tests/run_all.sh installs Node.js")
    for package in ["@foxglove/ws-protocol", "ws"]:
        if not (PEER_JS / "node_modules" / package / "package.json").exists():
            pytest.fail(f"{PEER_JS}/node_modules/{package} missing: run the `npm ci` step of "
                        "tests/run_all.sh")
    return node


@pytest.fixture(scope="module")
def received(binary, node_js):
    """What FoxgloveClient received from a running `node --no-dds --foxglove`."""
    port = 18775
    proc = subprocess.Popen(
        [binary, "node", "--no-dds", "--foxglove", f"127.0.0.1:{port}", "--duration-s", "8",
         "--ros-args", "-r", f"__ns:={NS}"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        client = subprocess.run(
            [node_js, CLIENT, f"ws://127.0.0.1:{port}", str(COUNT), "20", VIBRATION, IMU],
            env={**os.environ, "GEARBOX_PEER_JS": str(PEER_JS)},
            capture_output=True, text=True, timeout=60)
    finally:
        proc.terminate()
        _, err = proc.communicate(timeout=20)
    assert client.returncode == 0, client.stderr + err
    assert proc.returncode == 0, err
    return json.loads(client.stdout)


def typestore_from(schema_name, schema_text):
    """A Jazzy typestore with the types of one ros2msg schema (root + dependencies)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    root, *deps = schema_text.split(RULE)
    types = get_types_from_msg(root, schema_name)
    for dep in deps:
        header, _, body = dep.partition("\n")
        pkg, typ = header.removeprefix("MSG: ").split("/")
        types.update(get_types_from_msg(body, f"{pkg}/msg/{typ}"))
    store.register(types)
    return store


def channel_of(received, topic):
    matching = [c for c in received["channels"] if c["topic"] == topic]
    assert len(matching) == 1, [c["topic"] for c in received["channels"]]
    return matching[0]


def decoded(received, topic):
    """(log time, payload, message) of every message received on topic, each payload
    re-encoded by rosbags to the same bytes."""
    channel = channel_of(received, topic)
    store = typestore_from(channel["schemaName"], channel["schema"])
    out = []
    for item in received["messages"][topic]:
        payload = base64.b64decode(item["payload"])
        msg = store.deserialize_cdr(payload, channel["schemaName"])
        assert bytes(store.serialize_cdr(msg, channel["schemaName"])) == payload, topic
        out.append((int(item["logTime"]), payload, msg))
    return out


def stamp_ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def test_server_info_and_advertised_channels(received):
    assert received["subprotocol"] == "foxglove.sdk.v1"
    info = received["serverInfo"]
    assert info["op"] == "serverInfo"
    assert info["name"] == "gearbox_sim"
    topics = {c["topic"] for c in received["channels"]}
    assert {VIBRATION, IMU, f"{NS}/fault_features", "/diagnostics"} <= topics, topics
    for channel in received["channels"]:
        assert channel["encoding"] == "cdr", channel["topic"]
        assert channel["schemaEncoding"] == "ros2msg", channel["topic"]
    vibration = channel_of(received, VIBRATION)
    assert vibration["schemaName"] == "gearbox_sim/msg/VibrationBatch"
    # The root of the schema is our .msg verbatim; its one dependency std_msgs/Header follows.
    root, *deps = vibration["schema"].split(RULE)
    assert root == (REPO / "msg" / "VibrationBatch.msg").read_text()
    assert [d.partition("\n")[0] for d in deps] == ["MSG: std_msgs/Header",
                                                     "MSG: builtin_interfaces/Time"]
    imu = channel_of(received, IMU)
    assert imu["schemaName"] == "sensor_msgs/msg/Imu"
    # The definition rosbags' Jazzy typestore has for Imu gives the same message type.
    jazzy = get_typestore(Stores.ROS2_JAZZY).types["sensor_msgs/msg/Imu"]
    ours = typestore_from(imu["schemaName"], imu["schema"]).types["sensor_msgs/msg/Imu"]
    assert ours == jazzy


def test_vibration_batches_decode_and_follow_each_other(received):
    batches = decoded(received, VIBRATION)
    assert len(batches) == COUNT
    previous = None
    for log_time, payload, msg in batches:
        n = len(msg.accel_x_mps2)
        assert n == round(0.01 * msg.sample_rate_hz) > 0
        assert len(msg.accel_y_mps2) == len(msg.accel_z_mps2) == n
        # Byte length: 4 encapsulation, header, rate, index, 3 float32 arrays, noise.
        assert len(payload) > 4 + 3 * (4 + 4 * n)
        assert msg.header.frame_id
        assert all(math.isfinite(v) for v in msg.accel_y_mps2)
        # Stamped at its first sample, due (log time) at its last one.
        last_sample_ns = (n - 1) * 1e9 / msg.sample_rate_hz
        assert abs(log_time - stamp_ns(msg.header.stamp) - last_sample_ns) <= 1
        if previous is not None:
            # Subscribed from the first batch on: no batch lost, one 10 ms after the other.
            assert msg.first_sample_index == previous[2].first_sample_index + n
            assert log_time - previous[0] == 10_000_000
        previous = (log_time, payload, msg)


def test_imu_samples_decode(received):
    samples = decoded(received, IMU)
    assert len(samples) == COUNT
    times = [t for t, _, _ in samples]
    steps = {b - a for a, b in zip(times, times[1:])}
    assert len(steps) == 1 and steps.pop() > 0, steps
    for log_time, payload, msg in samples:
        assert stamp_ns(msg.header.stamp) == log_time
        # REP-145: an accelerometer gives no orientation (covariance[0] = -1).
        assert msg.orientation_covariance[0] == -1
        a = msg.linear_acceleration
        assert all(math.isfinite(v) for v in (a.x, a.y, a.z))
        assert msg.header.frame_id
        # Imu: header + 4 + 3 + 3 float64 vectors and three float64[9] covariances.
        assert len(payload) >= 4 + 8 + (4 + 3 + 3 + 27) * 8
