#!/usr/bin/env bash
# Runs a command inside a fresh private network namespace that has only loopback, with
# multicast enabled on lo and routed there, so DDS discovery works and no DDS packet can
# reach eth0. Needs root (or CAP_SYS_ADMIN) for `unshare -n`.
#
#   tests/peers/netns.sh target/peer-venv/bin/python -m pytest tests/peers/test_ros_plumbing.py
set -euo pipefail
if [ "$#" -eq 0 ]; then
    echo "usage: $0 COMMAND [ARGS...]" >&2
    exit 2
fi
# Recorded so the harness can tell that it really runs in another namespace.
GEARBOX_HOST_NETNS_INO="$(stat -L -c %i /proc/self/ns/net)"
export GEARBOX_HOST_NETNS_INO
exec unshare -n bash -c '
    set -euo pipefail
    ip link set lo up
    ip link set lo multicast on
    ip route add 224.0.0.0/4 dev lo
    export GEARBOX_PRIVATE_NETNS=1
    exec "$@"
' netns-inner "$@"
