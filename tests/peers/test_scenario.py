"""The scenario bench (`gearbox_sim scenario run|score`) against scripted nodes under test with
known answers, over Cyclone DDS, in a private loopback-only namespace (see conftest.py), and
end to end with the reference diagnostic node on a shipped scenario.

Known answers (docs/scenarios.md, "Scores"): a node that raises WARN exactly t seconds after
the truth crosses the threshold is scored t within one message period (0.1 s); one that always
says OK gets only misses; one that always says ERROR gets the healthy stretch as a false alarm;
one that stops publishing midway is silent from its last message; a bad scenario file names
the key and exits 2. The bag is self-contained: `scenario score BAG` alone gives the same
scores, and rosbags reads every topic in it (the bench's and the watched ones).
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader

from conftest import REPO_ROOT, built, rust_env

CROSSING_S = 12.0
DURATION_S = 30.0
PERIOD_S = 0.1
SCRIPTED = Path(__file__).resolve().parent / "scripted_diagnostic_node.py"

SCENARIO = f"""
name: known_answers
description: healthy, then a sudden 1.5 mm crack at {CROSSING_S} s
duration_s: {DURATION_S}
realtime_factor: 2
params: {{imu_rate_hz: 500}}
timeline:
  crack_depth_m:
    - {{at_s: 0, value: 0}}
    - {{at_s: {CROSSING_S}, value: 0.0015, change: step}}
watch:
  - {{topic: /diagnostics, status: "scripted: crack"}}
  - {{topic: /alarm, type: bool, alarm_level: warn}}
criteria:
  stale_timeout_s: 2
  startup_grace_s: 8
  severities:
    - {{name: crack, depth_m: 0.001, level: warn, max_delay_s: 5}}
