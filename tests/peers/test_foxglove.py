"""The Foxglove WebSocket server (`gearbox_sim node --no-dds --foxglove`) read by an
independent client, and split / compressed bags read by independent readers.

Client: `websockets` (PyPI), subprotocol `foxglove.sdk.v1` (the `foxglove` crate 0.30.3,
src/websocket/handshake.rs). Protocol (foxglove/ws-protocol, docs/spec.md): text frames
`serverInfo` and `advertise` (channels with topic, encoding `cdr`, schemaName, schemaEncoding
`ros2msg`, schema text), the client sends `subscribe`; binary frames opcode 0x01 =
`messageData`: u32 subscription id, u64 log time (ns), then the payload (our CDR, encapsulation
header included). The CDR is decoded with `rosbags` from the advertised schema.

Runs inside the private network namespace (tests/peers/netns.sh); the server binds 127.0.0.1.
"""

import asyncio
import json
import struct
import subprocess
import time
from pathlib import Path

import pytest
import websockets
from mcap.reader import make_reader
from mcap_ros2.reader import read_ros2_messages
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from conftest import built

REPO = Path(__file__).resolve().parents[2]
RULE = "=" * 80 + "\n"


@pytest.fixture(scope="module")
def binary():
    return built("gearbox_sim", "GEARBOX_SIM_BIN")


def typestore_from(schema_name, schema_text):
    """A Jazzy typestore with the types of one ros2msg schema (root + dependencies)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    parts = schema_text.split("\n" + RULE)
    types = get_types_from_msg(parts[0], schema_name)
    for part in parts[1:]:
        header, _, body = part.partition("\n")
        name = header.removeprefix("MSG: ")
        if "/msg/" not in name:
            pkg, typ = name.split("/")
            name = f"{pkg}/msg/{typ}"
        types.update(get_types_from_msg(body, name))
    store.register(types)
    return store


async def watch(port, wanted, timeout_s=20.0):
    """Connects, checks serverInfo and advertise, subscribes to `wanted` topics and returns
    {topic: [(log_time, payload)]} after one message of each (or the timeout)."""
    uri = f"ws://127.0.0.1:{port}"
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            ws = await websockets.connect(uri, subprotocols=["foxglove.sdk.v1"], max_size=None)
            break
        except OSError:
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.1)
    async with ws:
        assert ws.subprotocol == "foxglove.sdk.v1"
        info = json.loads(await ws.recv())
        assert info["op"] == "serverInfo", info
        assert info["name"] == "gearbox_sim"
        channels = {}
        while set(wanted) - {c["topic"] for c in channels.values()}:
            msg = json.loads(await asyncio.wait_for(ws.recv(), timeout=10))
            if msg["op"] == "advertise":
                for c in msg["channels"]:
                    channels[c["id"]] = c
        subs = []
        for sub_id, c in enumerate(v for v in channels.values() if v["topic"] in wanted):
            subs.append({"id": sub_id, "channelId": c["id"]})
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
        by_sub = {s["id"]: channels[s["channelId"]] for s in subs}
        got = {}
        while len(got) < len(wanted) and time.monotonic() < deadline:
            frame = await asyncio.wait_for(ws.recv(), timeout=10)
            if isinstance(frame, str) or frame[0] != 0x01:
                continue
            sub_id, log_time = struct.unpack_from("<IQ", frame, 1)
            channel = by_sub[sub_id]
            got.setdefault(channel["topic"], []).append((log_time, frame[13:]))
        return channels, got


def test_a_websocket_client_receives_advertise_and_decodes_our_cdr(binary, tmp_path):
    port = 18765
    wanted = ["/gearbox_sim/vibration", "/gearbox_sim/fault_features", "/gearbox_sim/spectrum",
              "/diagnostics"]
    proc = subprocess.Popen(
        [binary, "node", "--no-dds", "--foxglove", f"127.0.0.1:{port}", "--duration-s", "6",
         "--ros-args", "-r", "__ns:=/gearbox_sim"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        channels, got = asyncio.run(watch(port, wanted))
    finally:
        proc.terminate()
        _, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, err
    assert "Foxglove server stopped" in err, err
    assert set(got) == set(wanted), (sorted(got), err)
    for channel in channels.values():
        assert channel["encoding"] == "cdr"
        assert channel["schemaEncoding"] == "ros2msg"
    for topic in wanted:
        channel = next(c for c in channels.values() if c["topic"] == topic)
        store = typestore_from(channel["schemaName"], channel["schema"])
        _, payload = got[topic][0]
        msg = store.deserialize_cdr(bytes(payload), channel["schemaName"])
        if topic.endswith("vibration"):
            assert len(msg.accel_x_mps2) == round(0.01 * msg.sample_rate_hz)
        if topic.endswith("spectrum"):
            n = msg.sample_count
            assert len(msg.amplitude_mps2) == n // 2 + 1
            assert abs(msg.bin_width_hz - msg.sample_rate_hz / n) < 1e-9
            # The mesh line dominates the spectrum away from DC (seed pair: 1000 Hz).
            k = round(msg.mesh_frequency_hz / msg.bin_width_hz)
            assert msg.amplitude_mps2[k] > 5 * max(msg.amplitude_mps2[k - 20:k - 5])
        if topic == "/diagnostics":
            assert [s.name for s in msg.status][0].endswith(": gear mesh")


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_split_and_compressed_bags_are_read_by_mcap_and_rosbags(binary, tmp_path, compression):
    from rosbags.highlevel import AnyReader
    from ruamel.yaml import YAML

    bag = tmp_path / "bag"
    result = subprocess.run(
        [binary, "simulate", "--duration-s", "2.5", "--bag", bag, "--bag-compression",
         compression, "--bag-max-duration-s", "1"],
        capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    files = sorted(p.name for p in bag.glob("*.mcap"))
    assert files == ["bag_0.mcap", "bag_1.mcap", "bag_2.mcap"]
    info = YAML(typ="safe").load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["relative_file_paths"] == files
    assert [f["path"] for f in info["files"]] == files
    assert sum(f["message_count"] for f in info["files"]) == info["message_count"]
    total = 0
    for name in files:
        with open(bag / name, "rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            chunk_compressions = {c.compression for c in summary.chunk_indexes}
            assert chunk_compressions == {"" if compression == "none" else compression}
            total += sum(1 for _ in read_ros2_messages(bag / name))
    assert total == info["message_count"]
    with AnyReader([bag]) as reader:
        assert sum(1 for _ in reader.messages()) == info["message_count"]
