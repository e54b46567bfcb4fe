#!/usr/bin/env bash
# Builds the Fast DDS peer: fastddsgen generates the types of ros_types.idl, cmake and g++
# compile peer.cpp against Debian's libfastrtps-dev. Output: target/fastdds-peer/fastdds_peer
# (rebuilt only when a source changed). Usage: tests/peers/fastdds/build.sh [OUT_DIR]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out="${1:-$here/../../../target/fastdds-peer}"
mkdir -p "$out"
out="$(cd "$out" && pwd)"
stamp="$out/sources.sha256"
sums="$(cd "$here" && sha256sum ros_types.idl peer.cpp CMakeLists.txt build.sh)"
if [ -x "$out/fastdds_peer" ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$sums" ]; then
    exit 0
fi
rm -rf "$out/generated" "$out/build"
mkdir -p "$out/generated"
fastddsgen -replace -d "$out/generated" "$here/ros_types.idl" >/dev/null
cmake -S "$here" -B "$out/build" -DGENERATED_DIR="$out/generated" >/dev/null
cmake --build "$out/build" -j 2 >/dev/null
cp "$out/build/fastdds_peer" "$out/fastdds_peer"
echo "$sums" >"$stamp"
