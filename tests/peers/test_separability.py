"""scripts/separability.py on a tiny multi-fault dataset written by `gearbox_sim dataset`.

Checks the script's contract, not a score: it runs on a dataset directory as an ML user has
it, prints one confusion-matrix row and one precision/recall line per class, writes the JSON
and SVG it is asked for, and its split is grouped by run (no run has windows in both sets),
so the numbers are about runs it has not seen, and every window is predicted once. A dataset it cannot use (one class) is
refused with a message and exit code 1. The score on the shipped multi-fault spec is in
docs/separability.md.
"""

import json
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from conftest import generate_dataset

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "scripts" / "separability.py"
CLASSES = ["chip", "healthy", "spall"]
# Driver 2000 rpm, driven 25 teeth: 40 Hz; 4 revolutions = 0.1 s, 4 windows a run.
SPEC = """
name: separability_peer
seed: 5
duration_s: 0.42
raw_windows: false
parameters:
  features.window_revolutions: 4
  simulation.settling_time_s: 0.05
groups:
  - label: healthy
    repeats: 4
    random:
      load_torque_nm: {uniform: [40.0, 80.0]}
  - label: spall
    repeats: 4
    random:
      load_torque_nm: {uniform: [40.0, 80.0]}
      spall.depth_m: {uniform: [0.0002, 0.0004]}
      spall.width_m: {uniform: [0.008, 0.016]}
  - label: chip
    repeats: 4
    random:
      load_torque_nm: {uniform: [40.0, 80.0]}
      chip.length_m: {uniform: [0.001, 0.0015]}
"""


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    out = generate_dataset(tmp_path_factory.mktemp("separability"), SPEC)
    return out


def run_script(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)],
                          capture_output=True, text=True)


def test_the_script_reports_every_class_on_held_out_runs(dataset, tmp_path):
    out_json, out_svg = tmp_path / "result.json", tmp_path / "matrix.svg"
    result = run_script(dataset, "--trees", "40", "--json", out_json, "--svg", out_svg)
    assert result.returncode == 0, result.stderr
    rows = [line.split() for line in result.stdout.splitlines()]
    numeric = [r for r in rows if r and all(t.replace(".", "", 1).isdigit() for t in r[1:])]
    # One matrix row (3 counts) and one precision/recall row (3 figures) per class.
    for c in CLASSES:
        assert sum(1 for r in numeric if r[0] == c and len(r) == 4) == 2, result.stdout
    got = json.loads(out_json.read_text())
    assert got["classes"] == CLASSES
    matrix = got["confusion_matrix"]
    assert len(matrix) == 3 and all(len(row) == 3 for row in matrix)
    # Every test window is counted once, in the row of its true class.
    assert [sum(row) for row in matrix] == [got["test_windows"][c] for c in CLASSES]
    assert all(got["test_windows"][c] > 0 for c in CLASSES), "every class is tested"
    for c in CLASSES:
        assert 0.0 <= got["precision"][c] <= 1.0 and 0.0 <= got["recall"][c] <= 1.0
    # Grouped by run, 4 folds: each forest trained on 3 of the 4 runs of each class, every
    # window of the driver's sensor predicted once.
    assert got["runs"] == 12 and got["train_runs_per_fold"] == [9, 9, 9, 9]
    assert len(got["fold_accuracy"]) == 4
    features = pq.read_table(dataset / "features").to_pydict()
    driver_rows = sum(1 for s in features["sensor"] if s == "driver")
    assert sum(got["test_windows"].values()) == driver_rows
    # Only indicators are features: no label, operating point or seed.
    for leak in ["label", "run_index", "load_torque_nm", "spall_depth_m", "fault_kinds",
                 "driver_speed_rpm", "noise_seed", "window_index", "mesh_frequency_hz"]:
        assert leak not in got["features"]
    assert "fm4" in got["features"] and "rms_mps2" in got["features"]
    svg = out_svg.read_text()
    assert svg.startswith("<svg") and all(f">{c}</text>" in svg for c in CLASSES)
    # Seeded: the same arguments give the same numbers.
    again = run_script(dataset, "--trees", "40")
    assert again.stdout == result.stdout


def test_a_dataset_it_cannot_use_is_refused_with_a_reason(dataset, tmp_path):
    missing = run_script(tmp_path / "nothing")
    assert missing.returncode == 1 and "no features table" in missing.stderr
    too_many_folds = run_script(dataset, "--test-folds", "5")
    assert too_many_folds.returncode == 1
    assert "fewer runs than --test-folds 5" in too_many_folds.stderr
