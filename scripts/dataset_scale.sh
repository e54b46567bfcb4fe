#!/usr/bin/env bash
# Measures how `gearbox_sim dataset` scales: runs per second and simulated seconds per wall
# second on 1 and 2 worker threads (and the speed-up), and the dataset size per simulated hour
# with and without raw windows. Prints one `key: value` line per figure.
#
#   scripts/dataset_scale.sh [RUNS] [DURATION_S]      (defaults: 16 runs of 2 s)
#
# The sweep uses the fast-integrator speeds of launch_configs/dataset_balanced.yaml. On a
# shared machine the figures move with the load: run it on an idle one.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-16}
duration=${2:-2.0}
cargo build --release --quiet --bin gearbox_sim
bin=target/release/gearbox_sim
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
spec() { # $1 = raw_windows
    cat <<SPEC
name: scale
seed: 1
duration_s: $duration
raw_windows: $1
parameters:
  features.window_revolutions: 8
groups:
  - label: sweep
    repeats: $((runs / 4))
    grid:
      driver_speed_rpm: [1000.0, 2000.0]
      crack_depth_m: [0.0, 0.0015]
    random:
      load_torque_nm: {uniform: [40.0, 80.0]}
SPEC
}
spec true > "$work/raw.yaml"
spec false > "$work/features_only.yaml"
figure() { sed -n "s/^$1: //p" "$2"; }
for jobs in 1 2; do
    "$bin" dataset --spec "$work/raw.yaml" --out "$work/out_$jobs" --jobs "$jobs" > "$work/summary_$jobs"
    echo "jobs_${jobs}_runs_per_s: $(figure runs_per_s "$work/summary_$jobs")"
    echo "jobs_${jobs}_simulated_s_per_wall_s: $(figure simulated_s_per_wall_s "$work/summary_$jobs")"
done
w1=$(figure wall_s "$work/summary_1")
w2=$(figure wall_s "$work/summary_2")
echo "speedup_2_vs_1: $(awk -v a="$w1" -v b="$w2" 'BEGIN { printf "%.2f", a / b }')"
echo "mib_per_simulated_hour_with_raw: $(figure mib_per_simulated_hour "$work/summary_2")"
"$bin" dataset --spec "$work/features_only.yaml" --out "$work/out_features" --jobs 2 > "$work/summary_features"
echo "mib_per_simulated_hour_features_only: $(figure mib_per_simulated_hour "$work/summary_features")"
cmp -s "$work/out_1/manifest.json" "$work/out_2/manifest.json" && echo "jobs_1_vs_2_manifest: identical"
