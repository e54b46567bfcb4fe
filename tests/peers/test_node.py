"""The gearbox node (`gearbox_sim`, release build) against an independent DDS implementation,
Cyclone DDS, in a private loopback-only namespace (see conftest.py for how to run).

Oracles: REP-145 (imu/data_raw, covariance[0] = -1 for what is not measured), REP-107 and
diagnostic_updater's naming ("<node>: <task>", hardware_id), rcl_interfaces' parameter
services (as test_ros_plumbing.py), rosgraph_msgs/Clock for sim time, rosbag2's MCAP layout
read back by `rosbags` (docs/design/bags.md), launch_ros's command line for a <node> (docs/design/ros.md), and the
node's own contract in docs/node.md. Rates get loose bounds: both sides share
two cores with other work.
"""

import re
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from cyclonedds.domain import DomainParticipant
from cyclonedds.internal import InvalidSample
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from conftest import REPO_ROOT, built, rust_env, stop_with, wait_until
from node_types import (
    BEST_EFFORT,
    RELIABLE,
    Clock,
    DiagnosticArray,
    Float64,
    GearboxState,
    GearFaultFeatures,
    Imu,
    Log,
    VibrationBatch,
    nanos,
)
from test_ros_plumbing import (
    GetParametersRequest,
    GetParametersResponse,
    ListParametersRequest,
    ListParametersResponse,
    Parameter,
    ParameterValue,
    SetParametersRequest,
    SetParametersResponse,
    ServiceClient,
    double_value,
    string_value,
)

DISCOVERY_TIMEOUT_S = 15.0
LAUNCH_DIR = REPO_ROOT / "launch_configs"


@pytest.fixture(scope="session")
def node_binary():
    """The node under test; GEARBOX_NODE_BIN overrides the release build (real time needs it)."""
    return built("gearbox_sim", "GEARBOX_NODE_BIN")


def start_node(spawn, binary, domain_id, ros_args=(), flags=()):
    argv = [binary, *flags]
    if ros_args:
        argv += ["--ros-args", *ros_args]
    return spawn(argv, rust_env(domain_id))


def reader(dp, topic, cls, qos=BEST_EFFORT):
    return DataReader(dp, Topic(dp, topic, cls), qos=qos)


def take(rd):
    return [s for s in rd.take(N=5000) if not isinstance(s, InvalidSample)]


def collect(readers, seconds):
    """Takes from every reader for `seconds`; returns {name: [samples]}."""
    got = {name: [] for name in readers}
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        for name, rd in readers.items():
            got[name].extend(take(rd))
        time.sleep(0.01)
    return got


def first(rd, timeout_s=DISCOVERY_TIMEOUT_S):
    samples = wait_until(lambda: take(rd), timeout_s)
    assert samples, "no sample arrived"
    return samples


def ns_of(fqn):
    return fqn.rsplit("/", 1)[0] or "/"


def status_values(status):
    return {kv.key: kv.value for kv in status.values}


# ---- every topic, decoded field by field, at its rate ---------------------------------------


