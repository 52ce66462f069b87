#!/usr/bin/env bash
# The dashboard end to end: a short real mission (speleo-mission starts speleo-mothership and two
# speleo-robot processes, DDS domain 70) leaves the mothership's export in a scratch folder;
# speleo-mothership --serve serves it with the built page; mothership/dashboard/test/e2e.mjs drives headless
# Chromium against it, checking the page against the export's own files. Exit 0 pass, 1 fail, 77 skip (with the reason).
# Usage: browser_test.sh BUILD_DIR SOURCE_DIR
set -uo pipefail
build=$1
src=$2
here="$src/tests/mothership/dashboard"
dist="$build/mothership/dashboard/dist"
modules="$build/mothership/dashboard/node_modules"
chromium=${SPELEO_CHROMIUM:-/usr/bin/chromium}
mission_bin="$build/deploy/mission/speleo-mission"
mothership_bin="$build/mothership/speleo-mothership"
artifacts="$build/tests/artifacts"

skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*"; exit 1; }

node=$(command -v node) || skip "node is not installed (deploy/install-deps.sh installs it)"
[[ -x $chromium ]] || skip "no Chromium at $chromium (deploy/install-deps.sh installs Debian's chromium)"
[[ -f $dist/index.html && -d $modules/playwright-core ]] ||
  skip "the dashboard is not built ($dist; build the speleo_dashboard target, which needs node and npm)"
[[ -x $mission_bin && -x $mothership_bin ]] || fail "speleo-mission or speleo-mothership is not built"

work=$(mktemp -d "${TMPDIR:-/tmp}/speleo-dashboard-test.XXXXXX")
server_pid=
cleanup() {
  [[ -n $server_pid ]] && kill "$server_pid" 2>/dev/null && wait "$server_pid" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT

echo "== mission (speleo-mission: the mothership, then two speleo-robot processes): $here/dashboard-mission.yaml"
if ! timeout 150 "$mission_bin" run "$here/dashboard-mission.yaml" --output "$work/mission" >"$work/mission.log" 2>&1; then
  tail -n 40 "$work/mission.log"
  fail "speleo-mission run failed (log above)"
fi
cat "$work/mission.log"
# The launcher ends with where the export is and how to serve it.
grep -q "^export folder: $work/mission/mothership\$" "$work/mission.log" ||
  fail "speleo-mission did not print the export folder"
grep -q -- "--serve 8080 --export $work/mission " "$work/mission.log" ||
  fail "speleo-mission did not print how to serve the dashboard"
[[ -f $work/mission/mothership/summary.json && -f $work/mission/mothership/map.ply ]] ||
  fail "the mission left no mothership export in $work/mission/mothership"
mkdir -p "$artifacts"
cp "$work/mission/mothership/summary.json" "$artifacts/dashboard-summary.json"

echo "== serving: speleo-mothership --serve 0 --export $work/mission"
"$mothership_bin" --serve 0 --export "$work/mission" --dashboard "$dist" >"$work/serve.log" 2>&1 &
server_pid=$!
url=
for _ in $(seq 1 100); do  # the server prints its address once listening (bounded: 10 s)
  url=$(grep -o 'http://127\.0\.0\.1:[0-9]*/' "$work/serve.log" | head -n 1)
  [[ -n $url ]] && break
  kill -0 "$server_pid" 2>/dev/null || { cat "$work/serve.log"; fail "the server exited"; }
  sleep 0.1
done
[[ -n $url ]] || { cat "$work/serve.log"; fail "the server printed no address within 10 s"; }

echo "== browser: $url"
"$node" "$src/mothership/dashboard/test/e2e.mjs" --url "${url}?export=/export/&poll=500" \
  --export-dir "$work/mission" --screenshot "$artifacts/dashboard.png" --modules "$modules" \
  --chromium "$chromium" --timeout-s 150
