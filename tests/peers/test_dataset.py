"""Datasets written by `gearbox_sim dataset` read as is by pyarrow, as an ML user would.

Checks: each table directory reads as one table (pyarrow.parquet.read_table on the
directory, hidden temporary files skipped), with the documented columns; row counts follow
from the spec (windows per run = floor(run samples / window samples), the window being
`features.window_revolutions` revolutions of the cracked gear); labels are the spec's values;
raw windows join the features on (run_index, sensor, window_index) and their RMS is the
features' rms_mps2 (the indicator recomputed from the raw samples: an independent oracle);
the manifest's counts and hashes match the files; a bag per run reads with rosbags.
"""

import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from conftest import generate_dataset
from test_bags import embedded_types

REPO = Path(__file__).resolve().parents[2]
# Driver 2000 rpm, driven 25 teeth: 2400 rpm = 40 Hz; 4 revolutions at 20 kHz = 2000 samples.
WINDOW_SAMPLES = 2000
DURATION_S = 0.45
SPEC = f"""
name: peer
seed: 21
duration_s: {DURATION_S}
bags: true
parameters:
  features.window_revolutions: 4
  simulation.settling_time_s: 0.05
groups:
  - label: healthy
    repeats: 2
    grid:
      crack_depth_m: [0.0]
    random:
      load_torque_nm: {{uniform: [40.0, 80.0]}}
  - label: severe
    grid:
      crack_depth_m: [0.002]
      crack_angle_deg: [50.0]
      sensor: [ideal]
"""


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    out = generate_dataset(tmp_path_factory.mktemp("dataset"), SPEC)
    # A stray temporary file, as a killed writer leaves one: readers must skip it.
    (out / "features" / ".run-00000009.parquet.123.tmp").write_bytes(b"partial")
    return out


def test_features_table_columns_rows_and_labels(dataset):
    table = pq.read_table(dataset / "features")
    names = table.column_names
    for column in ["run_index", "label", "crack_depth_m", "crack_angle_deg", "crack_gear",
                   "load_torque_nm", "driver_speed_rpm", "driver_sensor", "noise_seed",
                   "sensor", "window_index", "window_start_s", "rms_mps2", "kurtosis",
                   "crest_factor", "fm0", "fm4", "na4", "nb4", "m6a", "m8a",
                   "mesh_harmonic_1_mps2", "sideband_tracked_h1_lower1_mps2",
                   "sideband_other_h3_upper3_mps2", "tsa_revolutions",
                   "saturated_samples_x", "saturated_samples_y", "saturated_samples_z",
                   "driver_location", "driven_location", "driver_sensor_samples",
                   "driver_saturated_samples_y", "driven_saturated_samples_y"]:
        assert column in names, column
    windows_per_run = math.floor(DURATION_S * 20000 / WINDOW_SAMPLES)
    assert table.num_rows == 3 * windows_per_run
    rows = table.to_pylist()
    by_run = {}
    for row in rows:
        by_run.setdefault(row["run_index"], []).append(row)
    assert sorted(by_run) == [0, 1, 2]
    for run, run_rows in by_run.items():
        assert [r["window_index"] for r in run_rows] == list(range(windows_per_run))
        assert all(r["sample_count"] == WINDOW_SAMPLES for r in run_rows)
        assert all(r["sensor"] == "driver" for r in run_rows)
    for r in by_run[0] + by_run[1]:
        assert r["label"] == "healthy" and r["crack_depth_m"] == 0.0
        assert 40.0 <= r["load_torque_nm"] < 80.0
        assert r["driver_sensor"] == "adxl1002"
    for r in by_run[2]:
        assert r["label"] == "severe" and r["crack_depth_m"] == 0.002
        assert r["crack_angle_deg"] == 50.0 and r["driver_sensor"] == "ideal"
        # The ideal sensor has no range: it never clips.
        assert r["saturated_samples_y"] == 0 and r["driver_saturated_samples_y"] == 0
    for r in rows:
        assert r["driver_location"] == "driver_bearing" and r["driven_location"] == "none"
        # A window's clipped samples are part of its run's.
        assert r["saturated_samples_y"] <= r["driver_saturated_samples_y"]
        assert r["saturated_samples_y"] <= r["sample_count"]
    # The two healthy runs drew different loads.
    assert by_run[0][0]["load_torque_nm"] != by_run[1][0]["load_torque_nm"]


