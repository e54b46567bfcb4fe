"""SROS2: the node under DDS Security (ROS_SECURITY_*, --enclave) against peers with and
without credentials, in the private loopback-only namespace of netns.sh (see conftest.py).

Keystores come from scripts/keystore.sh (openssl only). Peers:
- examples/secure_peer.rs: a second RustDDS participant (ros2-client directly) with an enclave
  of the same keystore, of another keystore (another CA), or with no security at all;
- Cyclone DDS from PyPI (no security plugins): an independent participant without credentials.

Oracles: rcl's security.c and rmw_dds_common's security.cpp (which variables, which directory,
which six files; Enforce refuses, Permissive runs unsecured), the DDS Security governance and
permissions semantics (deny rule before the allow rule; encrypted data), and the node's own
contract in docs/security.md. The packet check reads every frame on lo with an AF_PACKET socket
and looks for plaintext that an Imu message carries (frame_id "imu_link", and the
orientation_covariance row [-1.0, 0, ...] that REP-145 prescribes); an unsecured run is the
control that the same capture does find them.
"""

import fnmatch
import json
import shutil
import xml.etree.ElementTree as ET
import socket
import subprocess
import struct
import threading
import time

import pytest
from cyclonedds.builtin import (
    BuiltinDataReader,
    BuiltinTopicDcpsPublication,
    BuiltinTopicDcpsSubscription,
)
from cyclonedds.domain import DomainParticipant
from cyclonedds.internal import InvalidSample
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from conftest import REPO_ROOT, built, rust_env, wait_until
from node_types import BEST_EFFORT, RELIABLE, Float64, Imu

NAMESPACE = "/gb"
NODE_ENCLAVE = "/gb/gearbox_sim"
KEYSTORE_SH = REPO_ROOT / "scripts" / "keystore.sh"
PEER_SECONDS = 12.0
# What the secured peer also counts: a reliable topic and a best-effort one of the node.
COUNTS = (
    "--count", "fault_features,gearbox_sim/msg/GearFaultFeatures,reliable",
    "--count", "vibration,gearbox_sim/msg/VibrationBatch,best_effort",
)
CRACK_SET = "parameter crack_depth_m set to Double({})"

# REP-145: orientation is not measured, so orientation_covariance = [-1, 0, 0, ...]; in CDR
# little endian that is -1.0 followed by eight 0.0 doubles.
IMU_COVARIANCE_ROW = struct.pack("<9d", -1.0, *([0.0] * 8))
IMU_FRAME_ID = b"imu_link\x00"


@pytest.fixture(scope="session")
def node_binary():
    return built("gearbox_sim", "GEARBOX_NODE_BIN")


@pytest.fixture(scope="session")
def peer_binary():
    return built("examples/secure_peer")


def make_keystore(path, *enclaves, extra=()):
    subprocess.run(
        ["bash", str(KEYSTORE_SH), "--namespace", NAMESPACE, "--domains", "0-230", *extra,
         str(path), *enclaves],
        check=True,
        capture_output=True,
        text=True,
    )


@pytest.fixture(scope="session")
def keystores(tmp_path_factory):
    """The plant's keystore (node, a monitor, a reader that may not publish crack_depth) and
    an intruder's keystore with its own CA and an enclave of the same name as the monitor."""
    root = tmp_path_factory.mktemp("sros2")
    plant = root / "plant"
    make_keystore(plant, NODE_ENCLAVE, "/monitor")
    make_keystore(plant, "/reader", extra=("--deny-publish", "crack_depth"))
    other = root / "other"
    make_keystore(other, "/monitor")
    return {"plant": plant, "other": other}


def secured_env(domain_id, keystore, strategy="Enforce"):
    return rust_env(
        domain_id,
        ROS_SECURITY_ENABLE="true",
        ROS_SECURITY_STRATEGY=strategy,
        ROS_SECURITY_KEYSTORE=keystore,
    )


