"""SROS2 interop with another DDS Security implementation: the node (release build, RustDDS
security) against Cyclone DDS 0.10.2 with its DDS Security plugins (Debian's libddsc0debian:
libdds_security_auth, _ac, _crypto), in the private loopback-only namespace of netns.sh.

The peer is tests/peers/cyclone_secure/peer.c, built by its build.sh (idlc types from
ros_types.idl, cc against cyclonedds-dev) into target/cyclone-secure-peer. It is configured
from an enclave of a keystore made by scripts/keystore.sh as rmw_cyclonedds configures a
participant from an SROS2 enclave (the `dds.sec.*` participant properties, `file:` URIs of
identity_ca.cert.pem, cert.pem, key.pem, permissions_ca.cert.pem, governance.p7s,
permissions.p7s), and prints one JSON line of what it decoded (peer.c's header).

Oracles: REP-145 (frame imu_link, orientation covariance -1, specific force +g on z at rest),
msg/VibrationBatch.msg and docs/node.md (20 kHz batches of 200 samples), the DDS Security
semantics (an identity another CA signed is not authenticated; protected data are
ciphertext), and the packet check of test_security.py (its unsecured control proves that the
check can fail). CYCLONE_TRACE=1 in the environment makes the peer trace at `finest` into
target/cyclone-secure-peer/trace-<domain>-<name>.log (the handshake, step by step).
"""

import json
import os
import subprocess
import time

import pytest

from conftest import REPO_ROOT, build_compiled_peer, built
from test_security import (
    CRACK_SET,
    NAMESPACE,
    NODE_ENCLAVE,
    LoopbackCapture,
    node_log,
    plaintext_hits,
    rtps_frames,
    secured_env,
    start_node,
    wait_running,
)

PEER_DIR = REPO_ROOT / "tests" / "peers" / "cyclone_secure"
PEER_OUT = REPO_ROOT / "target" / "cyclone-secure-peer"
PEER_SECONDS = 10.0
KEYSTORE_SH = REPO_ROOT / "scripts" / "keystore.sh"
G = 9.80665


@pytest.fixture(scope="session")
def cyclone_peer_binary():
    """Builds the peer once per session (build.sh skips the build when nothing changed)."""
    build_compiled_peer(PEER_DIR, "the secured Cyclone DDS peer",
                        "cyclonedds-dev, cyclonedds-tools, libddsc0debian, pkg-config, a C compiler",
                        300)
    return PEER_OUT / "cyclone_secure_peer"


@pytest.fixture(scope="session")
def node_binary():
    return built("gearbox_sim", "GEARBOX_NODE_BIN")


def make_keystore(path, *enclaves):
    subprocess.run(
        ["bash", str(KEYSTORE_SH), "--namespace", NAMESPACE, "--domains", "0-230", str(path),
         *enclaves],
        check=True, capture_output=True, text=True,
    )


@pytest.fixture(scope="session")
def keystores(tmp_path_factory):
    """The plant's keystore (the node and a monitor) and an intruder's keystore with its own
    CA and an enclave of the same name as the monitor."""
    root = tmp_path_factory.mktemp("sros2_cyclone")
    make_keystore(root / "plant", NODE_ENCLAVE, "/monitor")
    make_keystore(root / "other", "/monitor")
    return {"plant": root / "plant", "other": root / "other"}


def start_cyclone_peer(spawn, binary, domain_id, enclave_dir, name, publish=None):
    argv = [binary, "--domain", domain_id, "--namespace", NAMESPACE, "--duration-s",
            PEER_SECONDS, "--enclave-dir", enclave_dir]
    if publish is not None:
        argv += ["--publish-crack-depth", publish]
    env = dict(os.environ)
    if os.environ.get("CYCLONE_TRACE") == "1":
        trace = PEER_OUT / f"trace-{domain_id}-{name}.log"
        env["CYCLONEDDS_URI"] = (
            "<CycloneDDS><Domain><Tracing><Verbosity>finest</Verbosity>"
            f"<OutputFile>{trace}</OutputFile></Tracing></Domain></CycloneDDS>"
        )
    return spawn(argv, env)


def peer_result(proc, timeout_s=PEER_SECONDS + 20):
    out, err = proc.communicate(timeout=timeout_s)
    assert proc.returncode == 0, err
    lines = [line for line in out.splitlines() if line.startswith("{")]
    assert lines, f"no result line: {out!r} {err!r}"
    return json.loads(lines[-1])


CYCLONE_RTPS_DECODE = pytest.mark.xfail(
    strict=True,
    reason="Cyclone DDS 0.10.2 authenticates the node (PKI-DH handshake and crypto tokens "
    "complete, with vendor/rustdds patch 4) but fails to decode every RTPS-protected message "
    "RustDDS sends ('decoding rtps message from remote participant ... failed', "
    "rtps_protection_kind SIGN): docs/security.md",
)


