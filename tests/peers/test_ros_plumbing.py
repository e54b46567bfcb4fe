"""The ROS plumbing (examples/ros_plumbing_demo.rs) against an independent DDS implementation,
Cyclone DDS, in a private loopback-only namespace (see conftest.py for how to run).

Wire facts checked here come from the ROS 2 design article "Topic and Service name mapping to
DDS" (rt/ rq/ rr/ prefixes, `pkg::msg::dds_::Type_` names), rcl_interfaces' .msg/.srv files
(parameter service types), rclcpp (read-only reason text, /clock type rosgraph_msgs/Clock) and
the OMG DDS-RPC "enhanced" service mapping that ros2-client uses for its servers (as
rmw_fastrtps): the request identity travels in the RELATED_SAMPLE_IDENTITY inline QoS, not in
the payload. ros2-client 0.12.1 (src/service/wrappers.rs) reads no payload header in that
mapping and, when the inline QoS is absent (Cyclone's plain writer sends none), answers with
the request's own sample identity; so the Python side sends and receives bare request and
response structs.
"""

import signal
import time
from dataclasses import dataclass

import pytest
from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsPublication
from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.internal import InvalidSample
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
import cyclonedds.idl.types as t

from conftest import rust_env, stop_with, wait_until

# ---- wire types, exact DDS names ---------------------------------------------------------


@dataclass
class Float64(IdlStruct, typename="std_msgs::msg::dds_::Float64_"):
    data: t.float64


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: t.int32
    nanosec: t.uint32


@dataclass
class Clock(IdlStruct, typename="rosgraph_msgs::msg::dds_::Clock_"):
    clock: Time


@dataclass
class Log(IdlStruct, typename="rcl_interfaces::msg::dds_::Log_"):
    stamp: Time
    level: t.uint8
    name: str
    msg: str
    file: str
    function: str
    line: t.uint32


# rcl_interfaces/msg/ParameterType
PARAMETER_NOT_SET, PARAMETER_BOOL, PARAMETER_INTEGER, PARAMETER_DOUBLE, PARAMETER_STRING = range(5)


@dataclass
class ParameterValue(IdlStruct, typename="rcl_interfaces::msg::dds_::ParameterValue_"):
    type: t.uint8
    bool_value: bool
    integer_value: t.int64
    double_value: t.float64
    string_value: str
    byte_array_value: t.sequence[t.uint8]
    bool_array_value: t.sequence[bool]
    integer_array_value: t.sequence[t.int64]
    double_array_value: t.sequence[t.float64]
    string_array_value: t.sequence[str]


def double_value(x):
    return ParameterValue(PARAMETER_DOUBLE, False, 0, x, "", [], [], [], [], [])


def string_value(s):
    return ParameterValue(PARAMETER_STRING, False, 0, 0.0, s, [], [], [], [], [])


@dataclass
class Parameter(IdlStruct, typename="rcl_interfaces::msg::dds_::Parameter_"):
    name: str
    value: ParameterValue


@dataclass
class SetParametersResult(IdlStruct, typename="rcl_interfaces::msg::dds_::SetParametersResult_"):
    successful: bool
    reason: str


@dataclass
class ListParametersResult(IdlStruct, typename="rcl_interfaces::msg::dds_::ListParametersResult_"):
    names: t.sequence[str]
    prefixes: t.sequence[str]


@dataclass
class ListParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::ListParameters_Request_"):
    prefixes: t.sequence[str]
    depth: t.uint64


@dataclass
class ListParametersResponse(
    IdlStruct, typename="rcl_interfaces::srv::dds_::ListParameters_Response_"
):
    result: ListParametersResult


@dataclass
class GetParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameters_Request_"):
    names: t.sequence[str]


@dataclass
class GetParametersResponse(
    IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameters_Response_"
):
    values: t.sequence[ParameterValue]


@dataclass
class SetParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::SetParameters_Request_"):
    parameters: t.sequence[Parameter]


@dataclass
class SetParametersResponse(
    IdlStruct, typename="rcl_interfaces::srv::dds_::SetParameters_Response_"
):
    results: t.sequence[SetParametersResult]


# ---- helpers ------------------------------------------------------------------------------

XCDR1 = Policy.DataRepresentation(use_cdrv0_representation=True)
BEST_EFFORT = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(100), XCDR1)
RELIABLE = Qos(
    Policy.Reliability.Reliable(max_blocking_time=1_000_000_000),
    Policy.History.KeepLast(100),
    XCDR1,
)

DISCOVERY_TIMEOUT_S = 15.0


def reader(dp, topic_name, cls, qos=BEST_EFFORT):
    return DataReader(dp, Topic(dp, topic_name, cls), qos=qos)


def take_valid(rd, n=1000):
    return [s for s in rd.take(N=n) if not isinstance(s, InvalidSample)]