def test_every_topic_arrives_decoded_at_its_rate(spawn, node_binary, domain_id):
    dp = DomainParticipant(domain_id)
    base = "rt/gb"
    readers = {
        "imu": reader(dp, f"{base}/imu/data_raw", Imu),
        "vibration": reader(dp, f"{base}/vibration", VibrationBatch),
        "driven_imu": reader(dp, f"{base}/driven/imu/data_raw", Imu),
        "driven_vibration": reader(dp, f"{base}/driven/vibration", VibrationBatch),
        "features": reader(dp, f"{base}/fault_features", GearFaultFeatures, RELIABLE),
        "truth": reader(dp, f"{base}/ground_truth", GearboxState, RELIABLE),
        "diagnostics": reader(dp, "rt/diagnostics", DiagnosticArray, RELIABLE),
    }
    clock = reader(dp, "rt/clock", Clock)
    start_node(
        spawn,
        node_binary,
        domain_id,
        ["-r", "__ns:=/gb", "-p", "sensor.driven.enabled:=true", "-p", "hardware_id:=rig_7"],
    )
    first(readers["truth"])
    window_s = 4.0
    got = collect(readers, window_s)

    # Rates as configured: IMU 5 kHz (issue 9: its 2 kHz band holds the 1 kHz mesh line),
    # batches 100 /s, ground truth 100 /s, diagnostics 1 Hz.
    def rate(name):
        return len(got[name]) / window_s

    # The IMU's rate is in its stamps (200 us apart exactly, checked below) over the window;
    # what a best-effort Python reader keeps of 5000 /s depends on the shared machine
    # (3994 /s in a CI run beside cargo test), so the count only bounds a gross loss.
    for name in ("imu", "driven_imu"):
        stamps_ns = sorted(nanos(m.header.stamp) for m in got[name])
        published = (stamps_ns[-1] - stamps_ns[0]) // 200_000 + 1
        assert published >= 0.8 * window_s * 5000, (name, published)
        assert 0.6 * published <= len(got[name]) <= published, (name, len(got[name]), published)
        assert rate(name) <= 6000, (name, rate(name))
    assert 80 <= rate("vibration") <= 120, rate("vibration")
    assert 80 <= rate("driven_vibration") <= 120, rate("driven_vibration")
    assert 80 <= rate("truth") <= 120, rate("truth")
    assert 2 <= len(got["diagnostics"]) <= 6, len(got["diagnostics"])
    assert not take(clock), "no /clock at real time"

    # imu/data_raw (REP-145): frame, stamps 200 us apart exactly, covariances.
    imu = got["imu"]
    assert imu[0].header.frame_id == "imu_link"
    assert got["driven_imu"][0].header.frame_id == "driven_imu_link"
    steps = {nanos(b.header.stamp) - nanos(a.header.stamp) for a, b in zip(imu, imu[1:])}
    assert 200_000 in steps and all(s % 200_000 == 0 and s > 0 for s in steps), steps
    m = imu[-1]
    assert m.orientation_covariance[0] == -1.0
    assert m.angular_velocity_covariance[0] == -1.0
    cov = m.linear_acceleration_covariance
    assert cov[0] > 0 and cov[0] == cov[4] == cov[8]
    assert all(cov[i] == 0.0 for i in (1, 2, 3, 5, 6, 7))
    assert abs(m.linear_acceleration.z - 9.80665) < 2.0, "gravity on +z"
    # Real time: stamps are wall-clock (Unix) time, within a second of now.
    assert abs(nanos(m.header.stamp) * 1e-9 - time.time()) < 2.0

    # vibration: 200 samples of 20 kHz per 10 ms batch, contiguous indices, exact stamps.
    batches = got["vibration"]
    for a, b in zip(batches, batches[1:]):
        if b.first_sample_index == a.first_sample_index + 200:
            assert nanos(b.header.stamp) - nanos(a.header.stamp) == 10_000_000
    for b in batches:
        assert b.sample_rate_hz == 20_000.0
        assert len(b.accel_x_mps2) == len(b.accel_y_mps2) == len(b.accel_z_mps2) == 200
        assert b.noise_stddev_mps2 > 0
        assert b.header.frame_id == "imu_link"
    indices = [b.first_sample_index for b in batches]
    assert indices == sorted(indices) and all(i % 200 == 0 for i in indices)

    # fault_features: one per 0.8 s window and channel (driver and driven sensor).
    features = got["features"]
    channels = {f.channel for f in features}
    assert channels == {"driver/accel_y", "driven/accel_y"}, channels
    f = features[-1]
    assert f.tracked_gear == "driven" and f.tsa_revolutions == 32
    assert f.sample_count == 16_000 and abs(f.window_duration_s - 0.8) < 1e-9
    assert abs(f.mesh_frequency_hz - 1000.0) < 1.0
    assert len(f.mesh_harmonic_amplitudes_mps2) == f.mesh_harmonic_count == 3
    assert len(f.sideband_amplitudes_tracked_mps2) == 2 * f.sideband_order_count * 3
    assert 1.5 < f.fm4 < 3.2, f.fm4  # healthy on the housing: 2.18 (crates/ros/src/topics.rs)
    end_ns = round((f.window_start_s + f.window_duration_s) * 1e9)
    # Same time base as the IMU: epoch + index / rate for both.
    assert (nanos(f.header.stamp) - end_ns - nanos(imu[0].header.stamp)) % 200_000 == 0

    # ground_truth: the labels.
    s = got["truth"][-1]
    assert s.crack_depth_m == 0.0 and s.load_torque_nm == 60.0
    assert s.cracked_gear == "driven" and s.cracked_tooth == 0
    assert abs(s.driver_speed_rad_s - 2000 * 2 * 3.141592653589793 / 60) < 1e-6
    assert abs(s.driven_speed_rad_s / s.driver_speed_rad_s - 1.2) < 1e-9
    assert s.pairs_in_contact in (1, 2)
    assert len(s.driver_teeth_in_contact) == s.pairs_in_contact
    assert 1e8 < s.mesh_stiffness_n_per_m < 1e9
    assert abs(s.crack_angle_rad - 60 * 3.141592653589793 / 180) < 1e-12

    # /diagnostics: two statuses named as diagnostic_updater names them, hardware_id set.
    d = got["diagnostics"][-1]
    names = [st.name for st in d.status]
    assert names == ["gearbox_sim: gear mesh", "gearbox_sim: simulator"], names
    assert all(st.hardware_id == "rig_7" for st in d.status)
    mesh, sim = d.status
    assert mesh.level == 0, mesh.message
    assert "driver/accel_y fm4" in status_values(mesh)
    values = status_values(sim)
    assert float(values["realtime_factor_achieved"]) == pytest.approx(1.0, abs=0.1)
    assert values["integrator_state_finite"] == "true"


