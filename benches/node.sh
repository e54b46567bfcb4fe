#!/usr/bin/env bash
# The node bench: builds the release binary and runs benches/node_bench.py inside a private
# loopback-only network namespace (DDS must never reach eth0). Needs root and the peer venv
# (tests/run_all.sh makes it). Prints the figures quoted in docs/figures.md ("The node").
set -euo pipefail
cd "$(dirname "$0")/.."
# The same build as CI's (tests/run_all.sh): building the binary alone selects other features
# of the shared dependencies and rebuilds them all.
cargo build --locked --release -p gearbox_sim -p gearbox_sim_ros --bins --examples
# The binary of this build (CARGO_TARGET_DIR respected) and the peer venv (PEER_PYTHON overrides).
export GEARBOX_NODE_BIN="${GEARBOX_NODE_BIN:-${CARGO_TARGET_DIR:-target}/release/gearbox_sim}"
exec tests/peers/netns.sh "${PEER_PYTHON:-target/peer-venv/bin/python}" benches/node_bench.py