def start_node(spawn, binary, env, duration_s=None):
    argv = [binary]
    if duration_s is not None:
        argv += ["--duration-s", duration_s]
    argv += ["--ros-args", "-r", f"__ns:={NAMESPACE}", "--enclave", NODE_ENCLAVE]
    return spawn(argv, env)


def start_peer(spawn, binary, domain_id, enclave_dir=None, publish=None, seconds=PEER_SECONDS):
    argv = [binary, "--namespace", NAMESPACE, "--duration-s", seconds, *COUNTS]
    if enclave_dir is not None:
        argv += ["--enclave-dir", enclave_dir]
    if publish is not None:
        argv += ["--publish-crack-depth", publish]
    # The peer has no ROS_SECURITY_* of its own: its enclave comes from the flag.
    return spawn(argv, rust_env(domain_id))


def peer_result(proc, timeout_s=PEER_SECONDS + 20):
    out, err = proc.communicate(timeout=timeout_s)
    assert proc.returncode == 0, err
    lines = [line for line in out.splitlines() if line.startswith("{")]
    assert lines, f"no result line: {out!r} {err!r}"
    return json.loads(lines[-1])


def wait_running(proc, seconds=3.0):
    """The node is up: still running after `seconds` (a refused start exits at once)."""
    time.sleep(seconds)
    if proc.poll() is not None:
        out, err = proc.communicate()
        pytest.fail(f"node exited with {proc.returncode}: {err}")


def node_log(proc):
    """The node's stderr after it is stopped (its log lines: what it obeyed)."""
    if proc.poll() is None:
        proc.send_signal(2)
    _, err = proc.communicate(timeout=30)
    return err


class LoopbackCapture:
    """Every frame on lo, read with a raw AF_PACKET socket (needs CAP_NET_RAW, i.e. root)."""

    def __init__(self):
        self.sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.ntohs(0x0003))
        self.sock.bind(("lo", 0))
        self.sock.settimeout(0.2)
        self.frames = []
        self.stopping = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self.stopping.is_set():
            try:
                self.frames.append(self.sock.recv(65535))
            except socket.timeout:
                continue

    def stop(self):
        self.stopping.set()
        self.thread.join()
        self.sock.close()
        return self.frames


def rtps_frames(frames):
    return [f for f in frames if b"RTPS" in f]


def plaintext_hits(frames):
    return {
        "imu_frame_id": sum(IMU_FRAME_ID in f for f in frames),
        "imu_covariance_row": sum(IMU_COVARIANCE_ROW in f for f in frames),
    }


# ---- who may, can -------------------------------------------------------------------------


def test_secured_peer_receives_the_topics_may_set_the_crack_depth_and_the_wire_is_ciphertext(
    spawn, node_binary, peer_binary, keystores, domain_id
):
    plant = keystores["plant"]
    node = start_node(spawn, node_binary, secured_env(domain_id, plant))
    wait_running(node)
    capture = LoopbackCapture()
    try:
        got = peer_result(
            start_peer(spawn, peer_binary, domain_id, plant / "enclaves" / "monitor", publish=0.0008)
        )
    finally:
        frames = capture.stop()

    assert got["participant"] == "ok" and got["publisher"] == "ok", got
    # IMU at 5 kHz and vibration batches at 100 Hz, best effort; features (reliable) every
    # 0.8 s. Loose bounds (a fraction of a second's worth): the handshake takes seconds and
    # both share two busy cores.
    assert got["imu"] > 100, got
    assert got["imu_frame_ids"] == ["imu_link"], got
    assert got["counts"]["vibration"] > 10, got
    assert got["counts"]["fault_features"] >= 1, got
    assert got["ground_truth"] > 100, got
    assert got["published"] > 10, got
    assert got["errors"] == 0, got
    # The node obeyed the secured peer (its log says so).
    assert CRACK_SET.format(0.0008) in node_log(node)

    # The same traffic on the wire: RTPS packets (the header stays clear), payload encrypted.
    rtps = rtps_frames(frames)
    assert len(rtps) > 1000, len(rtps)
    assert plaintext_hits(rtps) == {"imu_frame_id": 0, "imu_covariance_row": 0}
    # (The enclave name does travel in clear: the DDS Security handshake sends the identity
    # certificate, CN=/gb/gearbox_sim, and the permissions document as plaintext by design.)


