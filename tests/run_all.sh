#!/usr/bin/env bash
# The one command that sets up and runs every test on a fresh machine; .ci/run calls exactly
# this. It installs what it needs (pinned), builds, lints, runs the Rust tests and then the
# tests against independent peers (Cyclone DDS, ...) inside a private, loopback-only network
# namespace (DDS must never reach eth0). Needs root (apt-get, unshare -n).
set -euo pipefail
cd "$(dirname "$0")/.."
step() { printf '\n==> %s\n' "$*"; }

step "system packages"
missing=()
command -v ip >/dev/null || missing+=(iproute2)
command -v unshare >/dev/null || missing+=(util-linux)
if [ "${#missing[@]}" -gt 0 ]; then
    apt-get update -qq && apt-get install -y -qq "${missing[@]}"
fi

step "peer-test Python environment (pinned: tests/peers/requirements.txt)"
if [ ! -x target/peer-venv/bin/python ]; then
    mkdir -p target
    python3 -m venv target/peer-venv
fi
target/peer-venv/bin/pip install -q --disable-pip-version-check -r tests/peers/requirements.txt

step "cargo fmt --check"
cargo fmt --check

step "cargo clippy --all-targets -- -D warnings"
cargo clippy --locked --all-targets -- -D warnings

step "cargo test"
cargo test --locked

step "peer tests (private network namespace)"
cargo build --locked --bins --examples
tests/peers/netns.sh target/peer-venv/bin/python -m pytest tests/peers -q -p no:cacheprovider

step "network rule: no DDS multicast group on eth0"
if awk '/^[0-9]/{dev=$2} /^\t/{if (dev=="eth0") print $1}' /proc/net/igmp | grep -qi "FFEF$"; then
    echo "a 239.255.x.x group is joined on eth0: some DDS participant ran outside a namespace" >&2
    exit 1
fi
echo "all tests passed"
