#!/usr/bin/env bash
# The main job. Installs what is missing, builds, then runs on a world the project generates itself:
# a seeded procedural cave is rendered by the simulated depth camera, the frame becomes a K = 100 GMM,
# and the GMM is encoded for the link. (Later issues grow this into the multi-robot mission.)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${SPELEO_BUILD_DIR:-$root/build}
out=${SPELEO_OUTPUT:-$root/out}
world=${SPELEO_WORLD:-procedural:seed=7}
"$root/deploy/build.sh" speleo-sim speleo-gmm
mkdir -p "$out"
sim="$build/tools/speleo-sim"
gmm="$build/tools/speleo-gmm"

echo "== world: $world"
"$sim" info --world "$world" --json >"$out/world.json"
"$sim" map --world "$world" --output "$out/cave_top.png"
echo "== depth frame: 320x240 from 2 m into the cave, looking down the tunnel"
"$sim" render --world "$world" --pose 2,0,0,0,0,0 --size 320x240 --noise on \
  --depth-scale 5000 --output "$out/frame_depth.png"
echo "== GMM of the frame"
"$gmm" fit "$out/frame_depth.png" --camera 262.5,262.5,159.75,119.75 --depth-scale 5000 --components 100 \
  --output "$out/frame_map.json" --report "$out/frame_report.json"
"$gmm" encode "$out/frame_map.json" --output "$out/frame_map.sgmm"
"$gmm" sample "$out/frame_map.json" --count 20000 --output "$out/frame_resampled.ply"
echo "== outputs in $out: world.json, cave_top.png, frame_depth.png, frame_map.json, frame_report.json," \
  "frame_map.sgmm, frame_resampled.ply"

# Two robot agents over DDS (issue 4): the launcher flies both through the same procedural cave, each maps
# with GMM keyframes, receives the other's, and leaves stats and its final local grid.
"$root/deploy/build.sh" speleo-robot speleo-mission
echo "== mission: two robots in the procedural cave (deploy/missions/two-robot-cave.yaml)"
# A fresh mission each run: the mothership replays its journal and each robot its outbox from the output
# folder (that is how they survive a restart), so an old run's folder would be continued, not replaced.
rm -rf "$out/mission"
"$build/deploy/mission/speleo-mission" run "$root/deploy/missions/two-robot-cave.yaml" --output "$out/mission" \
  --duration 60
echo "== mission outputs in $out/mission: mission.json, robots/<id>/{stats.json,grid.bin,grid_occupied.ply," \
  "map.json,robot.yaml,robot.log}"

# The dashboard (issue 5): the mothership's export, served with the page built from mothership/dashboard.
if [[ -f $out/mission/mothership/summary.json ]]; then
  "$root/deploy/build.sh" speleo-mothership speleo_dashboard >/dev/null
  echo "== export folder: $out/mission/mothership (map.json, map.sgmm, map.ply, map.bt, robots.csv," \
    "trajectories.csv, summary.json)"
  echo "== dashboard: $build/mothership/speleo-mothership --serve 8080 --export $out/mission" \
    "  then open http://127.0.0.1:8080/"
fi