def test_secured_ground_truth_and_diagnostics_arrive(
    spawn, node_binary, peer_binary, keystores, domain_id
):
    """Payloads of every length arrive encrypted: a /diagnostics message (strings last) is
    1018 or 1762 bytes of CDR, not a multiple of 4, so the DATA submessage pads the encrypted
    payload after its CryptoFooter; RustDDS 0.15.1 dropped every such sample at the reader
    (vendor/README.md, patch 3). ground_truth ended with a bool until it got its faults list,
    and went missing the same way."""
    plant = keystores["plant"]
    node = start_node(spawn, node_binary, secured_env(domain_id, plant))
    wait_running(node)
    argv = [peer_binary, "--namespace", NAMESPACE, "--duration-s", PEER_SECONDS,
            "--enclave-dir", plant / "enclaves" / "monitor",
            "--count", "/diagnostics,diagnostic_msgs/msg/DiagnosticArray,reliable",
            "--count", "spectrum,gearbox_sim/msg/GearSpectrum,reliable"]
    got = peer_result(spawn(argv, rust_env(domain_id)))
    # ground_truth every 10 ms and /diagnostics every second for 12 s; loose bounds for the
    # seconds the handshake takes on two busy cores.
    assert got["imu"] > 100, got
    assert got["ground_truth"] > 300 and got["counts"]["/diagnostics"] >= 5, got
    # And the spectrum: 64 kB, sent in fragments, each encrypted on its own.
    assert got["counts"]["spectrum"] >= 2, got
    assert got["errors"] == 0, got


def test_unsecured_capture_control_finds_the_plaintext(spawn, node_binary, peer_binary, domain_id):
    """The control of the packet check: without security the same capture finds the Imu's
    frame_id and covariance row, so their absence above means encryption."""
    node = start_node(spawn, node_binary, rust_env(domain_id))
    wait_running(node)
    capture = LoopbackCapture()
    try:
        got = peer_result(start_peer(spawn, peer_binary, domain_id, seconds=8.0))
    finally:
        frames = capture.stop()
    assert got["imu"] > 100 and got["ground_truth"] > 10, got
    hits = plaintext_hits(rtps_frames(frames))
    assert hits["imu_frame_id"] > 100 and hits["imu_covariance_row"] > 100, hits


def test_participants_without_credentials_receive_nothing_and_cannot_change_the_ground_truth(
    spawn, node_binary, peer_binary, keystores, domain_id
):
    plant = keystores["plant"]
    node = start_node(spawn, node_binary, secured_env(domain_id, plant))
    wait_running(node)
    # Watching with credentials, not publishing.
    monitor = start_peer(spawn, peer_binary, domain_id, plant / "enclaves" / "monitor")
    # A RustDDS participant with no security at all, and one with a valid-looking enclave of
    # the same name whose certificate another CA signed.
    bare = start_peer(spawn, peer_binary, domain_id, publish=0.0031)
    intruder = start_peer(
        spawn, peer_binary, domain_id, keystores["other"] / "enclaves" / "monitor", publish=0.0031
    )
    # And an independent implementation without security plugins: Cyclone DDS.
    dp = DomainParticipant(domain_id)
    imu = DataReader(dp, Topic(dp, f"rt{NAMESPACE}/imu/data_raw", Imu), qos=BEST_EFFORT)
    crack = DataWriter(dp, Topic(dp, f"rt{NAMESPACE}/crack_depth", Float64), qos=RELIABLE)
    cyclone_imu = 0
    deadline = time.monotonic() + PEER_SECONDS
    while time.monotonic() < deadline:
        crack.write(Float64(data=0.0031))
        cyclone_imu += len([s for s in imu.take(N=5000) if not isinstance(s, InvalidSample)])
        time.sleep(0.1)

    watched = peer_result(monitor)
    got_bare = peer_result(bare)
    got_intruder = peer_result(intruder)
    # The control: the node was delivering to the credentialed monitor meanwhile.
    assert watched["imu"] > 100 and watched["counts"]["vibration"] > 10, watched
    for name, got in [("no security", got_bare), ("other CA", got_intruder)]:
        assert got["participant"] == "ok", (name, got)
        assert got["publisher"] == "ok" and got["published"] > 10, (name, got)
        assert got["imu"] == 0 and got["ground_truth"] == 0, (name, got)
        assert got["counts"] == {"fault_features": 0, "vibration": 0}, (name, got)
    assert cyclone_imu == 0
    # Nothing they wrote reached the simulation.
    log = node_log(node)
    assert "crack_depth_m set to" not in log, log


