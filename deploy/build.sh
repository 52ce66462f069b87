#!/usr/bin/env bash
# Configures and builds Speleo into ./build (or $SPELEO_BUILD_DIR). Installs missing packages first.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${SPELEO_BUILD_DIR:-$root/build}
"$root/deploy/install-deps.sh"
jobs=${SPELEO_JOBS:-$(nproc)}
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release ${SPELEO_CMAKE_ARGS:-} >/dev/null
if (($#)); then
  cmake --build "$build" -j "$jobs" --target "$@"
else
  cmake --build "$build" -j "$jobs"
fi
