"""The node's faults beside the crack, changed while it runs (release build, Cyclone DDS peer,
private loopback-only namespace; see conftest.py).

Oracles: the node's contract in docs/node.md ("Ground truth of the faults", "Parameters":
every active fault in ground_truth.faults with its gear, tooth and severity; the spall_depth
and chip_length input topics and the fault parameters go through one validator; a rejected
value is answered with a reason naming it and changes nothing) and the physics of a spall
(docs/model.md, docs/design/faults.md): material removed from the loaded flank lowers the
stiffness of the pair whose tooth is spalled while the contact crosses the spall, and of no
other pair.
"""

import time

from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.topic import Topic

from conftest import wait_until
from node_types import RELIABLE, DiagnosticArray, Float64, GearboxState, Imu
from test_node import (
    DISCOVERY_TIMEOUT_S,
    collect,
    first,
    node_binary,  # noqa: F401 (a fixture)
    reader,
    start_node,
    status_values,
    take,
)
from test_ros_plumbing import (
    Parameter,
    ParameterValue,
    SetParametersRequest,
    SetParametersResponse,
    ServiceClient,
    double_value,
    string_value,
)

PARAMETER_INTEGER = 2
SPALLED_TOOTH = 0  # spall.tooth's default, on the driven gear
# 0.35 ms: 7 model samples, off every multiple of the 1 ms mesh period at 2000 rpm, so the
# ground truth samples the whole mesh cycle.
GROUND_TRUTH_PERIOD = ["-p", "ground_truth_period_s:=0.00035"]


def integer_value(i):
    return ParameterValue(PARAMETER_INTEGER, False, i, 0.0, "", [], [], [], [], [])


def faults_of(state):
    return [(f.kind, f.gear, f.tooth) for f in state.faults]


def set_one(setter, name, value):
    result = setter.call(SetParametersRequest([Parameter(name, value)])).results
    return result[0].successful, result[0].reason


def spalled_in_contact(state):
    return SPALLED_TOOTH in state.driven_teeth_in_contact


def test_a_spall_set_at_run_time_shows_in_ground_truth_and_in_the_stiffness(
        spawn, node_binary, domain_id):
    dp = DomainParticipant(domain_id)
    truth = reader(dp, "rt/ground_truth", GearboxState, RELIABLE)
    spall_depth = DataWriter(dp, Topic(dp, "rt/spall_depth", Float64), qos=RELIABLE)
    start_node(spawn, node_binary, domain_id, [*GROUND_TRUTH_PERIOD, "-p", "chip.tooth:=10"])
    setter = ServiceClient(dp, "/gearbox_sim", "set_parameters", SetParametersRequest,
                           SetParametersResponse)
    first(truth)
    healthy = collect({"truth": truth}, 1.5)["truth"]
    assert healthy and all(s.faults == [] for s in healthy), "a healthy gearbox has no fault"
    healthy_min = min(s.mesh_stiffness_n_per_m for s in healthy)
    healthy_max = max(s.mesh_stiffness_n_per_m for s in healthy)
    assert sum(map(spalled_in_contact, healthy)) > 20, "the spalled tooth is sampled in contact"

    # The width by parameter (a spall of depth 0 is still healthy), the depth by topic.
    assert set_one(setter, "spall.width_m", double_value(0.012)) == (True, "")
    deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
    spalled = []
    while not spalled and time.monotonic() < deadline:
        spall_depth.write(Float64(0.0004))
        spalled = wait_until(lambda: [s for s in take(truth) if s.faults], 0.3)
    assert spalled, "ground_truth never showed the spall"
    fault = spalled[0].faults[0]
    assert faults_of(spalled[0]) == [("spall", "driven", SPALLED_TOOTH)]
    assert (fault.depth_m, fault.length_m, fault.width_m) == (0.0004, 0.001, 0.012)
    assert fault.count == 0 and fault.amplitude_m == 0.0

    after = spalled + collect({"truth": truth}, 1.5)["truth"]
    on_spall = [s.mesh_stiffness_n_per_m for s in after if spalled_in_contact(s)]
    elsewhere = [s.mesh_stiffness_n_per_m for s in after if not spalled_in_contact(s)]
    assert on_spall and elsewhere
    # The pair with the spalled tooth loses stiffness where the contact crosses the spall (in
    # single-tooth contact, around the pitch circle): below anything the healthy mesh reaches.
    assert min(on_spall) < 0.9 * healthy_min, (min(on_spall), healthy_min)
    # The other pairs are untouched: the healthy range, to rounding.
    assert min(elsewhere) >= healthy_min * (1 - 1e-9), (min(elsewhere), healthy_min)
    assert max(elsewhere) <= healthy_max * (1 + 1e-9), (max(elsewhere), healthy_max)

    # A whole-table rebuild (a missing tooth appears) and a chip by topic, on teeth of their
    # own: all three listed, in the engine's order.
    chip_length = DataWriter(dp, Topic(dp, "rt/chip_length", Float64), qos=RELIABLE)
    assert set_one(setter, "missing_tooth.tooth", integer_value(5)) == (True, "")
    deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
    three = []
    while not three and time.monotonic() < deadline:
        chip_length.write(Float64(0.001))
        three = wait_until(lambda: [s for s in take(truth) if len(s.faults) == 3], 0.3)
    assert three, "ground_truth never showed spall, chip and missing tooth"
    assert faults_of(three[-1]) == [("spall", "driven", 0), ("chip", "driven", 10),
                                    ("missing_tooth", "driven", 5)]
    # The missing tooth carries nothing: no pair with it has stiffness.
    gone = collect({"truth": truth}, 1.0)["truth"]
    alone = [s for s in gone if s.driven_teeth_in_contact == [5]]
    assert all(s.mesh_stiffness_n_per_m == 0.0 for s in alone), alone[:1]