def test_permissions_that_deny_publishing_crack_depth_are_enforced(
    spawn, node_binary, peer_binary, keystores, domain_id
):
    plant = keystores["plant"]
    node = start_node(spawn, node_binary, secured_env(domain_id, plant))
    wait_running(node)
    got = peer_result(
        start_peer(spawn, peer_binary, domain_id, plant / "enclaves" / "reader", publish=0.0031)
    )
    # It is authenticated and may read ...
    assert got["participant"] == "ok", got
    assert got["imu"] > 100 and got["counts"]["vibration"] > 10, got
    # ... but access control refuses its crack_depth writer, and the depth stays.
    assert got["publisher"].startswith("refused"), got
    assert "security" in got["publisher"].lower(), got
    log = node_log(node)
    assert "crack_depth_m set to" not in log, log


# ---- Enforce and Permissive --------------------------------------------------------------


def test_enforce_with_a_missing_keystore_or_file_refuses_to_start(
    spawn, node_binary, keystores, domain_id, tmp_path
):
    missing = tmp_path / "no_keystore"
    node = start_node(spawn, node_binary, secured_env(domain_id, missing), duration_s=1)
    _, err = node.communicate(timeout=20)
    assert node.returncode == 2, err
    assert "SECURITY ERROR" in err and f"{missing}/enclaves/gb/gearbox_sim" in err, err
    assert "does not exist" in err, err

    # A keystore whose node enclave lacks its governance: the message names the file.
    broken = tmp_path / "broken"
    shutil.copytree(keystores["plant"], broken, symlinks=True)
    (broken / "enclaves" / "gb" / "gearbox_sim" / "governance.p7s").unlink()
    node = start_node(spawn, node_binary, secured_env(domain_id, broken), duration_s=1)
    _, err = node.communicate(timeout=20)
    assert node.returncode == 2, err
    assert f"{broken}/enclaves/gb/gearbox_sim/governance.p7s" in err, err

    # Unset keystore: named too.
    env = secured_env(domain_id, "")
    node = start_node(spawn, node_binary, env, duration_s=1)
    _, err = node.communicate(timeout=20)
    assert node.returncode == 2 and "ROS_SECURITY_KEYSTORE is not set" in err, err


def test_a_certificate_the_node_cannot_verify_is_refused_at_start(
    spawn, node_binary, keystores, domain_id, tmp_path
):
    # The node's cert.pem from the other keystore: the files are all there, but the identity
    # CA did not sign it. DDS Security refuses the participant under either strategy.
    mixed = tmp_path / "mixed"
    shutil.copytree(keystores["plant"], mixed, symlinks=True)
    enclave = mixed / "enclaves" / "gb" / "gearbox_sim"
    for name in ("cert.pem", "key.pem"):
        shutil.copy(keystores["other"] / "enclaves" / "monitor" / name, enclave / name)
    for strategy in ("Enforce", "Permissive"):
        node = start_node(spawn, node_binary, secured_env(domain_id, mixed, strategy), duration_s=1)
        _, err = node.communicate(timeout=20)
        assert node.returncode == 2, (strategy, err)
        assert "SECURITY ERROR" in err and str(enclave) in err, (strategy, err)


