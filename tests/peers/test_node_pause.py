"""The node (release build, defaults: real time) paused with SIGSTOP for 5 s and resumed with
SIGCONT (issue 14 item 3, docs/node.md "SIGSTOP and SIGCONT"): it reports the lateness and its
DDS participant delivers again, to the subscribers matched before the pause and to one that
joins after. Cyclone DDS peers in the private namespace (conftest.py).

Before the RustDDS patch 2 (vendor/README.md) the node's participant delivered nothing more
after a stop of 3 s or more while the node counted its publications as sent.
"""

import signal
import time

from cyclonedds.domain import DomainParticipant
from cyclonedds.internal import InvalidSample
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from conftest import built, rust_env, stop_with, wait_until
from node_types import BEST_EFFORT, RELIABLE, DiagnosticArray, GearboxState, VibrationBatch, nanos

PAUSE_S = 5.0
DISCOVERY_TIMEOUT_S = 15.0
# After SIGCONT the node publishes (or lets go) its 5 s backlog; fresh samples must follow
# within this (loose: two shared cores).
RECOVERY_TIMEOUT_S = 8.0


def take(rd):
    return [s for s in rd.take(N=5000) if not isinstance(s, InvalidSample)]


def subscriber(domain_id, topic, cls, qos):
    """A reader on its own participant, as a separate ROS node would be."""
    dp = DomainParticipant(domain_id)
    return dp, DataReader(dp, Topic(dp, topic, cls), qos=qos)


def simulator_status(diag):
    for st in diag.status:
        if st.name.endswith(": simulator"):
            return {kv.key: kv.value for kv in st.values}
    return None


def newest_stamp_s(samples):
    return max(nanos(s.header.stamp) for s in samples) * 1e-9


def fresh_after(rd, since_wall_s, timeout_s):
    """Takes from rd until a sample stamped after since_wall_s arrives; returns its stamp."""
    def fresh():
        got = take(rd)
        return got and newest_stamp_s(got) > since_wall_s and newest_stamp_s(got)

    return wait_until(fresh, timeout_s)


def test_the_node_delivers_again_after_sigstop_and_sigcont(spawn, domain_id):
    streams = {
        "vibration": subscriber(domain_id, "rt/vibration", VibrationBatch, BEST_EFFORT),
        "ground_truth": subscriber(domain_id, "rt/ground_truth", GearboxState, RELIABLE),
    }
    _, diagnostics = subscriber(domain_id, "rt/diagnostics", DiagnosticArray, RELIABLE)
    node = spawn([built("gearbox_sim", "GEARBOX_NODE_BIN")], rust_env(domain_id))
    for name, (_, rd) in streams.items():
        assert wait_until(lambda rd=rd: take(rd), DISCOVERY_TIMEOUT_S), f"{name}: nothing before"
    time.sleep(2.0)  # steady state

    node.send_signal(signal.SIGSTOP)
    time.sleep(PAUSE_S)
    node.send_signal(signal.SIGCONT)
    resumed_wall_s = time.time()

    # The subscribers matched before the pause receive samples stamped after the resume.
    for name, (_, rd) in streams.items():
        stamp = fresh_after(rd, resumed_wall_s, RECOVERY_TIMEOUT_S)
        assert stamp, f"{name}: no sample stamped after the resume within {RECOVERY_TIMEOUT_S} s"

    # A subscriber that joins after the resume receives too.
    late = {
        "vibration": subscriber(domain_id, "rt/vibration", VibrationBatch, BEST_EFFORT),
        "ground_truth": subscriber(domain_id, "rt/ground_truth", GearboxState, RELIABLE),
    }
    joined_wall_s = time.time()
    for name, (_, rd) in late.items():
        stamp = fresh_after(rd, joined_wall_s - 1.0, DISCOVERY_TIMEOUT_S)
        assert stamp, f"{name}: a subscriber that joined after the resume saw nothing"

    # The simulator status reports the pause as lateness (about the pause's length).
    def reported():
        statuses = [simulator_status(d) for d in take(diagnostics)]
        late_ones = [s for s in statuses if s and float(s["max_lateness_s"]) >= PAUSE_S - 1.0]
        return late_ones[-1] if late_ones else None

    status = wait_until(reported, 5.0)
    assert status, "no simulator status reporting the pause's lateness"
    assert int(status["late_messages"]) > 0, status
    assert float(status["max_lateness_s"]) < PAUSE_S + 2.0, status

    code, _ = stop_with(node, signal.SIGINT, 10.0)
    assert code == 0
    summary = [line for line in node.stderr_text().splitlines() if "stopping" in line]
    assert summary, "no stop summary"
    max_us = float(summary[-1].split(" max ")[1].split(" us")[0])
    assert PAUSE_S - 1.0 <= max_us * 1e-6 < PAUSE_S + 2.0, summary[-1]