# ---- inputs -------------------------------------------------------------------------------


def test_input_topics_change_ground_truth_and_features(spawn, node_binary, domain_id):
    dp = DomainParticipant(domain_id)
    truth = reader(dp, "rt/ground_truth", GearboxState, RELIABLE)
    features = reader(dp, "rt/fault_features", GearFaultFeatures, RELIABLE)
    diagnostics = reader(dp, "rt/diagnostics", DiagnosticArray, RELIABLE)
    crack = DataWriter(dp, Topic(dp, "rt/crack_depth", Float64), qos=RELIABLE)
    torque = DataWriter(dp, Topic(dp, "rt/load_torque", Float64), qos=RELIABLE)
    start_node(spawn, node_binary, domain_id)
    first(truth)
    healthy = wait_until(lambda: take(features), 5.0)
    # Healthy on the housing: FM4 2.18, below the WARN threshold 3.2 (crates/ros/src/topics.rs).
    assert healthy and healthy[-1].fm4 < 3.2

    def arrived(depth, load):
        return [s for s in take(truth) if s.crack_depth_m == depth and s.load_torque_nm == load]

    # Resend until matched (the first writes may precede discovery).
    changed = []
    deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
    while not changed and time.monotonic() < deadline:
        crack.write(Float64(0.0025))
        torque.write(Float64(80.0))
        changed = wait_until(lambda: arrived(0.0025, 80.0), 0.3)
    assert changed, "ground truth never showed the new crack and torque"
    changed_ns = nanos(changed[0].header.stamp)
    # The features of the first window that starts after the change see the deep crack
    # (FM4 15 at 2.5 mm on the housing, crates/ros/src/topics.rs), and the gear mesh status
    # turns ERROR.
    cracked = []
    deadline = time.monotonic() + 4.0
    while time.monotonic() < deadline and not cracked:
        cracked = [
            f for f in take(features) if nanos(f.header.stamp) - 800_000_000 >= changed_ns
        ]
        time.sleep(0.05)
    assert cracked, "no feature window after the change"
    assert cracked[0].fm4 > 6.0, cracked[0].fm4
    levels = []
    deadline = time.monotonic() + 3.0
    while time.monotonic() < deadline and 2 not in levels:
        levels += [d.status[0].level for d in take(diagnostics)]
        time.sleep(0.05)
    assert 2 in levels, levels


