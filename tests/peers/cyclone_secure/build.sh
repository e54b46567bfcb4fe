#!/usr/bin/env bash
# Builds the secured Cyclone DDS peer: idlc (cyclonedds-tools) generates the C types of
# ros_types.idl, cc compiles peer.c against Debian's libddsc (cyclonedds-dev), whose DDS
# Security plugins libddsc loads at run time. Output: target/cyclone-secure-peer/cyclone_secure_peer
# (rebuilt only when a source changed). Usage: tests/peers/cyclone_secure/build.sh [OUT_DIR]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out="${1:-$here/../../../target/cyclone-secure-peer}"
mkdir -p "$out"
out="$(cd "$out" && pwd)"
stamp="$out/sources.sha256"
sums="$(cd "$here" && sha256sum ros_types.idl peer.c build.sh)"
if [ -x "$out/cyclone_secure_peer" ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$sums" ]; then
    exit 0
fi
rm -rf "$out/generated"
mkdir -p "$out/generated"
# Final extensibility said explicitly (idlc's default today, and rmw_cyclonedds's types).
idlc -x final -o "$out/generated" "$here/ros_types.idl"
cc -std=c11 -D_POSIX_C_SOURCE=200809L -O2 -Wall -Wextra -Werror \
    -I"$out/generated" "$here/peer.c" "$out/generated/ros_types.c" \
    $(pkg-config --cflags --libs CycloneDDS) -o "$out/cyclone_secure_peer.tmp"
mv "$out/cyclone_secure_peer.tmp" "$out/cyclone_secure_peer"
echo "$sums" >"$stamp"