def test_labels_table_one_row_per_run(dataset):
    labels = pq.read_table(dataset / "labels").to_pylist()
    assert [r["run_index"] for r in labels] == [0, 1, 2]
    assert [r["label"] for r in labels] == ["healthy", "healthy", "severe"]
    assert all(r["duration_s"] == pytest.approx(DURATION_S) for r in labels)


def test_raw_windows_join_and_reproduce_the_rms(dataset):
    features = {(r["run_index"], r["sensor"], r["window_index"]): r
                for r in pq.read_table(dataset / "features").to_pylist()}
    raw = pq.read_table(dataset / "raw")
    assert raw.num_rows == len(features)
    for row in raw.to_pylist():
        key = (row["run_index"], row["sensor"], row["window_index"])
        f = features[key]
        y = np.asarray(row["accel_y_mps2"], dtype=np.float64)
        assert len(y) == f["sample_count"] == len(row["accel_x_mps2"])
        assert row["first_sample_time_s"] == pytest.approx(f["window_start_s"], abs=1e-9)
        # float32 storage: the RMS about the mean agrees to float32 precision.
        assert y.std() == pytest.approx(f["rms_mps2"], rel=1e-5)


def test_manifest_counts_and_hashes(dataset):
    manifest = json.loads((dataset / "manifest.json").read_text())
    assert manifest["format"] == "gearbox_sim-dataset-1"
    assert manifest["run_count"] == 3
    assert manifest["spec"] == SPEC
    assert manifest["spec_sha256"] == hashlib.sha256(SPEC.encode()).hexdigest()
    assert manifest["per_label"]["healthy"]["runs"] == 2
    assert manifest["per_label"]["severe"]["runs"] == 1
    assert manifest["feature_rows"] == pq.read_table(dataset / "features").num_rows
    seeds = [run["noise_seed"] for run in manifest["runs"]]
    assert len(set(seeds)) == 3
    for run in manifest["runs"]:
        for name, digest in run["files"].items():
            assert hashlib.sha256((dataset / name).read_bytes()).hexdigest() == digest, name


def test_labels_say_which_fault_where_and_how_severe(dataset):
    # docs/datasets.md, "Fault labels": the spec's crack, none for the healthy runs.
    labels = pq.read_table(dataset / "labels").to_pydict()
    for i, label in enumerate(labels["label"]):
        kinds, count = labels["fault_kinds"][i], labels["fault_count"][i]
        if label == "healthy":
            assert (kinds, count) == ("none", 0)
        else:
            assert (kinds, count) == ("crack", 1)
            assert labels["crack_depth_m"][i] == 0.002
        for kind in ["spall", "pitting", "chip", "missing_tooth"]:
            assert labels[f"{kind}_gear"][i] == "none" and labels[f"{kind}_tooth"][i] == -1
        assert labels["spall_depth_m"][i] == 0.0 and labels["pitting_count"][i] == 0


def test_bag_per_run_reads_with_rosbags(dataset):
    bag = dataset / "bags" / "run-00000002"
    mcap = bag / "run-00000002_0.mcap"
    typestore = get_typestore(Stores.ROS2_JAZZY)
    from mcap.reader import make_reader
    with open(mcap, "rb") as f:
        for schema in make_reader(f).get_summary().schemas.values():
            if schema.name.startswith("gearbox_sim/"):
                typestore.register(embedded_types(schema.name, schema.data.decode()))
    with AnyReader([bag], default_typestore=typestore) as reader:
        truth = [c for c in reader.connections if c.topic == "/gearbox/ground_truth"]
        for connection, _, raw in reader.messages(connections=truth):
            msg = reader.deserialize(raw, connection.msgtype)
            assert msg.crack_depth_m == 0.002
            assert msg.crack_angle_rad == pytest.approx(math.radians(50.0))
            assert [(f.kind, f.gear, f.tooth, f.depth_m) for f in msg.faults] == [
                ("crack", "driven", 0, 0.002)]