def test_parameter_services_answer_like_ros2_param(spawn, node_binary, domain_id):
    dp = DomainParticipant(domain_id)
    truth = reader(dp, "rt/gb/ground_truth", GearboxState, RELIABLE)
    start_node(spawn, node_binary, domain_id, ["-r", "__ns:=/gb", "-p", "load_torque_nm:=50.0"])
    fqn = "/gb/gearbox_sim"
    lister = ServiceClient(dp, fqn, "list_parameters", ListParametersRequest, ListParametersResponse)
    getter = ServiceClient(dp, fqn, "get_parameters", GetParametersRequest, GetParametersResponse)
    setter = ServiceClient(dp, fqn, "set_parameters", SetParametersRequest, SetParametersResponse)

    names = set(lister.call(ListParametersRequest([], 0)).result.names)
    for expected in ["crack_depth_m", "load_torque_nm", "gear.module_m", "use_sim_time",
                     "realtime_factor", "imu_rate_hz", "vibration_batch_s", "frame_id",
                     "record", "hardware_id", "crack_growth.to_m", "diagnostics.fm4_warn",
                     "sensor.driver.noise_density_mps2_per_sqrt_hz"]:
        assert expected in names, expected

    values = getter.call(GetParametersRequest(["load_torque_nm", "gear.driver_teeth", "frame_id"])).values
    assert values[0].double_value == 50.0
    assert values[1].integer_value == 30
    assert values[2].string_value == "imu_link"

    ok = setter.call(SetParametersRequest([Parameter("load_torque_nm", double_value(70.0))])).results
    assert [(r.successful, r.reason) for r in ok] == [(True, "")]
    assert wait_until(lambda: [s for s in take(truth) if s.load_torque_nm == 70.0], 3.0)

    geometry = setter.call(SetParametersRequest([Parameter("gear.module_m", double_value(0.003))])).results
    assert not geometry[0].successful
    assert "cannot be changed at run time" in geometry[0].reason, geometry[0].reason
    severing = setter.call(SetParametersRequest([Parameter("crack_depth_m", double_value(0.0031))])).results
    assert not severing[0].successful and "severs the tooth" in severing[0].reason
    typed = setter.call(SetParametersRequest([Parameter("crack_depth_m", string_value("deep"))])).results
    assert not typed[0].successful
    # The last valid values stay.
    values = getter.call(GetParametersRequest(["load_torque_nm", "crack_depth_m", "gear.module_m"])).values
    assert [v.double_value for v in values] == [70.0, 0.0, 0.002]


