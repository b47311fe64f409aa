#!/usr/bin/env bash
# Runs the performance suite (bench/perf_suite) and gates it (README "Performance tracking").
#
#   scripts/bench.sh run      [--quick|--full] [--out DIR]  run the suite -> DIR/perf_suite.json
#   scripts/bench.sh compare  [--quick|--full] [--out DIR]  the gate (.ci/run uses --quick): counters against
#                                                           the stored baseline, time against the base
#                                                           revision's perf_suite run interleaved with it
#   scripts/bench.sh record                                 a full run stored as the counters' baseline:
#                                                           results/bench/<machine>/perf_suite.json
#   scripts/bench.sh selftest [--out DIR] [--no-build]      the gate catches a planted slowdown and a changed
#                                                           counter, and passes on unchanged code
#   scripts/bench.sh callgrind [--out DIR]                  instruction counts per benchmark (valgrind)
#
# Base revision of compare: BENCH_BASE (a revision; "none" skips the time comparison), else the merge-base
# of HEAD with main (or origin/main), else, when that is HEAD itself (on main), HEAD's first parent. It is
# checked out in a git worktree under BENCH_BASE_DIR (default build-bench-base) and only its perf_suite is
# built there (ccache when installed). --quick (default): 5 interleaved invocations of each binary, 2
# repetitions of >= 0.02 s each; --full: 5 x 4 of >= 0.3 s; record: 9 repetitions of >= 0.3 s. BUILD_DIR
# (default build) is the head's build, Release with benchmarks. Exit status: that of bench_compare.py for
# compare (0 pass, 1 regression, 2 bad input), of the checks for selftest (0 pass, 1 fail), else 0; 2 on
# bad usage.
set -euo pipefail
cd "$(dirname "$0")/.."

usage() { sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//'; }
command=${1:-}
[ $# -gt 0 ] && shift
mode=quick
out=""
build=yes
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) mode=quick ;;
    --full) mode=full ;;
    --out) out=${2:?--out needs a directory}; shift ;;
    --no-build) build=no ;;
    -h|--help) usage; exit 0 ;;
    *) echo "bench.sh: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
  shift
done
case "$command" in
  run|compare|callgrind|selftest) ;;
  record) mode=full ;;
  -h|--help) usage; exit 0 ;;
  *) echo "bench.sh: expected run, compare, record, selftest or callgrind" >&2; usage >&2; exit 2 ;;
esac

build_dir=${BUILD_DIR:-build}
bin=$build_dir/bench/perf_suite
targets=(perf_suite)
[ "$command" = selftest ] && targets+=(perf_suite_slow)
if [ "$build" = yes ]; then
  [ -f "$build_dir/CMakeCache.txt" ] || cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release \
    -DLOOPBENCH_BUILD_BENCHMARKS=ON >/dev/null
  cmake --build "$build_dir" --target "${targets[@]}" -j "${JOBS:-2}" >/dev/null
fi
compare_py=(/usr/bin/python3 scripts/bench_compare.py)
label=$("${compare_py[@]}" --machine-label)
if [ "$command" = selftest ]; then out=${out:-out/bench/selftest}; else out=${out:-out/bench/$mode}; fi
mkdir -p "$out"
json=$out/perf_suite.json
if [ "$mode" = quick ]; then min_time=0.02 rounds=5 reps=2; else min_time=0.3 rounds=5 reps=4; fi
context=machine=$label,mode=$mode,min_time=$min_time

