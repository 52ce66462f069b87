#!/usr/bin/env bash
# run-fuzzers.sh [--time SECONDS] [--build DIR] [--no-build] [--output FILE] [TARGET...]
#
# Configures a clang build with SPELEO_FUZZ=ON (libFuzzer, AddressSanitizer, UndefinedBehaviorSanitizer;
# default DIR: build-fuzz), builds the fuzz targets of tests/fuzz/ (all, or the TARGETs named: compact_codec
# paper_codec png_depth map_json cloud_pcd cloud_ply procedural_spec sdf_world mission_options journal) and
# runs each for SECONDS (default 600) on a working corpus seeded from tests/fuzz/corpus/<target>/.
# Crashes land in DIR/fuzz-artifacts/<target>/ (crash-*, leak-*, timeout-*, oom-*); each target's log is
# DIR/fuzz-logs/<target>.log. Prints one line per target and writes a JSON summary (default
# DIR/fuzz-summary.json). Meant to run outside CI; ctest replays the corpus with the default GCC build.
set -euo pipefail

root=$(cd "$(dirname "$0")/../.." && pwd)
time_s=600
build="$root/build-fuzz"
do_build=1
output=""
targets=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --time) time_s=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --no-build) do_build=0; shift ;;
    --output) output=$2; shift 2 ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    -*) echo "$0: unknown option $1" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
all=(compact_codec paper_codec png_depth map_json cloud_pcd cloud_ply procedural_spec sdf_world mission_options
     journal)
[[ ${#targets[@]} -gt 0 ]] || targets=("${all[@]}")
[[ -n $output ]] || output="$build/fuzz-summary.json"

if [[ $do_build -eq 1 ]]; then
  if [[ ! -f $build/CMakeCache.txt ]]; then
    CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DSPELEO_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo
  fi
  cmake --build "$build" -j"${SPELEO_FUZZ_JOBS:-2}" --target "${targets[@]/#/fuzz_}"
fi

# max_len per target: big enough for its seeds and some growth.
declare -A max_len=([compact_codec]=4096 [paper_codec]=8192 [png_depth]=4096 [map_json]=4096 [cloud_pcd]=4096
                    [cloud_ply]=4096 [procedural_spec]=512 [sdf_world]=8192 [mission_options]=8192
                    [journal]=8192)
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
mkdir -p "$build/fuzz-logs"
summary="["
sep=""
for t in "${targets[@]}"; do
  exe="$build/tests/fuzz/fuzz_$t"
  [[ -x $exe ]] || { echo "$0: $exe not built" >&2; exit 1; }
  work="$build/fuzz-work/$t"
  art="$build/fuzz-artifacts/$t"
  mkdir -p "$work" "$art"
  cp -n "$root/tests/fuzz/corpus/$t/"* "$work/" 2>/dev/null || true
  log="$build/fuzz-logs/$t.log"
  start=$(date +%s)
  set +e
  "$exe" "$work" -max_total_time="$time_s" -max_len="${max_len[$t]:-4096}" -timeout=10 -rss_limit_mb=2048 \
    -artifact_prefix="$art/" -print_final_stats=1 >"$log" 2>&1
  rc=$?
  set -e
  took=$(( $(date +%s) - start ))
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*')
  crashes=$(find "$art" -type f \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' \) | wc -l)
  corpus=$(find "$work" -type f | wc -l)
  printf '%-16s %5ss  %10s execs  cov %6s  corpus %5s  crashes %s  (exit %s)\n' "$t" "$took" "${execs:-?}" \
    "${cov:-?}" "$corpus" "$crashes" "$rc"
  summary+="$sep{\"target\":\"$t\",\"seconds\":$took,\"execs\":${execs:-0},\"coverage\":${cov:-0},"
  summary+="\"corpus_files\":$corpus,\"crash_files\":$crashes,\"exit\":$rc}"
  sep=","
done
summary+="]"
printf '%s\n' "$summary" >"$output"
echo "$output"
