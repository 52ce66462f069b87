#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test (ctest). Extra arguments go to ctest
# (for example: -L unit/gmm, or -R Pose).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${SPELEO_BUILD_DIR:-$root/build}
"$root/deploy/build.sh"
cd "$build"
ctest --output-on-failure --timeout 600 -j "${SPELEO_JOBS:-$(nproc)}" "$@"