def test_bad_inputs_are_rejected_and_publishing_goes_on(spawn, node_binary, domain_id):
    dp = DomainParticipant(domain_id)
    imu = reader(dp, "rt/imu/data_raw", Imu)
    truth = reader(dp, "rt/ground_truth", GearboxState, RELIABLE)
    diagnostics = reader(dp, "rt/diagnostics", DiagnosticArray, RELIABLE)
    logs = reader(dp, "rt/rosout", Log, RELIABLE)
    crack = DataWriter(dp, Topic(dp, "rt/crack_depth", Float64), qos=RELIABLE)
    torque = DataWriter(dp, Topic(dp, "rt/load_torque", Float64), qos=RELIABLE)
    start_node(spawn, node_binary, domain_id)
    fqn = "/gearbox_sim"
    setter = ServiceClient(dp, fqn, "set_parameters", SetParametersRequest, SetParametersResponse)
    first(truth)
    # A valid value first, to know the writers are matched.
    deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
    seen = []
    while not seen and time.monotonic() < deadline:
        crack.write(Float64(0.0008))
        seen = wait_until(lambda: [s for s in take(truth) if s.crack_depth_m == 0.0008], 0.3)
    assert seen
    take(imu)
    t0 = time.monotonic()
    bad_cracks = [float("nan"), float("inf"), float("-inf"), -0.001, 1.5, 0.0031]
    bad_torques = [float("nan"), -5.0, 1e9, float("inf")]
    # A flood: 2000 bad messages in about a second, plus bad parameter sets.
    for k in range(2000):
        crack.write(Float64(bad_cracks[k % len(bad_cracks)]))
        torque.write(Float64(bad_torques[k % len(bad_torques)]))
        if k % 200 == 0:
            time.sleep(0.05)
    for value in [double_value(float("nan")), double_value(-1.0), string_value("x")]:
        result = setter.call(SetParametersRequest([Parameter("load_torque_nm", value)])).results
        assert not result[0].successful
    got = collect({"imu": imu, "truth": truth, "diagnostics": diagnostics, "logs": logs}, 2.5)
    elapsed = time.monotonic() - t0
    # Still publishing at its rate, with the last valid values.
    assert len(got["imu"]) / elapsed > 3500, len(got["imu"]) / elapsed
    assert got["truth"] and all(
        s.crack_depth_m == 0.0008 and s.load_torque_nm == 60.0 for s in got["truth"]
    )
    sim = [d.status[1] for d in got["diagnostics"]]
    assert sim, "diagnostics stopped"
    values = status_values(sim[-1])
    assert int(values["rejected_inputs"]) >= 100, values
    assert sim[-1].level == 1 or any(s.level == 1 for s in sim), [s.message for s in sim]
    messages = [entry.msg for entry in got["logs"]]
    assert any("rejected" in m and "not a finite number" in m for m in messages), messages[:5]
    assert any("more rejections not logged" in m for m in messages), "floods are rate-limited"


# ---- time, shutdown, recording --------------------------------------------------------------


def test_off_real_time_the_node_publishes_clock_and_stamps_in_sim_time(spawn, node_binary, domain_id):
    dp = DomainParticipant(domain_id)
    clock = reader(dp, "rt/clock", Clock)
    truth = reader(dp, "rt/ground_truth", GearboxState, RELIABLE)
    start_node(spawn, node_binary, domain_id, ["-p", "realtime_factor:=2.0"])
    first(truth)
    got = collect({"clock": clock, "truth": truth}, 2.0)
    assert got["clock"], "no /clock"
    ticks = [nanos(c.clock) for c in got["clock"]]
    assert ticks == sorted(ticks)
    # Sim time starts at 0: stamps are seconds into the run, not Unix time.
    assert got["truth"][-1].header.stamp.sec < 100
    # Factor 2: about 4 s of sim time in 2 s of wall time (ground truth at 100 Hz of sim time).
    assert 300 <= len(got["truth"]) <= 500, len(got["truth"])


def test_unpaced_run_goes_faster_than_real_time(spawn, node_binary, domain_id):
    dp = DomainParticipant(domain_id)
    vibration = reader(dp, "rt/vibration", VibrationBatch, RELIABLE)
    proc = start_node(spawn, node_binary, domain_id, ["-p", "realtime_factor:=0.0"],
                      flags=["--duration-s", "20"])
    batches = first(vibration)
    t0 = time.monotonic()
    code = proc.wait(timeout=30)
    wall = time.monotonic() - t0
    batches += take(vibration)
    assert code == 0
    assert wall < 15.0, f"20 s of sim time took {wall:.1f} s"
    assert len(batches) > 100