def collect(rd, seconds):
    got = []
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        got.extend(take_valid(rd))
        time.sleep(0.01)
    return got


def first_sample(rd, timeout_s=DISCOVERY_TIMEOUT_S):
    samples = wait_until(lambda: take_valid(rd), timeout_s)
    assert samples, "no sample arrived"
    return samples[0]


def start_demo(spawn, demo_binary, domain_id, ros_args=(), **env):
    argv = [demo_binary]
    if ros_args:
        argv += ["--ros-args", *ros_args]
    return spawn(argv, rust_env(domain_id, **env))


class ServiceClient:
    """A client of one ros2-client parameter service (enhanced mapping, no payload header)."""

    def __init__(self, dp, node_fqn, service, req_cls, resp_cls):
        self.writer = DataWriter(
            dp, Topic(dp, f"rq{node_fqn}/{service}Request", req_cls), qos=RELIABLE
        )
        self.reader = reader(dp, f"rr{node_fqn}/{service}Reply", resp_cls, qos=RELIABLE)

    def call(self, request, timeout_s=DISCOVERY_TIMEOUT_S):
        # Until the server's request reader is matched a request would be lost; resend until
        # an answer comes (parameter reads are idempotent; sets of the same value are too).
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self.writer.write(request)
            replies = wait_until(lambda: take_valid(self.reader), 0.5)
            if replies:
                return replies[0]
        pytest.fail(f"no reply to {request!r}")


# ---- tests --------------------------------------------------------------------------------


def test_counter_arrives_at_100_hz_on_the_relative_topic(spawn, demo_binary, domain_id):
    dp = DomainParticipant(domain_id)
    rd = reader(dp, "rt/counter", Float64)
    start_demo(spawn, demo_binary, domain_id)
    first = first_sample(rd)
    window_s = 3.0
    got = collect(rd, window_s)
    rate_hz = len(got) / window_s
    # Nominal 100 Hz (the demo's rate_hz); loose bounds since both sides share 2 busy cores.
    assert 70 <= rate_hz <= 130, f"rate {rate_hz:.1f} Hz"
    values = [first.data] + [s.data for s in got]
    assert all(b > a for a, b in zip(values, values[1:])), "counter must increase"


def test_namespace_and_topic_remaps_move_the_topic(spawn, demo_binary, domain_id):
    dp = DomainParticipant(domain_id)
    moved = reader(dp, "rt/gearbox/left/moved_counter", Float64)
    original = reader(dp, "rt/counter", Float64)
    in_ns = reader(dp, "rt/gearbox/left/counter", Float64)
    start_demo(
        spawn,
        demo_binary,
        domain_id,
        ["-r", "__ns:=/gearbox/left", "-r", "counter:=moved_counter"],
    )
    first_sample(moved)
    # The remap is applied after expansion, so nothing is on the unremapped names.
    assert not collect(original, 1.0)
    assert not collect(in_ns, 0.5)


def test_node_rename_moves_parameter_services_and_private_names(spawn, demo_binary, domain_id):
    dp = DomainParticipant(domain_id)
    start_demo(spawn, demo_binary, domain_id, ["-r", "__node:=renamed", "-r", "__ns:=/ns"])
    client = ServiceClient(
        dp, "/ns/renamed", "list_parameters", ListParametersRequest, ListParametersResponse
    )
    reply = client.call(ListParametersRequest([], 0))
    assert "gain" in reply.result.names


def test_ros_domain_id_selects_the_domain(spawn, demo_binary, domain_id):
    other_domain = domain_id + 100
    dp_right = DomainParticipant(domain_id)
    dp_wrong = DomainParticipant(other_domain)
    right = reader(dp_right, "rt/counter", Float64)
    wrong = reader(dp_wrong, "rt/counter", Float64)
    start_demo(spawn, demo_binary, domain_id)
    first_sample(right)
    assert not collect(wrong, 1.5)


def test_invalid_ros_domain_id_is_a_clear_error(spawn, demo_binary, domain_id):
    proc = spawn([demo_binary], rust_env(domain_id, ROS_DOMAIN_ID="300"))
    _, err = proc.communicate(timeout=20)
    assert proc.returncode != 0
    assert "ROS_DOMAIN_ID" in err and "300" in err, err


def test_clock_has_the_rosgraph_clock_type_and_advances(spawn, demo_binary, domain_id):
    dp = DomainParticipant(domain_id)
    rd = reader(dp, "rt/clock", Clock)
    publications = BuiltinDataReader(dp, BuiltinTopicDcpsPublication)
    start_demo(spawn, demo_binary, domain_id)
    first = first_sample(rd)
    later = collect(rd, 0.5)
    assert later, "clock stopped"
    t0 = first.clock.sec + first.clock.nanosec * 1e-9
    t1 = later[-1].clock.sec + later[-1].clock.nanosec * 1e-9
    assert t1 > t0
    types = set()
    for _ in range(50):
        types |= {
            p.type_name
            for p in publications.take(N=100)
            if not isinstance(p, InvalidSample) and p.topic_name == "rt/clock"
        }
        if types:
            break
        time.sleep(0.1)
    assert types == {"rosgraph_msgs::msg::dds_::Clock_"}


