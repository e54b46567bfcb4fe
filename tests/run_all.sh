#!/usr/bin/env bash
# The one command that sets up and runs every test on a fresh machine; .ci/run calls exactly
# this. It installs what it needs (pinned), builds, lints, runs the Rust tests and then the
# tests against independent peers (Cyclone DDS, ...) inside a private, loopback-only network
# namespace (DDS must never reach eth0). Needs root (apt-get, unshare -n).
set -euo pipefail
cd "$(dirname "$0")/.."
step() { printf '\n==> %s\n' "$*"; }

step "system packages (Debian, pinned)"
# rosidl, catkin_pkg and ament_xmllint validate our interface package (tests/peers); they are
# Debian's, so the peer venv is made from Debian's python3 with its system site packages.
# Chromium runs Foxglove Studio for tests/peers/test_foxglove_studio.py; it is not pinned:
# Debian's security updates replace its version every few weeks, and the old one leaves the
# archive.
# Fast DDS (the library of rmw_fastrtps), fastddsgen (Java, pulled in as its dependency),
# cmake and g++ build the C++ peer of tests/peers/test_fastdds.py (tests/peers/fastdds/).
# Cyclone DDS with its DDS Security plugins (libddsc0debian ships libdds_security_auth, _ac and
# _crypto; the PyPI wheel has none), its headers and idlc build the secured C peer of
# tests/peers/test_cyclone_security.py (tests/peers/cyclone_secure/).
# OpenSSL (libssl-dev, pkg-config to build the default `security` feature through openssl-sys;
# the openssl tool for scripts/keystore.sh) is not pinned either, for the same reason: it is a
# security-updated package whose old versions leave the archive.
debian_packages=(
    iproute2 util-linux python3-venv chromium libssl-dev pkg-config openssl
    python3-rosidl=3.3.1-1 rosidl-tools=3.3.1-1 python3-empy=3.3.4-2
    python3-catkin-pkg=0.5.2-5 python3-ament-xmllint=0.13.2-4
    libfastrtps-dev=2.9.1+ds-1+deb12u2 fastddsgen=2.3.0+dfsg-1 cmake=3.25.1-1 g++=4:12.2.0-3
    libddsc0debian=0.10.2-2 cyclonedds-dev=0.10.2-2 cyclonedds-tools=0.10.2-2
)
missing=()
for spec in "${debian_packages[@]}"; do
    name=${spec%%=*}
    want=${spec#*=}
    have=$(dpkg-query -W -f='${Version}' "$name" 2>/dev/null || true)
    if [ -z "$have" ] || { [ "$spec" != "$name" ] && [ "$have" != "$want" ]; }; then
        missing+=("$spec")
    fi
done
if [ "${#missing[@]}" -gt 0 ]; then
    echo "installing: ${missing[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --allow-downgrades "${missing[@]}"
fi

step "peer-test Python environment (pinned: tests/peers/requirements.txt)"
if [ ! -x target/peer-venv/bin/python ] || ! target/peer-venv/bin/python -c 'import rosidl_parser' 2>/dev/null; then
    rm -rf target/peer-venv
    mkdir -p target
    /usr/bin/python3 -m venv --system-site-packages target/peer-venv
fi
target/peer-venv/bin/pip install -q --disable-pip-version-check -r tests/peers/requirements.txt

step "peer-test JavaScript packages (pinned: tests/peers/js/package-lock.json)"
# Node.js and npm: the machine's own (its image ships Node.js 20 with npm); where there are
# none, Debian's. The packages go into target/peer-js with `npm ci` (exact versions and
# integrity hashes from the lock file, no install scripts); skipped when that lock file is
# already installed there.
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
    echo "installing Debian's Node.js and npm"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq nodejs=18.20.4+dfsg-1~deb12u2 npm=9.2.0~ds1-1
fi
echo "node $(node --version), npm $(npm --version)"
if [ ! -d target/peer-js/node_modules ] ||
    ! cmp -s tests/peers/js/package-lock.json target/peer-js/package-lock.json; then
    rm -rf target/peer-js
    mkdir -p target/peer-js
    cp tests/peers/js/package.json tests/peers/js/package-lock.json target/peer-js/
    (cd target/peer-js && npm ci --ignore-scripts --no-audit --no-fund)
fi

step "cargo fmt --check"
cargo fmt --check

step "cargo clippy --all-targets -- -D warnings"
cargo clippy --locked --all-targets -- -D warnings

step "layers: what each library crate links (ARCHITECTURE.md)"
# The numerical core and the paper study link no ROS, Parquet, plotting or CLI crate; the ROS
# crate no Parquet or plotting (ros2-client itself links clap). Cargo's dependency graph enforces it; this names a regression.
forbid() {
    local crate=$1; shift
    local found
    found=$(cargo tree --locked -p "$crate" -e normal --prefix none | awk '{print $1}' | sort -u |
        grep -xE "$(IFS='|'; echo "$*")" || true)
    if [ -n "$found" ]; then
        echo "$crate links $(echo "$found" | tr '\n' ' ')" >&2
        exit 1
    fi
}
forbid gearbox_sim_core ros2-client rustdds parquet arrow-array plotters clap
forbid gearbox_sim_study ros2-client rustdds parquet arrow-array clap
forbid gearbox_sim_ros parquet arrow-array plotters
forbid gearbox_sim_dataset plotters
echo "layers ok"

step "release build: every binary the peer tests run, in one invocation"
# One cargo invocation unifies the features of the binary and the examples, so nothing is
# compiled twice (the scenario bench's reference node and the secured peer are examples).
cargo build --locked --release -p gearbox_sim -p gearbox_sim_ros --bins --examples
# The Fast DDS peer (skipped when its sources did not change); test_fastdds.py builds it too.
tests/peers/fastdds/build.sh
# The secured Cyclone DDS peer (the same skip); test_cyclone_security.py builds it too.
tests/peers/cyclone_secure/build.sh

step "cargo test (niced) beside the peer tests (private network namespace)"
# The peer tests mostly wait on real time; the Rust tests (build and run) are CPU-bound. Run
# together, the Rust tests take the idle CPU at the lowest priority, so the real-time node and
# its peers are not starved. cargo test opens no DDS socket; its output is printed when the
# peer tests are done.
cargo_test_log=target/ci-cargo-test.log
nice -n 19 cargo test --locked >"$cargo_test_log" 2>&1 &
cargo_test_pid=$!
peer_status=0
tests/peers/netns.sh target/peer-venv/bin/python -m pytest tests/peers -q -p no:cacheprovider ||
    peer_status=$?
cargo_test_status=0
wait "$cargo_test_pid" || cargo_test_status=$?
step "cargo test output"
cat "$cargo_test_log"
if [ "$cargo_test_status" -ne 0 ] || [ "$peer_status" -ne 0 ]; then
    echo "cargo test exited $cargo_test_status, peer tests exited $peer_status" >&2
    exit 1
fi

step "network rule: no DDS multicast group on eth0"
if awk '/^[0-9]/{dev=$2} /^\t/{if (dev=="eth0") print $1}' /proc/net/igmp | grep -qi "FFEF$"; then
    echo "a 239.255.x.x group is joined on eth0: some DDS participant ran outside a namespace" >&2
    exit 1
fi
echo "all tests passed"
