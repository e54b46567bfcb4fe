"""What faults leave behind in the node's memory, one fault at a time (benches/memory_probe.py,
short versions; docs/node.md "Soak"). Judged on the heap in use the node reports
(`heap_in_use_bytes` on /diagnostics: live blocks, not the free pages glibc keeps), with RSS as
a loose second bound. Each test runs its own node (release build) on its own domain.
"""

import sys

import pytest

from conftest import REPO_ROOT

sys.path.insert(0, str(REPO_ROOT / "benches"))

import memory_probe  # noqa: E402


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