def test_permissive_with_a_missing_keystore_runs_unsecured_and_says_so(
    spawn, node_binary, domain_id, tmp_path
):
    missing = tmp_path / "no_keystore"
    node = start_node(spawn, node_binary, secured_env(domain_id, missing, "Permissive"))
    dp = DomainParticipant(domain_id)
    imu = DataReader(dp, Topic(dp, f"rt{NAMESPACE}/imu/data_raw", Imu), qos=BEST_EFFORT)
    samples = wait_until(
        lambda: [s for s in imu.take(N=100) if not isinstance(s, InvalidSample)], 15.0
    )
    # Unsecured indeed: a participant without credentials reads it.
    assert samples and samples[0].header.frame_id == "imu_link"
    node.send_signal(2)
    _, err = node.communicate(timeout=20)
    assert "running WITHOUT DDS security" in err, err
    assert f"{missing}/enclaves/gb/gearbox_sim" in err, err


# ---- the keystore's permissions and what the node opens -----------------------------------


def node_endpoints(dp, seconds_quiet=5.0, timeout_s=30.0):
    """The DDS topic names of the writers and readers of every other participant on the domain
    (SEDP, as Cyclone DDS discovers them): ({publications}, {subscriptions}), once no new one
    has appeared for `seconds_quiet`."""
    own = str(dp.guid)
    readers = {
        "pub": BuiltinDataReader(dp, BuiltinTopicDcpsPublication),
        "sub": BuiltinDataReader(dp, BuiltinTopicDcpsSubscription),
    }
    seen = {"pub": set(), "sub": set()}
    last_new = time.monotonic()
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for kind, reader in readers.items():
            for e in reader.take(N=500):
                if isinstance(e, InvalidSample) or str(e.participant_key) == own:
                    continue
                if e.topic_name not in seen[kind]:
                    seen[kind].add(e.topic_name)
                    last_new = time.monotonic()
        if seen["pub"] and time.monotonic() - last_new > seconds_quiet:
            break
        time.sleep(0.1)
    return seen["pub"], seen["sub"]


def allowed_topics(permissions_xml):
    """The topic expressions the allow rules of a DDS Security permissions document grant:
    {"publish": [...], "subscribe": [...]}."""
    root = ET.parse(permissions_xml).getroot()
    allowed = {"publish": [], "subscribe": []}
    for rule in root.iter("allow_rule"):
        for kind in allowed:
            for section in rule.findall(kind):
                allowed[kind] += [t.text.strip() for t in section.iter("topic")]
    return allowed


def not_granted(topics, expressions):
    """The topics no expression matches (DDS Security topic expressions are fnmatch patterns)."""
    return sorted(t for t in topics if not any(fnmatch.fnmatchcase(t, e) for e in expressions))


def test_keystore_permissions_grant_every_topic_and_service_the_node_opens(
    spawn, node_binary, keystores, domain_id
):
    """What the node opens comes from the running node itself (its SEDP announcements, seen
    by Cyclone DDS), with every optional topic on: the driven sensor, /clock (a real-time
    factor off 1) and the spectrum; its parameter services and ros2-client's own endpoints
    (/rosout, /parameter_events, ros_discovery_info) included. keystore.sh's permissions for
    the node's enclave must allow it to publish each of its writers' topics and subscribe to
    each of its readers' (an Enforce node refuses to create any other)."""
    dp = DomainParticipant(domain_id)
    node = spawn(
        [node_binary, "--ros-args", "-r", f"__ns:={NAMESPACE}",
         "-p", "sensor.driven.enabled:=true", "-p", "realtime_factor:=0.5"],
        rust_env(domain_id),
    )
    publications, subscriptions = node_endpoints(dp)
    assert node.poll() is None, node_log(node)
    # The oracle saw the node: its writers and readers of every kind are there (topics,
    # inputs, services, ros2-client's infrastructure).
    for expected in (f"rt{NAMESPACE}/ground_truth", f"rt{NAMESPACE}/driven/vibration",
                     "rt/clock", "rt/rosout", "ros_discovery_info"):
        assert expected in publications, sorted(publications)
    assert f"rt{NAMESPACE}/crack_depth" in subscriptions, sorted(subscriptions)
    assert any(t.startswith("rq") for t in subscriptions), sorted(subscriptions)
    assert any(t.startswith("rr") for t in publications), sorted(publications)

    granted = allowed_topics(keystores["plant"] / "enclaves" / "gb" / "gearbox_sim" /
                             "permissions.xml")
    assert not_granted(publications, granted["publish"]) == []
    assert not_granted(subscriptions, granted["subscribe"]) == []