def test_topics_nobody_subscribes_are_not_written_and_a_late_subscriber_gets_them(
        spawn, node_binary, domain_id):
    """Issue 10: a message of a topic no subscription matched is not written to DDS (the stop
    summary counts it); a subscriber that comes later receives the topic from then on, at its
    rate."""
    dp = DomainParticipant(domain_id)
    vibration = reader(dp, "rt/vibration", VibrationBatch)
    proc = start_node(spawn, node_binary, domain_id, flags=["--duration-s", "6"])
    first(vibration)
    time.sleep(1.0)
    imu = reader(dp, "rt/imu/data_raw", Imu)
    first(imu)
    got = collect({"imu": imu}, 2.0)
    # 5000 messages a second at the defaults; best effort on loopback loses a few, and more
    # when the Python reader shares the 2 cores (7506 in 2 s with the soak bench beside it).
    assert len(got["imu"]) > 0.7 * 2.0 * 5000, len(got["imu"])
    assert proc.wait(timeout=30) == 0
    summary = [line for line in proc.stderr_text().splitlines() if "stopping" in line]
    assert summary, "no stop summary"
    m = re.search(r"(\d+) messages published \((\d+) more had no subscriber\)", summary[-1])
    assert m, summary[-1]
    published, unsubscribed = int(m.group(1)), int(m.group(2))
    # The IMU topic before its subscriber came (>= 1 s: 5000 messages) and the topics nobody
    # took (ground_truth, fault_features, /diagnostics, spectrum) were not written.
    assert unsubscribed > 5000, summary[-1]
    assert published > 10000, summary[-1]


KILLED_SUBSCRIBER = """
import sys, time
sys.path.insert(0, sys.argv[2])
from cyclonedds.domain import DomainParticipant
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from node_types import BEST_EFFORT, Imu
dp = DomainParticipant(int(sys.argv[1]))
imu = DataReader(dp, Topic(dp, "rt/imu/data_raw", Imu), qos=BEST_EFFORT)
while not imu.take(N=100):
    time.sleep(0.01)
print("receiving", flush=True)
time.sleep(600)
"""


def test_a_subscriber_whose_participant_died_is_no_longer_written_to(
        spawn, node_binary, domain_id):
    """Issue 14: a participant that dies (SIGKILL: it announces nothing) is lost when its lease
    runs out (Cyclone DDS's default: 10 s), and its readers with it. The node must then stop
    writing the IMU topic that participant alone read. ros2-client kept the readers of a lost
    participant as matched (fixed by vendor patch 4 of ros2-client): the node went on writing
    5000 IMU messages a second to nobody, and kept each reader's GUID for ever."""
    watcher = DomainParticipant(domain_id)
    vibration = reader(watcher, "rt/vibration", VibrationBatch)
    proc = start_node(spawn, node_binary, domain_id, flags=["--duration-s", "32"])
    subscriber = subprocess.Popen(
        [sys.executable, "-c", KILLED_SUBSCRIBER, str(domain_id), str(Path(__file__).parent)],
        stdout=subprocess.PIPE, text=True)
    try:
        first(vibration)
        assert subscriber.stdout.readline().strip() == "receiving"
        time.sleep(1.0)
    finally:
        subscriber.kill()
        subscriber.wait()
    killed_at = time.monotonic()
    assert proc.wait(timeout=60) == 0
    remaining_s = time.monotonic() - killed_at
    assert remaining_s > 20.0, f"only {remaining_s:.1f} s of the run were left"
    summary = [line for line in proc.stderr_text().splitlines() if "stopping" in line]
    assert summary, "no stop summary"
    m = re.search(r"(\d+) messages published \((\d+) more had no subscriber\)", summary[-1])
    assert m, summary[-1]
    unsubscribed = int(m.group(2))
    print(f"{remaining_s:.1f} s after the kill: {summary[-1]}")
    # From the lease's end (10 s, RustDDS checks every 2 s; 14 s allowed) on, the IMU messages
    # (5000 a second) had no subscriber; unpatched, only the topics nobody ever read counted.
    assert unsubscribed > 5000 * (remaining_s - 14.0), summary[-1]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_stops_within_a_second(spawn, node_binary, domain_id, sig):
    dp = DomainParticipant(domain_id)
    truth = reader(dp, "rt/ground_truth", GearboxState, RELIABLE)
    proc = start_node(spawn, node_binary, domain_id)
    first(truth)
    code, elapsed_s = stop_with(proc, sig, timeout_s=1.0)
    assert code == 0, f"exit code {code} after {elapsed_s:.2f} s"
    assert elapsed_s < 1.0


