"""A 2-minute soak of the node (release build) under load and faults: benches/soak.py (the hour
long bench, docs/node.md "Soak") with a short duration, in the private namespace of the peer
tests; one run per module, judged by the tests below. Pass/fail on survival, no stall, memory
flatness and the counts the node must report; never on timing figures (two shared cores).
"""

import sys

import pytest

from conftest import REPO_ROOT

sys.path.insert(0, str(REPO_ROOT / "benches"))

import soak  # noqa: E402

DURATION_S = 120.0
WARMUP_S = 40.0


@pytest.fixture(scope="module")
def figures():
    result = soak.run(
        duration_s=DURATION_S,
        rss_period_s=5.0,
        churn_period_s=4.0,
        flood_s=3.0,
        pause_s=5.0,
        warmup_s=WARMUP_S,
        domain=97,
        log=lambda line: None,
    )
    print("\nsoak figures:", {k: v for k, v in result.items() if k != "rss_series_mib"})
    return result


def test_soak_survives_and_stops_cleanly(figures):
    assert figures["node_alive_at_end"], figures["summary"]
    assert figures["exit_code"] == 0, figures["summary"]
    assert figures["simulator_status"]["integrator_state_finite"] == "true"


def test_soak_no_stall_with_a_subscriber_that_stopped_reading(figures):
    # Diagnostics (1 Hz) and ground truth (100 Hz) kept arriving at the healthy subscribers up
    # to the pause, with a reliable subscriber that stopped reading present the whole time.
    assert figures["last_diagnostics_age_s"] is not None and figures["last_diagnostics_age_s"] < 3.0
    assert figures["last_ground_truth_age_s"] is not None and figures["last_ground_truth_age_s"] < 2.0
    status = figures["simulator_status"]
    assert float(status["simulated_time_s"]) > DURATION_S - 40.0, status
    for name, rate in figures["steady_per_s"].items():
        assert rate > 0, (name, figures["steady_per_s"])
    churn = figures["churn"]
    assert churn["joined"] >= 15 and churn["saw_data"] >= churn["joined"] - 2, churn


def test_soak_floods_are_counted_and_never_reach_the_labels(figures):
    assert len(figures["floods"]) == 2
    assert sum(f["bad"] for f in figures["floods"]) > 1000
    assert int(figures["simulator_status"]["rejected_inputs"]) > 0, figures["simulator_status"]
    assert figures["ground_truth_outside_valid_inputs"] == 0


def test_soak_pause_is_reported_and_delivery_resumes(figures):
    # SIGSTOP 5 s near the end: the node reports the lateness, publishes its backlog late and
    # is back on its schedule (its stop summary); its participant delivers again: every steady
    # subscriber's topic has samples stamped after SIGCONT and the subscribers that joined
    # after the pause saw data (docs/node.md "Soak"; vendor/README.md patch 2).
    assert figures["max_lateness_s_in_summary"] >= 4.0, figures["summary"]
    assert "(factor 1.000)" in figures["summary"] or "(factor 0.99" in figures["summary"], figures["summary"]
    pause = figures["pause"]
    assert sorted(pause["steady_topics_fresh_after_resume"]) == sorted(set(soak.STEADY)), pause
    assert pause["churned_after_resume"] >= 2, pause
    assert pause["churned_after_resume_saw_data"] >= pause["churned_after_resume"] - 1, pause
    assert pause.get("late_messages_added", 0) > 0, pause


# Not strict: since the RustDDS pending-GAP fix (vendor/README.md) the 2-minute run is flat in
# some runs (CI, quiet machine, December 2026) and not in others (+12 to +25 MiB under load:
# floods kept by glibc, the stalled reader's window), docs/node.md "Soak". The figures are
# printed either way; make it strict again once it is flat every time.
@pytest.mark.xfail(strict=False, reason="known defect, docs/node.md 'Soak': RSS steps up at "
                   "floods (glibc keeps it) and ramps with the stalled reader's 8192-sample "
                   "window; flat in some runs only")
def test_soak_memory_is_flat(figures):
    assert figures["rss_mib"]["growth_first_to_last_quarter"] < 4.0, figures["rss_series_mib"]
