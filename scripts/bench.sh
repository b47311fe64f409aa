#!/usr/bin/env bash
# Runs the performance suite (build/bench/perf_suite) and, on request, gates it against the stored
# baseline of this machine (README "Performance tracking").
#
#   scripts/bench.sh run     [--quick|--full] [--out DIR]   run the suite -> DIR/perf_suite.json
#   scripts/bench.sh compare [--quick|--full] [--out DIR]   run, then scripts/bench_compare.py against the
#                                                           baseline (what .ci/run does with --quick)
#   scripts/bench.sh record                                 a full run stored as the baseline of this
#                                                           machine: results/bench/<machine>/perf_suite.json
#   scripts/bench.sh callgrind [--out DIR]                  instruction counts per benchmark (valgrind)
#
# --quick (default): 9 repetitions of at least 0.02 s each; --full: 9 repetitions of at least 0.3 s. Both
# run the same inputs, so either compares with the one baseline. BUILD_DIR (default build) names the build
# to use; it must be Release with benchmarks (scripts/build.sh configures one). The default output
# directory is out/bench/<mode>. Exit status: that of bench_compare.py for compare (0 pass, 1 regression,
# 2 bad input), else 0, or 2 on bad usage.
set -euo pipefail
cd "$(dirname "$0")/.."

usage() { sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'; }
command=${1:-}
[ $# -gt 0 ] && shift
mode=quick
out=""
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) mode=quick ;;
    --full) mode=full ;;
    --out) out=${2:?--out needs a directory}; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "bench.sh: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
  shift
done
case "$command" in
  run|compare|callgrind) ;;
  record) mode=full ;;
  -h|--help) usage; exit 0 ;;
  *) echo "bench.sh: expected run, compare, record or callgrind" >&2; usage >&2; exit 2 ;;
esac

build_dir=${BUILD_DIR:-build}
bin=$build_dir/bench/perf_suite
if [ ! -f "$build_dir/CMakeCache.txt" ]; then
  BUILD_DIR=$build_dir scripts/build.sh -DLOOPBENCH_BUILD_BENCHMARKS=ON
fi
cmake --build "$build_dir" --target perf_suite -j "${JOBS:-2}" >/dev/null
compare_py=(/usr/bin/python3 scripts/bench_compare.py)
label=$("${compare_py[@]}" --machine-label)
out=${out:-out/bench/$mode}
mkdir -p "$out"
json=$out/perf_suite.json

if [ "$mode" = quick ]; then min_time=0.02; else min_time=0.3; fi

if [ "$command" = callgrind ]; then
  # Instructions of one counted run per benchmark (the span of the suite's AllocationScope, see
  # bench/alloc_counter.h), independent of how many iterations the timed loop made. Same binary, same
  # count: a repeatable cost figure. Benchmarks without a counted run (the render) show 0.
  command -v valgrind >/dev/null || { echo "bench.sh: callgrind needs valgrind (apt-get install valgrind)" >&2; exit 2; }
  printf '%-40s %16s\n' benchmark instructions | tee "$out/callgrind.txt"
  "$bin" --benchmark_list_tests=true | while read -r name; do
    file=$out/callgrind.$(echo "$name" | tr '/:' '__').out
    valgrind --tool=callgrind --collect-atstart=no --callgrind-out-file="$file" "$bin" \
      --benchmark_filter="^${name}\$" --benchmark_min_time=0.000000001 >/dev/null 2>&1
    ir=$(awk '/^(summary|totals):/ {print $2; exit}' "$file")
    printf '%-40s %16s\n' "$name" "${ir:-0}" | tee -a "$out/callgrind.txt"
  done
  exit 0
fi

run_suite() {  # run_suite OUT.json [extra benchmark flags...]
  local file=$1
  shift
  "$bin" --benchmark_repetitions=9 --benchmark_enable_random_interleaving=true \
    --benchmark_min_time=$min_time --benchmark_out="$file" --benchmark_out_format=json \
    --benchmark_context=machine=$label,mode=$mode,min_time=$min_time "$@" >/dev/null 2>"$file.log" ||
    { cat "$file.log" >&2; echo "bench.sh: $bin failed" >&2; exit 2; }
}

start=$(date +%s)
run_suite "$json"
echo "bench.sh: $mode run in $(( $(date +%s) - start )) s -> $json (machine $label)" >&2

case "$command" in
  run) ;;
  record)
    grep -q '"build_type": "Release"' "$json" || { echo "bench.sh: record needs a Release build" >&2; exit 2; }
    grep -q '"test_slowdown": "OFF"' "$json" || { echo "bench.sh: refusing to record a slowed build" >&2; exit 2; }
    grep -q '"git_sha": ".*-dirty"' "$json" && echo "bench.sh: warning: recorded from a dirty tree" >&2
    mkdir -p "results/bench/$label"
    cp "$json" "results/bench/$label/perf_suite.json"
    echo "bench.sh: baseline results/bench/$label/perf_suite.json (commit it)" >&2
    ;;
  compare)
    baseline=results/bench/$label/perf_suite.json
    if [ ! -f "$baseline" ]; then
      # Another machine's baseline still gates the counters; bench_compare.py says why time does not count.
      baseline=$(ls results/bench/*/perf_suite.json 2>/dev/null | head -1 || true)
      [ -n "$baseline" ] || { echo "bench.sh: no baseline under results/bench/ (scripts/bench.sh record)" >&2; exit 2; }
      echo "bench.sh: no baseline for machine $label; using $baseline" >&2
    fi
    "${compare_py[@]}" "$baseline" "$json" --binary "$bin"
    ;;
esac