"""


@pytest.fixture(scope="module")
def binary():
    return built("gearbox_sim")


def run_bench(binary, tmp_path, domain_id, node_args, scenario=SCENARIO, extra=()):
    """`scenario run` with the scripted node under test started after `--`; returns
    (exit code, report JSON or None, stderr, bag directory)."""
    scenario_file = tmp_path / "scenario.yaml"
    scenario_file.write_text(scenario)
    bag = tmp_path / "bag"
    argv = [str(binary), "scenario", "run", str(scenario_file), "--bag", str(bag),
            "--format", "json", "--startup-s", "3", *extra, "--",
            sys.executable, str(SCRIPTED), *node_args]
    env = rust_env(domain_id, PYTHONPATH=str(SCRIPTED.parent))
    result = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=180)
    report = json.loads(result.stdout) if result.stdout.strip() else None
    return result.returncode, report, result.stderr, bag


def output(report, topic):
    return next(o for o in report["outputs"] if o["topic"] == topic)["score"]


def test_a_warn_t_seconds_after_the_crossing_is_scored_t(binary, tmp_path, domain_id):
    delay = 3.0
    code, report, err, bag = run_bench(
        binary, tmp_path, domain_id, ["--mode", "delayed", "--delay-s", str(delay), "--depth-m", "0.001"])
    assert report is not None, err
    for topic in ["/diagnostics", "/alarm"]:
        score = output(report, topic)
        severity = score["severities"][0]
        assert abs(severity["crossing_s"] - CROSSING_S) < 0.011, severity
        assert delay <= severity["first_alarm_delay_s"] <= delay + PERIOD_S, (topic, severity)
        assert severity["delay_s"] == severity["first_alarm_delay_s"]
        assert severity["first_error_delay_s"] is None
        assert severity["false_alarms"] == 0 and not severity["missed"]
        assert score["silent_periods"] == [], score
        assert score["failures"] == [], score
    assert code == 0, err
    assert report["pass"] is True
    # The bag holds the bench's topics and the watched ones, readable by rosbags; /clock comes
    # from the bench (realtime factor 2).
    with AnyReader([bag]) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        assert topics["/alarm"] == "std_msgs/msg/Bool"
        assert topics["/clock"] == "rosgraph_msgs/msg/Clock"
        assert topics["/ground_truth"] == "gearbox_sim/msg/GearboxState"
        assert topics["/vibration"] == "gearbox_sim/msg/VibrationBatch"
        alarms = [reader.deserialize(raw, c.msgtype).data
                  for c, _, raw in reader.messages([c for c in reader.connections if c.topic == "/alarm"])]
        assert alarms and not alarms[0] and alarms[-1]
        names = set()
        for c, _, raw in reader.messages([c for c in reader.connections if c.topic == "/diagnostics"]):
            names.update(s.name for s in reader.deserialize(raw, c.msgtype).status)
        # The node under test's statuses and the bench's own, each recorded once.
        assert {"scripted: crack", "gearbox_sim: gear mesh"} <= names
    # Self-contained: scoring the bag alone gives the same report.
    again = subprocess.run([str(binary), "scenario", "score", str(bag), "--format", "json"],
                           capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["outputs"] == report["outputs"]
    assert (bag / "score.json").exists() and (bag / "timeline.svg").exists()


def test_always_ok_gets_only_misses(binary, tmp_path, domain_id):
    code, report, err, _ = run_bench(binary, tmp_path, domain_id, ["--mode", "ok"])
    assert report is not None, err
    score = output(report, "/diagnostics")
    severity = score["severities"][0]
    assert severity["missed"] is True
    assert severity["false_alarms"] == 0 and severity["delay_s"] is None
    assert score["silent_periods"] == []
    assert len(score["failures"]) == 1 and "missed" in score["failures"][0]
    assert code == 1, err


def test_always_error_gets_the_healthy_stretch_as_a_false_alarm(binary, tmp_path, domain_id):
    code, report, err, _ = run_bench(binary, tmp_path, domain_id, ["--mode", "error"])
    assert report is not None, err
    score = output(report, "/diagnostics")
    severity = score["severities"][0]
    assert severity["false_alarms"] == 1, severity
    interval = severity["false_alarm_intervals"][0]
    assert abs(interval["start_s"] - score["first_message_s"]) < 1e-9
    assert abs(interval["end_s"] - CROSSING_S) < 0.011
    assert severity["missed"] is False and severity["delay_s"] <= PERIOD_S
    assert code == 1, err


def test_a_node_that_stops_is_silent_from_then_on(binary, tmp_path, domain_id):
    stop_s = 20.0
    code, report, err, _ = run_bench(binary, tmp_path, domain_id, ["--mode", "stop", "--stop-s", str(stop_s)])
    assert report is not None, err
    score = output(report, "/diagnostics")
    assert len(score["silent_periods"]) == 1, score
    silent = score["silent_periods"][0]
    assert stop_s - PERIOD_S - 0.05 <= silent["start_s"] <= stop_s + 0.05, silent
    assert abs(silent["start_s"] - score["last_message_s"]) < 1e-9
    assert abs(silent["end_s"] - report["simulated_s"]) < 1e-9
    assert code == 1, err


def test_a_bad_scenario_file_names_the_key_and_exits_2(binary, tmp_path, domain_id):
    bad = SCENARIO.replace("level: warn, max_delay_s: 5", "level: warn, max_delay_s: -5")
    code, report, err, bag = run_bench(binary, tmp_path, domain_id, ["--mode", "ok"], scenario=bad)
    assert code == 2, err
    assert "criteria.severities[0].max_delay_s" in err and "scenario.yaml" in err, err
    assert report is None and not bag.exists()


def test_the_reference_node_detects_the_shipped_sudden_crack(binary, tmp_path, domain_id):
    node = built("examples/diagnostic_node")
    scenario = REPO_ROOT / "launch_configs" / "scenarios" / "sudden_crack_1p5mm.yaml"
    bag = tmp_path / "bag"
    argv = [str(binary), "scenario", "run", str(scenario), "--bag", str(bag), "--format", "json",
            "--startup-s", "2", "--", str(node)]
    result = subprocess.run(argv, env=rust_env(domain_id), capture_output=True, text=True, timeout=240)
    assert result.stdout.strip(), result.stderr
    report = json.loads(result.stdout)
    score = output(report, "/diagnostics")
    assert score["messages"] > 10, score
    assert score["failures"] == [], (score, result.stderr[-3000:])
    assert result.returncode == 0, result.stderr[-3000:]