@CYCLONE_RTPS_DECODE
def test_secured_cyclone_peer_decodes_the_topics_is_obeyed_and_the_wire_is_ciphertext(
    spawn, node_binary, cyclone_peer_binary, keystores, domain_id
):
    plant = keystores["plant"]
    node = start_node(spawn, node_binary, secured_env(domain_id, plant))
    wait_running(node)
    capture = LoopbackCapture()
    try:
        got = peer_result(start_cyclone_peer(
            spawn, cyclone_peer_binary, domain_id, plant / "enclaves" / "monitor", "monitor",
            publish=0.0008,
        ))
    finally:
        frames = capture.stop()
    log = node_log(node)

    assert got["participant"] == "ok" and got["readers"] == "ok", got
    assert got["publisher"] == "ok" and got["published"] > 10, got
    # imu/data_raw, best effort, 5 kHz: decoded field by field (REP-145).
    assert got["imu"] > 500, {k: v for k, v in got.items() if not k.endswith("_samples")}
    for m in got["imu_samples"]:
        assert m["frame_id"] == "imu_link", m
        assert m["orientation_covariance_0"] == -1.0, m
        assert m["linear_acceleration_covariance_0"] > 0, m
        assert all(abs(a) < 10 * G for a in m["linear_acceleration"]), m
    mean_x, mean_y, mean_z = got["imu_mean_linear_acceleration"]
    assert abs(mean_z - G) < 0.5 and abs(mean_x) < 0.5 and abs(mean_y) < 0.5, (mean_x, mean_y,
                                                                               mean_z)
    # Stamps advance on the 5 kHz grid (200 us, more where best effort dropped samples), and
    # are wall-clock.
    assert got["imu_stamp_regressions"] == 0, got["imu_step_ns"]
    assert got["imu_step_ns"][0] >= 200_000 and got["imu_step_ns"][0] % 200_000 == 0, got
    assert abs(got["imu_last_stamp_ns"] * 1e-9 - time.time()) < 30.0
    # vibration, best effort, 100 batches/s of 200 samples at 20 kHz (DATA_FRAG, encrypted).
    assert got["vibration"] > 50, got["vibration"]
    batches = got["vibration_samples"]
    for b in batches:
        assert b["frame_id"] == "imu_link" and b["sample_rate_hz"] == 20_000.0, b
        assert b["samples"] == [200, 200, 200] and b["first_sample_index"] % 200 == 0, b
        assert abs(b["mean_z_mps2"] - G) < 1.0 and b["noise_stddev_mps2"] > 0, b
    indices = [b["first_sample_index"] for b in batches]
    assert indices == sorted(indices) and len(set(indices)) == len(indices), indices

    # The node obeyed the Cyclone peer's crack_depth: its log says so (ground_truth, below,
    # would show it too where it arrives).
    assert CRACK_SET.format(0.0008) in log, log[-3000:]

    # ground_truth and /diagnostics: RustDDS 0.15.1 delivers neither to a secured reader
    # (docs/security.md, test_security.py's strict expected failure); recorded here, not
    # asserted, so that this test states what Cyclone receives (docs/security.md has it).
    print("cyclone ground_truth", got["ground_truth"], got["crack_depths_m"],
          "diagnostics", got["diagnostics"], got["diagnostic_names"])

    # The wire during the run: RTPS (the header stays clear), no plaintext Imu payload.
    rtps = rtps_frames(frames)
    assert len(rtps) > 1000, len(rtps)
    assert plaintext_hits(rtps) == {"imu_frame_id": 0, "imu_covariance_row": 0}


@CYCLONE_RTPS_DECODE
def test_cyclone_peer_with_an_identity_of_another_ca_gets_nothing_and_is_not_obeyed(
    spawn, node_binary, cyclone_peer_binary, keystores, domain_id
):
    plant, other = keystores["plant"], keystores["other"]
    node = start_node(spawn, node_binary, secured_env(domain_id, plant))
    wait_running(node)
    # The control: a Cyclone monitor with the plant's credentials, at the same time.
    monitor = start_cyclone_peer(spawn, cyclone_peer_binary, domain_id,
                                 plant / "enclaves" / "monitor", "monitor")
    intruder = start_cyclone_peer(spawn, cyclone_peer_binary, domain_id,
                                  other / "enclaves" / "monitor", "intruder", publish=0.0031)
    watched = peer_result(monitor)
    got = peer_result(intruder)
    log = node_log(node)

    assert watched["imu"] > 500 and watched["vibration"] > 50, watched["imu"]
    # The intruder's own participant is valid (its files agree with its own CA) ...
    assert got["participant"] == "ok" and got["publisher"] == "ok", got
    assert got["published"] > 10, got
    # ... but the node does not authenticate it: nothing arrives, nothing it wrote is obeyed.
    assert (got["imu"], got["vibration"], got["ground_truth"], got["diagnostics"]) == (0, 0, 0, 0)
    assert "crack_depth_m set to" not in log, log[-3000:]