# The stored baseline of the counters: this machine's, else the first one present (counters do not depend
# on the machine).
stored_baseline() {
  local file=results/bench/$label/perf_suite.json
  [ -f "$file" ] || file=$(ls results/bench/*/perf_suite.json 2>/dev/null | head -1 || true)
  [ -n "$file" ] || { echo "bench.sh: no baseline under results/bench/ (scripts/bench.sh record)" >&2; exit 2; }
  echo "$file"
}

# The base revision (see the header), or "none".
base_revision() {
  if [ -n "${BENCH_BASE:-}" ]; then echo "$BENCH_BASE"; return; fi
  local ref merge
  for ref in main origin/main; do
    if git rev-parse -q --verify "$ref^{commit}" >/dev/null; then
      merge=$(git merge-base HEAD "$ref" 2>/dev/null || true)
      if [ -n "$merge" ] && [ "$merge" != "$(git rev-parse HEAD)" ]; then echo "$merge"; return; fi
      break
    fi
  done
  git rev-parse -q --verify 'HEAD~1^{commit}' || echo none
}

# Checks out $1 in the base worktree and builds its perf_suite; prints the binary, or nothing on failure.
build_base() {
  local rev=$1 root=${BENCH_BASE_DIR:-build-bench-base} start=$SECONDS
  local src=$root/src launcher=()
  git worktree prune
  if [ -e "$src/.git" ]; then
    git -C "$src" checkout -q -f --detach "$rev" >&2 || return 0
  else
    rm -rf "$src" && mkdir -p "$root"
    git worktree add -q --detach "$src" "$rev" >&2 || return 0
  fi
  # ccache (when installed) with paths relative to the repository, so that the base build hits the head
  # build's cache for every file the two revisions share. The build dir sits in the worktree for the same
  # reason (the same relative paths as build/ here).
  if command -v ccache >/dev/null; then
    launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
    export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$PWD}
  fi
  cmake -S "$src" -B "$src/build" -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF \
    -DLOOPBENCH_BUILD_BENCHMARKS=ON "${launcher[@]}" >/dev/null 2>&1 &&
    cmake --build "$src/build" --target perf_suite -j "${JOBS:-2}" >/dev/null 2>&1 || {
      echo "bench.sh: the base revision $rev has no buildable perf_suite (see cmake --build $src/build" \
        "--target perf_suite)" >&2
      return 0
    }
  echo "bench.sh: base perf_suite at $(git rev-parse --short "$rev") built in $((SECONDS - start)) s" >&2
  echo "$src/build/bench/perf_suite"
}

run_suite() {  # run_suite OUT.json [extra benchmark flags...]: 9 repetitions
  local file=$1
  shift
  "$bin" --benchmark_repetitions=9 --benchmark_enable_random_interleaving=true \
    --benchmark_min_time=$min_time --benchmark_out="$file" --benchmark_out_format=json \
    --benchmark_context=$context "$@" >/dev/null 2>"$file.log" ||
    { cat "$file.log" >&2; echo "bench.sh: $bin failed" >&2; exit 2; }
}

# selftest: three gate runs whose outcome is known; prints each report.
expect() {  # expect STATUS PATTERN LOG -- command...: the command exits STATUS and prints PATTERN
  local want=$1 pattern=$2 log=$3 status=0
  shift 4
  "$@" >"$log" 2>&1 || status=$?
  cat "$log"
  if [ "$status" -ne "$want" ] || ! grep -qE "$pattern" "$log"; then
    echo "bench.sh selftest: FAIL: expected exit $want and /$pattern/, got exit $status" >&2
    return 1
  fi
}

selftest() {
  # The counters' reference is this binary's own run, not results/bench/: the self-test checks the gate,
  # whether or not the stored baseline is up to date (that is the gate's own job).
  local baseline=$out/reference.json slow=$build_dir/bench/perf_suite_slow failed=0 start=$SECONDS
  "$bin" --benchmark_repetitions=1 --benchmark_min_time=0.01 --benchmark_out="$baseline" \
    --benchmark_out_format=json --benchmark_context=$context >/dev/null
  local gate=("${compare_py[@]}" "$baseline" --rounds "$rounds" --repetitions "$reps" --min-time "$min_time"
    --context "$context")
  echo "== (1) unchanged code: perf_suite against itself, interleaved" >&2
  expect 0 "bench_compare: PASS" "$out/unchanged.txt" -- "${gate[@]}" --head "$bin" --base "$bin" \
    --out "$out/unchanged" || failed=1
  echo "== (2) planted slowdown: perf_suite_slow (BM_Sgd's work three times) against perf_suite" >&2
  expect 1 "FAIL  BM_Sgd/iterations:50 cpu_time: .*confirmed by rerun" "$out/slowdown.txt" -- "${gate[@]}" \
    --head "$slow" --base "$bin" --filter 'BM_Sgd/iterations:50|BM_GaussSeidel/sweeps:50' \
    --out "$out/slowdown" || failed=1
  grep -q "FAIL .* -> " "$out/slowdown.txt" && { echo "bench.sh selftest: a counter moved" >&2; failed=1; }
  echo "== (3) changed counter: run (1)'s head JSON with BM_TreemapStep's qr_count + 1" >&2
  /usr/bin/python3 - "$out/unchanged/gate_head_0.json" "$out/changed_counter.json" <<'EOF'
import json, sys
data = json.load(open(sys.argv[1]))
for row in data["benchmarks"]:
    if row["name"].startswith("BM_TreemapStep/") and "qr_count" in row:
        row["qr_count"] += 1
json.dump(data, open(sys.argv[2], "w"))
EOF
  expect 1 "FAIL  BM_TreemapStep/variables:1500 qr_count: [0-9]+ -> [0-9]+ .*tolerance exact" \
    "$out/counter.txt" -- "${compare_py[@]}" "$baseline" "$out/changed_counter.json" --allow-missing || failed=1
  if [ "$failed" -ne 0 ]; then echo "bench.sh selftest: FAIL ($((SECONDS - start)) s)" >&2; exit 1; fi
  echo "bench.sh selftest: PASS: unchanged code passes, the slowdown and the changed counter fail" \
    "($((SECONDS - start)) s)" >&2
}

case "$command" in
  callgrind)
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
    ;;
  run)
    start=$SECONDS
    run_suite "$json"
    echo "bench.sh: $mode run in $((SECONDS - start)) s -> $json (machine $label)" >&2
    ;;
  record)
    run_suite "$json"
    grep -q '"build_type": "Release"' "$json" || { echo "bench.sh: record needs a Release build" >&2; exit 2; }
    grep -q '"test_slowdown": "OFF"' "$json" || { echo "bench.sh: refusing to record a slowed build" >&2; exit 2; }
    grep -q '"git_sha": ".*-dirty"' "$json" && echo "bench.sh: warning: recorded from a dirty tree" >&2
    mkdir -p "results/bench/$label"
    cp "$json" "results/bench/$label/perf_suite.json"
    echo "bench.sh: baseline results/bench/$label/perf_suite.json (commit it)" >&2
    ;;
  selftest) selftest ;;
  compare)
    baseline=$(stored_baseline)
    rev=$(base_revision)
    if [ "$rev" != none ]; then
      sha=$(git rev-parse -q --verify "$rev^{commit}") || { echo "bench.sh: BENCH_BASE '$rev' is no revision" >&2; exit 2; }
      rev=$sha
    fi
    base_bin=""
    [ "$rev" = none ] || base_bin=$(build_base "$rev")
    if [ -z "$base_bin" ]; then
      echo "bench.sh: WARNING: no base revision to time against (BENCH_BASE=${BENCH_BASE:-unset}," \
        "base '$rev'): counters only, time not gated" >&2
      run_suite "$json"
      exec "${compare_py[@]}" "$baseline" "$json"
    fi
    same=()
    if [ "$(git rev-parse "$rev^{tree}")" = "$(git rev-parse 'HEAD^{tree}')" ] &&
      [ -z "$(git status --porcelain --untracked-files=no)" ]; then
      same=(--same-source)
    fi
    echo "bench.sh: head $(git rev-parse --short HEAD)$([ -n "$(git status --porcelain --untracked-files=no)" ] \
      && echo ' (dirty tree)') against base $(git rev-parse --short "$rev"), counters against $baseline" >&2
    start=$SECONDS
    status=0
    "${compare_py[@]}" "$baseline" --head "$bin" --base "$base_bin" --out "$out" --rounds "$rounds" \
      --repetitions "$reps" --min-time "$min_time" --context "$context" "${same[@]}" || status=$?
    echo "bench.sh: gate runs took $((SECONDS - start)) s" >&2
    exit "$status"
    ;;
esac
