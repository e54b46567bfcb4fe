#!/usr/bin/env bash
# The soak bench: builds the release binary and runs benches/soak.py inside a private
# loopback-only network namespace (DDS must never reach eth0). Needs root and the peer venv
# (tests/run_all.sh makes it). Flags go to soak.py (default: one hour):
#   bash benches/soak.sh --duration-s 1200 --json target/soak.json
# Prints the figures quoted in docs/node.md ("Soak").
set -euo pipefail
cd "$(dirname "$0")/.."
# The same build as CI's (tests/run_all.sh): building the binary alone selects other features
# of the shared dependencies and rebuilds them all.
cargo build --locked --release -p gearbox_sim -p gearbox_sim_ros --bins --examples
export GEARBOX_NODE_BIN="${GEARBOX_NODE_BIN:-${CARGO_TARGET_DIR:-target}/release/gearbox_sim}"
exec tests/peers/netns.sh "${PEER_PYTHON:-target/peer-venv/bin/python}" benches/soak.py "$@"