def test_bad_fault_values_are_rejected_by_name_and_the_node_goes_on(spawn, node_binary, domain_id):
    dp = DomainParticipant(domain_id)
    imu = reader(dp, "rt/imu/data_raw", Imu)
    truth = reader(dp, "rt/ground_truth", GearboxState, RELIABLE)
    diagnostics = reader(dp, "rt/diagnostics", DiagnosticArray, RELIABLE)
    spall_depth = DataWriter(dp, Topic(dp, "rt/spall_depth", Float64), qos=RELIABLE)
    chip_length = DataWriter(dp, Topic(dp, "rt/chip_length", Float64), qos=RELIABLE)
    start_node(spawn, node_binary, domain_id)
    setter = ServiceClient(dp, "/gearbox_sim", "set_parameters", SetParametersRequest,
                           SetParametersResponse)
    first(truth)
    deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
    seen = []
    while not seen and time.monotonic() < deadline:
        spall_depth.write(Float64(0.0002))
        seen = wait_until(lambda: [s for s in take(truth) if s.faults], 0.3)
    assert seen and seen[0].faults[0].depth_m == 0.0002

    # Parameters: each refusal names the parameter and why.
    for name, value, why in [
        ("spall.depth_m", double_value(0.01), "spall.depth_m = 0.01"),
        ("spall.depth_m", double_value(-1e-4), "spall.depth_m = -0.0001"),
        ("spall.depth_m", string_value("deep"), ""),
        ("chip.length_m", double_value(0.05), "chip.length_m = 0.05"),
        ("missing_tooth.tooth", integer_value(99), "does not exist"),
        ("missing_tooth.tooth", integer_value(-3), "missing_tooth.tooth"),
        # Tooth 0 of the driven gear carries the spall.
        ("missing_tooth.tooth", integer_value(0), "give each fault its own tooth"),
        ("spall.tooth", integer_value(3), "cannot be changed at run time"),
        ("pitting.seed", integer_value(3), "cannot be changed at run time"),
    ]:
        ok, reason = set_one(setter, name, value)
        assert not ok, (name, value)
        assert why in reason, (name, reason)
    # Topics: a flood of bad values, screened per message.
    take(imu)
    t0 = time.monotonic()
    for k in range(600):
        spall_depth.write(Float64([float("nan"), -1e-3, 1.5, float("inf")][k % 4]))
        chip_length.write(Float64([float("-inf"), -2e-3, 3.0][k % 3]))
        if k % 100 == 0:
            time.sleep(0.05)
    got = collect({"imu": imu, "truth": truth, "diagnostics": diagnostics}, 2.0)
    elapsed = time.monotonic() - t0
    # Still publishing (5 kHz; a loose bound: both sides share two cores with other work), with
    # the last valid faults.
    assert len(got["imu"]) / elapsed > 2500, len(got["imu"]) / elapsed
    assert got["truth"] and all(
        faults_of(s) == [("spall", "driven", 0)] and s.faults[0].depth_m == 0.0002
        for s in got["truth"])
    sim = [d.status[1] for d in got["diagnostics"]]
    assert sim, "diagnostics stopped"
    values = status_values(sim[-1])
    assert int(values["rejected_inputs"]) >= 100, values
    assert any(w in values["last_rejection"] for w in ["spall_depth", "chip_length"]), values