def test_the_permissions_check_finds_a_topic_the_keystore_does_not_grant(tmp_path):
    """The check above can fail: a permissions document without ground_truth (a keystore.sh
    that forgot a topic) leaves it ungranted."""
    make_keystore(tmp_path / "ks", NODE_ENCLAVE)
    path = tmp_path / "ks" / "enclaves" / "gb" / "gearbox_sim" / "permissions.xml"
    text = path.read_text()
    path.write_text(text.replace(f"<topic>rt{NAMESPACE}/ground_truth</topic>", ""))
    granted = allowed_topics(path)
    topics = {f"rt{NAMESPACE}/ground_truth", f"rt{NAMESPACE}/vibration"}
    assert not_granted(topics, granted["publish"]) == [f"rt{NAMESPACE}/ground_truth"]


def test_signed_only_payloads_of_every_length_arrive(
    spawn, node_binary, peer_binary, domain_id, tmp_path
):
    """The same with payloads and submessages signed, not encrypted (governance
    data_protection_kind and metadata_protection_kind SIGN):
    the decoder finds the CryptoFooter of a /diagnostics payload (not a multiple of 4 long)
    past the DATA's alignment padding by its MAC (vendor/README.md, patch 3)."""
    keystore = tmp_path / "signed"
    make_keystore(keystore, NODE_ENCLAVE, "/monitor")
    governance = keystore / "enclaves" / "governance.xml"
    text = governance.read_text()
    assert "<data_protection_kind>ENCRYPT</data_protection_kind>" in text
    for kind in ("data", "metadata"):
        text = text.replace(f"<{kind}_protection_kind>ENCRYPT</{kind}_protection_kind>",
                            f"<{kind}_protection_kind>SIGN</{kind}_protection_kind>")
    governance.write_text(text)
    # Signed again by the permissions CA, as keystore.sh signs it.
    subprocess.run(
        ["openssl", "smime", "-sign", "-text", "-md", "sha256", "-in", governance,
         "-out", keystore / "enclaves" / "governance.p7s",
         "-signer", keystore / "public" / "permissions_ca.cert.pem",
         "-inkey", keystore / "private" / "permissions_ca.key.pem"],
        check=True, capture_output=True,
    )
    node = start_node(spawn, node_binary, secured_env(domain_id, keystore))
    wait_running(node)
    argv = [peer_binary, "--namespace", NAMESPACE, "--duration-s", PEER_SECONDS,
            "--enclave-dir", keystore / "enclaves" / "monitor",
            "--count", "/diagnostics,diagnostic_msgs/msg/DiagnosticArray,reliable"]
    capture = LoopbackCapture()
    try:
        got = peer_result(spawn(argv, rust_env(domain_id)))
    finally:
        frames = capture.stop()
    assert got["imu"] > 100 and got["ground_truth"] > 300, got
    assert got["counts"]["/diagnostics"] >= 5 and got["errors"] == 0, got
    # Signed, not encrypted, indeed: the Imu's frame_id travels in clear.
    assert plaintext_hits(rtps_frames(frames))["imu_frame_id"] > 100
