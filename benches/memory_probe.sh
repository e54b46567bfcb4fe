#!/usr/bin/env bash
# Memory probes (benches/memory_probe.py): one fault at a time against an idle node, inside a
# private loopback-only network namespace (DDS must never reach eth0), release build as CI's.
#   bash benches/memory_probe.sh floods --count 8
#   bash benches/memory_probe.sh churn --period-s 1 --duration-s 300
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --locked --release -p gearbox_sim -p gearbox_sim_ros --bins --examples
export GEARBOX_NODE_BIN="${GEARBOX_NODE_BIN:-${CARGO_TARGET_DIR:-target}/release/gearbox_sim}"
exec tests/peers/netns.sh "${PEER_PYTHON:-target/peer-venv/bin/python}" benches/memory_probe.py "$@"
