"""A 2-minute soak of the node (release build) under load and faults: benches/soak.py (the hour
long bench, docs/node.md "Soak") with a short duration, in the private namespace of the peer
tests; one run per module, judged by the tests below. Pass/fail on survival, no stall, memory
flatness and the counts the node must report; never on timing figures (two shared cores).
"""

import statistics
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
    print("\nsoak figures:", {k: v for k, v in result.items() if not k.endswith("_series_mib")})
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


def test_soak_memory_after_the_first_flood_grows_less_than_8_mib(figures):
    # A flood raises RSS (its transient heap; glibc keeps part of the pages). After the first
    # one, the second flood, the churn, the stalled reader (its windows are 10 s of messages,
    # vendor/README.md ros2-client patch 1) and the pause added 0 to 4.7 MiB in the 2-minute
    # runs of December 2026, with the node returning freed pages every second
    # (crates/ros/src/node/heap.rs); 9.7 to 15.8 MiB before those two changes. Not flat: the
    # hour-long bench still creeps (docs/node.md "Soak"); this bounds a regression.
    series = figures["rss_series_mib"]
    first_flood_s, second_flood_s = DURATION_S / 4, 5 * DURATION_S / 8
    settled = 3.0 + 20.0  # the flood's length and the settling time soak.py uses
    after_first = [v for t, v in series if first_flood_s + settled <= t < second_flood_s]
    at_the_end = [v for t, v in series if t >= second_flood_s + settled]
    assert len(after_first) >= 3 and len(at_the_end) >= 3, series
    growth = statistics.median(at_the_end) - statistics.median(after_first)
    assert growth < 8.0, (growth, series)
