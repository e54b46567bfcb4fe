"""What faults leave behind in the node's memory, one fault at a time (benches/memory_probe.py,
short versions; docs/node.md "Soak"). Judged on the heap in use the node reports
(`heap_in_use_bytes` on /diagnostics: live blocks, not the free pages glibc keeps), with RSS as
a loose second bound. Each test runs its own node (release build) on its own domain.
"""

import sys
import time
from dataclasses import dataclass

import cyclonedds.idl.types as types
import pytest
from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from conftest import REPO_ROOT, wait_until

sys.path.insert(0, str(REPO_ROOT / "benches"))

import memory_probe  # noqa: E402
import soak  # noqa: E402


@pytest.fixture
def node_and_watch(request):
    domain = request.param
    node = memory_probe.start_node(None, domain)
    watch = memory_probe.HeapWatch(domain)
    yield node, watch, domain
    node.terminate()
    node.wait(timeout=30)


@pytest.mark.parametrize("node_and_watch", [67], indirect=True)
def test_repeated_floods_leave_the_heap_where_it_was(node_and_watch):
    # Each flood (4 publishers at full speed for 3 s) makes thousands of accepted parameter
    # changes, each one a /parameter_events and a /rosout sample. RustDDS kept up to 8192
    # samples in those writers (keep-last 1, nobody reading) and so grew ~3 MiB a flood until
    # then: heap 9.1 MiB idle, 16.9 after 3 floods (vendor/README.md, RustDDS patch 5).
    node, watch, domain = node_and_watch
    figures = memory_probe.flood_figures(node, domain, 3, watch, log=print)
    (_, rss_idle, heap_idle), (_, rss_end, heap_end) = figures[0], figures[-1]
    assert node.poll() is None, "the node died under the floods"
    assert heap_end - heap_idle < 2.0, figures
    assert rss_end - rss_idle < 6.0, figures


@pytest.mark.parametrize("node_and_watch", [68], indirect=True)
def test_participants_that_come_and_go_leave_under_2_kib_each(node_and_watch):
    # A subscriber participant joining and leaving about every 0.3 s. From the first minute
    # on (discovery samples are kept 60 s: a plateau), the heap may grow by what truly stays per
    # departed participant. RustDDS kept every endpoint's discovery samples (up to 4096 per
    # SEDP topic), its topic data, instance record, key hash and read pointer: 6.4 KiB per
    # participant (heaptrack); patched, 0.6 (vendor/README.md, RustDDS patches 6-9).
    node, watch, domain = node_and_watch
    result = memory_probe.churn_figures(node, domain, 0.3, 150.0, watch, report_s=20.0,
                                        settle_s=70.0, log=print)
    assert node.poll() is None, "the node died under the churn"
    churn = result["churn"]
    assert churn["joined"] >= 100 and churn["saw_data"] >= churn["joined"] - 5, churn
    assert result["kib_per_participant"] is not None, result
    assert result["kib_per_participant"] < 2.0, result


@dataclass
class Gid(IdlStruct, typename="rmw_dds_common::msg::dds_::Gid_"):
    data: types.array[types.uint8, 16]  # Jazzy: char[16]


@dataclass
class NodeEntitiesInfo(IdlStruct, typename="rmw_dds_common::msg::dds_::NodeEntitiesInfo_"):
    node_namespace: str
    node_name: str
    reader_gid_seq: types.sequence[Gid]
    writer_gid_seq: types.sequence[Gid]


@dataclass
class ParticipantEntitiesInfo(
    IdlStruct, typename="rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_"
):
    gid: Gid
    node_entities_info_seq: types.sequence[NodeEntitiesInfo]


GRAPH_QOS = Qos(Policy.Reliability.Reliable(max_blocking_time=1_000_000_000),
                Policy.Durability.TransientLocal, Policy.History.KeepLast(16),
                Policy.DataRepresentation(use_cdrv0_representation=True))


def node_writer_gids(reader):
    """The writer GIDs of /gearbox_sim in the newest ros_discovery_info sample, or None."""
    found = None
    for sample in reader.take(N=100):
        for node in getattr(sample, "node_entities_info_seq", ()):
            if node.node_name == "gearbox_sim":
                found = {bytes(g.data) for g in node.writer_gid_seq}
    return found


def test_renewed_publishers_leave_the_node_s_graph_entry():
    # A reliable subscriber that stops reading makes the node renew its publisher every full
    # window (10 s of ground_truth). Upstream, every renewed writer stayed in ros2-client's
    # writer list, announced in each ros_discovery_info: a graph of publishers that no longer
    # exist, and memory (vendor/README.md, ros2-client patch 3; unpatched: 15 writers, then
    # 18 after 35 s). What RustDDS kept of them (patch 10) a late joiner does not see (Cyclone
    # DDS drops disposes of instances it never saw): heaptrack measured that one.
    domain = 69
    node = memory_probe.start_node(None, domain)
    stalled = None
    try:
        dp = DomainParticipant(domain)
        graph = DataReader(dp, Topic(dp, "ros_discovery_info", ParticipantEntitiesInfo),
                           qos=GRAPH_QOS)
        start = wait_until(lambda: node_writer_gids(graph), 20.0, poll_s=0.2)
        assert start, "no ros_discovery_info entry of the node"
        stalled = soak.role_process("stalled", domain)
        time.sleep(35.0)  # ground_truth's window (1000 samples) fills every ~10 s
        end = start
        for _ in range(10):
            end = node_writer_gids(graph) or end
            time.sleep(0.2)
        # Renewals happened (writers replaced) and the node lists as many as before.
        assert end != start, "no publisher was renewed"
        assert len(end) == len(start), (len(start), len(end))
    finally:
        if stalled is not None:
            stalled.kill()
            stalled.wait()
        node.terminate()
        node.wait(timeout=30)
