#!/usr/bin/env bash
# The main job. Installs what is missing, builds, then runs on data the project generates itself:
# for now, a GMM fitted to a synthetic depth frame of a rough tunnel (later: the multi-robot mission).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${SPELEO_BUILD_DIR:-$root/build}
out=${SPELEO_OUTPUT:-$root/out}
"$root/deploy/build.sh" speleo-gmm
mkdir -p "$out"
"$build/tools/speleo-gmm" demo --output "$out/demo_map.json" --report "$out/demo_report.json"
echo "main job: map in $out/demo_map.json, report in $out/demo_report.json"
