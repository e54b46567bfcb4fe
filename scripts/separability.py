#!/usr/bin/env python3
"""Separability check of a gearbox_sim dataset: can a simple classifier tell the classes apart
from the condition indicators?

Reads the features table of a dataset directory (`DIR/features/*.parquet`, one row per window
and sensor, the labels on every row; docs/datasets.md), trains a scikit-learn random forest on
the feature columns only (no label, operating-point or seed column), and reports the
confusion matrix per class and each class's precision and recall on held-out runs.

The split is grouped by run: every window of a run is either in the training set or in the
test set, never in both (windows of one run share its fault draw, its sensor part and its
noise seed, so a window split would measure memory, not diagnosis). The runs of each class
are dealt into --test-folds folds (a stratified group split); each fold is tested by a forest
trained on the others and the matrices are summed, so every window is predicted once, by a
forest that never saw its run (one split alone, with a few runs per class in it, swings by
tens of percent). Everything is seeded: the same dataset and arguments give the same numbers.

    scripts/separability.py DATA_DIR [--json out.json] [--svg out.svg]

Dependencies (pinned): scripts/separability-requirements.txt. The result on the shipped
multi-fault spec is in docs/separability.md.
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

# The features table's indicator columns (docs/datasets.md, "Feature columns"), less those that
# describe the window or the operating point rather than the vibration: a classifier must not
# learn the class from the speed, the window length or the clipping counts.
NOT_FEATURES = {
    "window_start_s", "window_duration_s", "sample_count", "sample_rate_hz",
    "mesh_frequency_hz", "tracked_shaft_frequency_hz", "other_shaft_frequency_hz",
    "tsa_revolutions", "window_index", "saturated_samples_x", "saturated_samples_y",
    "saturated_samples_z",
}
FIRST_FEATURE = "rms_mps2"


class SeparabilityError(Exception):
    """A dataset this check cannot use (the message says what is wrong)."""


def feature_columns(columns):
    """The indicator columns, in table order: from `rms_mps2` on, less NOT_FEATURES."""
    if FIRST_FEATURE not in columns:
        raise SeparabilityError(f"no `{FIRST_FEATURE}` column: not a gearbox_sim features table")
    start = columns.index(FIRST_FEATURE)
    return [c for c in columns[start:] if c not in NOT_FEATURES]


def read_features(data_dir, sensor):
    """The features table of `data_dir` as numpy arrays: X, labels, run indices, names."""
    table_dir = Path(data_dir) / "features"
    files = sorted(p for p in table_dir.glob("*.parquet") if not p.name.startswith("."))
    if not files:
        raise SeparabilityError(f"{table_dir}: no features table (*.parquet)")
    table = pq.read_table(files[0])
    tables = [table] + [pq.read_table(p) for p in files[1:]]
    names = feature_columns(table.column_names)
    rows = {c: [] for c in names + ["label", "run_index", "sensor"]}
    for t in tables:
        for c in rows:
            rows[c].extend(t.column(c).to_pylist())
    keep = np.array([sensor is None or s == sensor for s in rows["sensor"]])
    if not keep.any():
        raise SeparabilityError(f"no window of sensor `{sensor}` in {table_dir}")
    x = np.column_stack([np.asarray(rows[c], dtype=float) for c in names])[keep]
    labels = np.asarray(rows["label"], dtype=object)[keep]
    runs = np.asarray(rows["run_index"], dtype=np.int64)[keep]
    # Indicators of a window without a full revolution can be NaN; a forest needs numbers.
    x = np.nan_to_num(x, nan=0.0, posinf=0.0, neginf=0.0)
    return x, labels, runs, names


def separability(x, labels, runs, names, test_folds=4, trees=300, seed=0):
    """Cross-validation by run: the runs of each class are split into `test_folds` folds; each
    fold is tested once by a forest trained on the other folds, and the confusion matrix sums
    the folds, so every window is predicted once, by a forest that never saw its run."""
    classes = sorted(set(labels))
    if len(classes) < 2:
        raise SeparabilityError(f"one class only ({classes}): nothing to separate")
    runs_per_class = {c: len(set(runs[labels == c])) for c in classes}
    too_few = {c: n for c, n in runs_per_class.items() if n < test_folds}
    if too_few:
        raise SeparabilityError(
            f"classes with fewer runs than --test-folds {test_folds}: {too_few} "
            "(every class needs runs in both the training and the test set)")
    # Imported here: a dataset that cannot be used is refused without loading scikit-learn.
    from sklearn.ensemble import RandomForestClassifier
    from sklearn.metrics import confusion_matrix, precision_recall_fscore_support
    from sklearn.model_selection import StratifiedGroupKFold

    splitter = StratifiedGroupKFold(n_splits=test_folds, shuffle=True, random_state=seed)
    matrix = np.zeros((len(classes), len(classes)), dtype=np.int64)
    true_all, predicted_all, fold_accuracy, importance = [], [], [], np.zeros(len(names))
    train_runs = []
    for fold, (train, test) in enumerate(splitter.split(x, labels, groups=runs)):
        if set(runs[train]) & set(runs[test]):
            raise AssertionError("a run in both sets")  # the splitter's contract
        forest = RandomForestClassifier(n_estimators=trees, random_state=seed + fold, n_jobs=1)
        forest.fit(x[train], labels[train])
        predicted = forest.predict(x[test])
        matrix += confusion_matrix(labels[test], predicted, labels=classes)
        true_all.extend(labels[test])
        predicted_all.extend(predicted)
        fold_accuracy.append(float(np.mean(predicted == labels[test])))
        importance += forest.feature_importances_ / test_folds
        train_runs.append(len(set(runs[train])))
    precision, recall, _, support = precision_recall_fscore_support(
        true_all, predicted_all, labels=classes, zero_division=0)
    ranked = sorted(zip(names, importance), key=lambda p: -p[1])
    return {
        "classes": classes,
        "confusion_matrix": matrix.tolist(),
        "precision": {c: float(p) for c, p in zip(classes, precision)},
        "recall": {c: float(r) for c, r in zip(classes, recall)},
        "test_windows": {c: int(s) for c, s in zip(classes, support)},
        "accuracy": float(np.trace(matrix) / matrix.sum()),
        "fold_accuracy": fold_accuracy,
        "runs": int(len(set(runs))),
        "train_runs_per_fold": train_runs,
        "features": names,
        "top_features": [{"feature": n, "importance": float(v)} for n, v in ranked[:10]],
        "settings": {"model": "RandomForestClassifier", "trees": trees, "seed": seed,
                     "split": f"StratifiedGroupKFold({test_folds}) by run_index, every fold"},
    }


def format_report(result):
    """The confusion matrix (rows: true class, columns: predicted) and per-class figures."""
    classes = result["classes"]
    width = max(8, *(len(c) for c in classes)) + 1
    folds = ", ".join(f"{a:.2f}" for a in result["fold_accuracy"])
    lines = [
        f"runs: {result['runs']}, {len(result['fold_accuracy'])} folds grouped by run "
        f"(each run tested once, by a forest trained on {min(result['train_runs_per_fold'])}-"
        f"{max(result['train_runs_per_fold'])} other runs)",
        "confusion matrix (rows: true class, columns: predicted; every window, out of fold)",
        " " * width + "".join(f"{c:>{width}}" for c in classes),
    ]
    for c, row in zip(classes, result["confusion_matrix"]):
        lines.append(f"{c:<{width}}" + "".join(f"{v:>{width}}" for v in row))
    lines.append("")
    lines.append(f"{'class':<{width}}{'precision':>10}{'recall':>10}{'windows':>10}")
    for c in classes:
        lines.append(f"{c:<{width}}{result['precision'][c]:>10.3f}{result['recall'][c]:>10.3f}"
                     f"{result['test_windows'][c]:>10}")
    lines.append(f"accuracy {result['accuracy']:.3f} (per fold: {folds})")
    lines.append("top features: " + ", ".join(
        f"{f['feature']} {f['importance']:.3f}" for f in result["top_features"][:5]))
    return "\n".join(lines)


def confusion_svg(result):
    """The confusion matrix as an SVG heat map, each row normalized by its true-class count."""
    classes = result["classes"]
    n, cell, left, top = len(classes), 64, 130, 110
    size_w, size_h = left + n * cell + 20, top + n * cell + 50
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{size_w}" height="{size_h}" '
           f'font-family="sans-serif" font-size="12">',
           f'<rect width="{size_w}" height="{size_h}" fill="white"/>',
           f'<text x="{left}" y="18" font-size="14">Confusion matrix on held-out runs '
           f'(accuracy {result["accuracy"]:.2f})</text>',
           f'<text x="{left}" y="{size_h - 12}">predicted class (columns); true class (rows); '
           f'share of the row</text>']
    for j, c in enumerate(classes):
        x = left + j * cell + cell / 2
        out.append(f'<text x="{x}" y="{top - 8}" text-anchor="start" '
                   f'transform="rotate(-40 {x} {top - 8})">{c}</text>')
    for i, (c, row) in enumerate(zip(classes, result["confusion_matrix"])):
        y = top + i * cell
        out.append(f'<text x="{left - 6}" y="{y + cell / 2 + 4}" text-anchor="end">{c}</text>')
        total = max(sum(row), 1)
        for j, v in enumerate(row):
            share = v / total
            shade = int(255 - 200 * share)
            ink = "white" if share > 0.6 else "black"
            out.append(f'<rect x="{left + j * cell}" y="{y}" width="{cell}" height="{cell}" '
                       f'fill="rgb({shade},{shade},255)" stroke="#888"/>')
            out.append(f'<text x="{left + j * cell + cell / 2}" y="{y + cell / 2 + 4}" '
                       f'text-anchor="middle" fill="{ink}">{v}</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("data_dir", help="dataset directory (gearbox_sim dataset --out DIR)")
    parser.add_argument("--json", type=Path, help="also write the result as JSON here")
    parser.add_argument("--svg", type=Path, help="also write the confusion matrix as SVG here")
    parser.add_argument("--sensor", default="driver",
                        help="windows of this sensor only, or `all` (default: driver)")
    parser.add_argument("--trees", type=int, default=300, help="trees in the forest (default: 300)")
    parser.add_argument("--test-folds", type=int, default=4,
                        help="folds of runs per class, each held out once (default: 4)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the split and the forest")
    args = parser.parse_args(argv)
    if args.trees < 1:
        parser.error(f"--trees {args.trees}: must be at least 1")
    if args.test_folds < 2:
        parser.error(f"--test-folds {args.test_folds}: must be at least 2")
    try:
        x, labels, runs, names = read_features(
            args.data_dir, None if args.sensor == "all" else args.sensor)
        result = separability(x, labels, runs, names, args.test_folds, args.trees, args.seed)
    except (SeparabilityError, OSError) as e:
        print(f"separability: {e}", file=sys.stderr)
        return 1
    result["data_dir"] = str(args.data_dir)
    result["sensor"] = args.sensor
    print(format_report(result))
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n")
    if args.svg:
        args.svg.write_text(confusion_svg(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