def test_record_writes_every_topic_to_a_bag(spawn, node_binary, domain_id, tmp_path):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    dp = DomainParticipant(domain_id)
    truth = reader(dp, "rt/gb/ground_truth", GearboxState, RELIABLE)
    bag_dir = tmp_path / "run"
    proc = start_node(spawn, node_binary, domain_id, ["-r", "__ns:=/gb"],
                      flags=["--record", str(bag_dir)])
    first(truth)
    time.sleep(2.0)
    code, _ = stop_with(proc, signal.SIGINT, timeout_s=2.0)
    assert code == 0
    assert (bag_dir / "metadata.yaml").exists()
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for msg in (REPO_ROOT / "msg").glob("*.msg"):
        types.update(get_types_from_msg(msg.read_text(), f"gearbox_sim/msg/{msg.stem}"))
    store.register(types)
    counts = {}
    with AnyReader([bag_dir], default_typestore=store) as bag:
        for connection, _, raw in bag.messages():
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
            if connection.topic == "/gb/ground_truth":
                decoded = bag.deserialize(raw, connection.msgtype)
                assert decoded.load_torque_nm == 60.0
    for topic in ["/gb/imu/data_raw", "/gb/vibration", "/gb/ground_truth", "/diagnostics",
                  "/gb/fault_features"]:
        assert counts.get(topic, 0) > 0, (topic, counts)
    assert counts["/gb/imu/data_raw"] >= 7500


# ---- configuration errors and launch files ------------------------------------------------


def test_a_bad_params_file_exits_2_naming_key_and_file(spawn, node_binary, domain_id, tmp_path):
    params = tmp_path / "bad.yaml"
    params.write_text("/**:\n  ros__parameters:\n    crack_depth_m: 0.0031\n")
    proc = start_node(spawn, node_binary, domain_id, ["--params-file", str(params)])
    _, err = proc.communicate(timeout=20)
    assert proc.returncode == 2, err
    assert "crack_depth_m" in err and "bad.yaml" in err, err


def launch_commands(launch_file, binary):
    """What launch_ros runs for each <node> of an XML launch file (docs/design/ros.md):
    `<exec> --ros-args -r __node:=NAME -r __ns:=/NS --params-file FILE`."""
    commands = []
    for node in ET.parse(launch_file).getroot().iter("node"):
        exe = node.get("exec").replace("$(var gearbox_sim)", str(binary))
        namespace = "/" + node.get("namespace").strip("/")
        argv = [exe, "--ros-args", "-r", f"__node:={node.get('name')}", "-r", f"__ns:={namespace}"]
        for param in node.iter("param"):
            argv += ["--params-file", param.get("from").replace("$(dirname)", str(launch_file.parent))]
        commands.append((f"{namespace}/{node.get('name')}", argv))
    return commands


@pytest.mark.parametrize(
    "launch", sorted(p.name for p in LAUNCH_DIR.glob("*.launch.xml")))
def test_launch_file_starts_its_nodes(spawn, node_binary, domain_id, launch):
    dp = DomainParticipant(domain_id)
    commands = launch_commands(LAUNCH_DIR / launch, node_binary)
    assert commands
    readers = {}
    for fqn, argv in commands:
        readers[fqn] = reader(dp, f"rt{ns_of(fqn)}/ground_truth", GearboxState, RELIABLE)
        spawn(argv, rust_env(domain_id))
    for fqn, rd in readers.items():
        samples = first(rd)
        assert samples[-1].load_torque_nm > 0, fqn
    if launch == "fleet.launch.xml":
        depths = {fqn: first(rd)[-1].crack_depth_m for fqn, rd in readers.items()}
        assert depths == {
            "/fleet/gearbox_1/gearbox_sim": 0.0,
            "/fleet/gearbox_2/gearbox_sim": 0.0008,
            "/fleet/gearbox_3/gearbox_sim": 0.0016,
        }, depths
