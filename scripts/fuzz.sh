#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, clang-14 with ASan and UBSan) and runs each for a given time, at
# most JOBS at once under nice -n 19, then prints executions, coverage (cov: edges, ft: features) and the
# corpus size per target (docs/development.md "Fuzzing"): corpus is libFuzzer's (seeds included), new the
# inputs it saved to DIR/corpus/TARGET (this run's and earlier runs').
#
#   scripts/fuzz.sh [--time SECONDS] [--jobs N] [--rss-mb MB] [--timeout SECONDS] [--out DIR] [--no-build]
#                   [TARGET...]
#
# TARGET: g2o, toro, isam, format, engines (default: all). --time 120, --jobs 2, --rss-mb 2048, --out
# out/fuzz, --timeout 10: the wall seconds an input may take before it counts as a hang (raise it on a
# loaded machine, where nice 19 can starve a target for longer than that). Seeds are generated into
# DIR/seeds with `loopbench generate small` (and convert); each target's corpus grows in DIR/corpus/TARGET,
# its crashes, hangs and leaks go to DIR/artifacts/TARGET/, its log to DIR/logs/TARGET.log. tests/corpus/
# (the regression corpus) is read as extra seeds. BUILD_DIR (default build-fuzz) is the clang build;
# LOOPBENCH a loopbench program for the seeds (default the one built there). Exit status: 0 when no
# target found anything, 1 otherwise, 2 on bad usage.
set -euo pipefail
cd "$(dirname "$0")/.."

usage() { sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'; }
seconds=120 jobs=2 rss=2048 timeout=10 out=out/fuzz build=yes targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --time) seconds=${2:?--time needs seconds}; shift ;;
    --jobs) jobs=${2:?--jobs needs a number}; shift ;;
    --rss-mb) rss=${2:?--rss-mb needs megabytes}; shift ;;
    --timeout) timeout=${2:?--timeout needs seconds}; shift ;;
    --out) out=${2:?--out needs a directory}; shift ;;
    --no-build) build=no ;;
    -h|--help) usage; exit 0 ;;
    g2o|toro|isam|format|engines) targets+=("$1") ;;
    *) echo "fuzz.sh: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
  shift
done
[ ${#targets[@]} -gt 0 ] || targets=(g2o toro isam format engines)
build_dir=${BUILD_DIR:-build-fuzz}
loopbench=${LOOPBENCH:-$build_dir/apps/loopbench/loopbench}

if [ "$build" = yes ]; then
  [ -f "$build_dir/CMakeCache.txt" ] || cmake -S . -B "$build_dir" -DCMAKE_CXX_COMPILER=clang++-14 \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DLOOPBENCH_FUZZ=ON -DLOOPBENCH_SANITIZE=ON -DBUILD_TESTING=OFF \
    -DLOOPBENCH_BUILD_BENCHMARKS=OFF >/dev/null
  build_targets=("${targets[@]/#/fuzz_}")
  [ -n "${LOOPBENCH:-}" ] || build_targets+=(loopbench)
  cmake --build "$build_dir" -j "${JOBS:-2}" --target "${build_targets[@]}" >/dev/null
fi

# Seeds: small worlds (pose graphs and landmark problems) in each format; the engines get the smallest.
seeds=$out/seeds
if [ ! -d "$seeds/g2o" ]; then
  mkdir -p "$seeds"/{g2o,toro,isam,format,engines}
  for spec in "8 0 1" "12 0 2" "16 0 3" "30 0 4" "60 0 5" "8 4 6" "12 6 7" "20 10 8"; do
    read -r poses landmarks seed <<<"$spec"
    name=p${poses}_l${landmarks}_s$seed
    world=$seeds/tmp/$name
    "$loopbench" generate small --poses "$poses" --landmarks "$landmarks" --seed "$seed" --out "$world" >/dev/null
    cp "$world/world.g2o" "$seeds/g2o/$name.g2o"
    cp "$world/world.g2o" "$seeds/format/$name.g2o"
    [ "$poses" -gt 20 ] || cp "$world/world.g2o" "$seeds/engines/$name.g2o"
    "$loopbench" convert --quiet --to isam "$world/world.g2o" "$seeds/isam/$name.isam"
    cp "$seeds/isam/$name.isam" "$seeds/format/$name.isam"
    if [ "$landmarks" -eq 0 ]; then
      "$loopbench" convert --quiet --to toro "$world/world.g2o" "$seeds/toro/$name.graph"
      cp "$seeds/toro/$name.graph" "$seeds/format/$name.graph"
    fi
  done
  rm -rf "$seeds/tmp"
fi

run_target() {
  local t=$1
  mkdir -p "$out/corpus/$t" "$out/artifacts/$t" "$out/logs"
  local extra=()
  for d in tests/corpus/*/; do [ -d "$d" ] && extra+=("$d"); done
  nice -n 19 "$build_dir/fuzz/fuzz_$t" -max_total_time="$seconds" -rss_limit_mb="$rss" -timeout="$timeout" \
    -print_final_stats=1 -artifact_prefix="$out/artifacts/$t/" "$out/corpus/$t" "$seeds/$t" "${extra[@]}" \
    >"$out/logs/$t.log" 2>&1 || true
}

mkdir -p "$out/logs"
touch "$out/logs/.start"  # artifacts newer than this are this run's findings
running=0
for t in "${targets[@]}"; do
  run_target "$t" &
  running=$((running + 1))
  if [ "$running" -ge "$jobs" ]; then wait -n; running=$((running - 1)); fi
done
wait

status=0
printf '%-8s %12s %7s %7s %7s %7s  %s\n' target execs cov ft corpus new result
for t in "${targets[@]}"; do
  log=$out/logs/$t.log
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  last=$(grep -E '^#[0-9]+.*cov: ' "$log" | tail -1 || true)  # none when a target fails at its first input
  cov=$(sed -n 's/.*cov: \([0-9]*\).*/\1/p' <<<"$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")
  corpus=$(sed -n 's/.* corp: \([0-9]*\).*/\1/p' <<<"$last")
  saved=$(find "$out/corpus/$t" -type f | wc -l)
  # A slow-unit-* artifact is libFuzzer's note of an input over 10 s that still finished (wall time, so a
  # loaded machine makes them): listed, not a finding. Crashes, leaks, timeouts and reports are findings.
  found=$(find "$out/artifacts/$t" -type f -newer "$out/logs/.start" ! -name 'slow-unit-*' | wc -l)
  slow=$(find "$out/artifacts/$t" -type f -newer "$out/logs/.start" -name 'slow-unit-*' | wc -l)
  result=clean
  [ "$slow" -eq 0 ] || result="clean ($slow slow unit(s) in $out/artifacts/$t/: replay them alone)"
  if [ "$found" -gt 0 ] || grep -qE '^==[0-9]+==ERROR|runtime error:|^SUMMARY: libFuzzer' "$log"; then
    result="FOUND $found artifact(s): $out/artifacts/$t/ (log $log)"
    status=1
  fi
  printf '%-8s %12s %7s %7s %7s %7s  %s\n' "$t" "${execs:-?}" "${cov:-?}" "${ft:-?}" "${corpus:-?}" "$saved" \
    "$result"
done
exit $status