def test_parameter_services_list_get_set(spawn, demo_binary, domain_id):
    dp = DomainParticipant(domain_id)
    logs = reader(dp, "rt/rosout", Log)
    echo = reader(dp, "rt/echo", Float64, qos=RELIABLE)
    start_demo(spawn, demo_binary, domain_id, ["-p", "label:=from_cli"])
    fqn = "/ros_plumbing_demo"
    lister = ServiceClient(dp, fqn, "list_parameters", ListParametersRequest, ListParametersResponse)
    getter = ServiceClient(dp, fqn, "get_parameters", GetParametersRequest, GetParametersResponse)
    setter = ServiceClient(dp, fqn, "set_parameters", SetParametersRequest, SetParametersResponse)

    names = set(lister.call(ListParametersRequest([], 0)).result.names)
    assert {"rate_hz", "gain", "label", "use_sim_time"} <= names

    values = getter.call(GetParametersRequest(["rate_hz", "label", "use_sim_time"])).values
    assert (values[0].type, values[0].double_value) == (PARAMETER_DOUBLE, 100.0)
    assert (values[1].type, values[1].string_value) == (PARAMETER_STRING, "from_cli")
    assert (values[2].type, values[2].bool_value) == (PARAMETER_BOOL, False)

    # Accepted set: reaches the application (echo uses the new gain) and /rosout.
    ok = setter.call(SetParametersRequest([Parameter("gain", double_value(3.0))])).results
    assert [(r.successful, r.reason) for r in ok] == [(True, "")]
    assert getter.call(GetParametersRequest(["gain"])).values[0].double_value == 3.0

    # Rejected by the validator: the reason comes back verbatim.
    bad = setter.call(SetParametersRequest([Parameter("gain", double_value(-1.0))])).results
    assert not bad[0].successful
    assert bad[0].reason == "gain must be finite and >= 0, got -1", bad[0].reason
    assert getter.call(GetParametersRequest(["gain"])).values[0].double_value == 3.0

    # Read-only: refused with rclcpp's reason text.
    ro = setter.call(SetParametersRequest([Parameter("rate_hz", double_value(50.0))])).results
    assert not ro[0].successful
    assert ro[0].reason == "parameter 'rate_hz' cannot be set because it is read-only"

    # Type change: refused by ros2-client's store.
    typed = setter.call(SetParametersRequest([Parameter("gain", string_value("x"))])).results
    assert not typed[0].successful

    log_lines = [entry.msg for entry in collect(logs, 1.0)]
    assert any("parameter gain set to Double(3.0)" in m for m in log_lines), log_lines

    writer = DataWriter(dp, Topic(dp, "rt/input", Float64), qos=RELIABLE)
    echoed = []
    deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
    while not echoed and time.monotonic() < deadline:
        writer.write(Float64(2.0))
        echoed = wait_until(lambda: take_valid(echo), 0.3)
    assert echoed and echoed[0].data == 6.0


@pytest.mark.parametrize(
    "level_rule", ["warn", "ros_plumbing_demo:=WARN"], ids=["default", "per-logger"]
)
def test_rosout_honours_log_level(spawn, demo_binary, domain_id, level_rule):
    dp = DomainParticipant(domain_id)
    logs = reader(dp, "rt/rosout", Log)
    start_demo(spawn, demo_binary, domain_id, ["--log-level", level_rule])
    fqn = "/ros_plumbing_demo"
    setter = ServiceClient(dp, fqn, "set_parameters", SetParametersRequest, SetParametersResponse)
    getter = ServiceClient(dp, fqn, "get_parameters", GetParametersRequest, GetParametersResponse)
    ok = setter.call(SetParametersRequest([Parameter("label", string_value("quiet"))])).results
    assert ok[0].successful
    assert getter.call(GetParametersRequest(["label"])).values[0].string_value == "quiet"
    # The change is logged at info (seen on /rosout in test_parameter_services_list_get_set);
    # with the level at warn it must not be published.
    entries = collect(logs, 1.0)
    assert not [e.msg for e in entries if e.level < 30], [e.msg for e in entries]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_stops_within_a_second(spawn, demo_binary, domain_id, sig):
    dp = DomainParticipant(domain_id)
    rd = reader(dp, "rt/counter", Float64)
    proc = start_demo(spawn, demo_binary, domain_id)
    first_sample(rd)
    code, elapsed_s = stop_with(proc, sig, timeout_s=1.0)
    assert code == 0, f"exit code {code} after {elapsed_s:.2f} s"
    assert elapsed_s < 1.0
