#!/usr/bin/env bash
# Regenerates the committed results under results/ with the commands that made them (results/*/README.md),
# from a clean commit, so that every JSON's provenance names that commit. Then lists each JSON written and
# whether it carries a provenance block from a clean tree.
#
#   scripts/reproduce.sh [--only STEP,...]                  the full runs into results/ (hours: each full
#                                                           million loop takes about 20 minutes and 1.3 GB)
#   scripts/reproduce.sh --quick [--out DIR] [--only ...]   each step at its quick scale into DIR (default
#                                                           out/reproduce-quick); results/ is not touched
#
# Steps: olson2006 treemap_building corridors_first laps laps20 pose_graphs million_loop million_loop_rotated
#   complexity solver_speed bench figures.
# The full run refuses a tree with uncommitted changes (--allow-dirty overrides, and the provenance then
# says -dirty); --quick warns. Public data files come from LOOPBENCH_DATA (default ../shared/data); steps
# that need a missing file are skipped and listed (the full run then exits 1). BUILD_DIR (default build) is
# the build to use (configured Release when new). Exit status: 0; 1 a step failed, or was skipped in the full
# run; 2 bad usage or a dirty tree.
set -euo pipefail
cd "$(dirname "$0")/.."

usage() { sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'; }
quick=no out="" only="" allow_dirty=no
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick=yes ;;
    --out) out=${2:?--out needs a directory}; shift ;;
    --only) only=${2:?--only needs a list of steps}; shift ;;
    --allow-dirty) allow_dirty=yes ;;
    -h|--help) usage; exit 0 ;;
    *) echo "reproduce: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
  shift
done
[ "$quick" = no ] && [ -n "$out" ] && { echo "reproduce: --out is for --quick (the full run writes results/)" >&2; exit 2; }
if [ "$quick" = yes ]; then r=${out:-out/reproduce-quick}; else r=results; fi

dirty=$(git status --porcelain --untracked-files=no)
if [ -n "$dirty" ]; then
  echo "reproduce: WARNING: the tree has uncommitted changes; provenance will say '-dirty':" >&2
  echo "$dirty" | head -20 >&2
  if [ "$quick" = no ] && [ "$allow_dirty" = no ]; then
    echo "reproduce: refusing to overwrite results/ from a dirty tree (commit first, or --allow-dirty)" >&2
    exit 2
  fi
fi

data=${LOOPBENCH_DATA:-../shared/data}
m3500=$data/input_M3500_g2o.g2o intel=$data/input_INTEL_g2o.g2o mitb=$data/input_MITb_g2o.g2o
b=${BUILD_DIR:-build}
lb=$b/apps/loopbench/loopbench
skipped=() failed=()
scripts/setup.sh
# Only the programs the steps run (no tests).
[ -f "$b/CMakeCache.txt" ] || cmake -S . -B "$b" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$b" -j "${JOBS:-$(nproc)}" --target loopbench olson2006 olson_benchmark treemap_building \
  treemap_building_benchmark million_loop complexity olson_panels perf_suite >/dev/null
mkdir -p "$r"
marker=$(mktemp)
trap 'rm -f "$marker"' EXIT

wanted() { [ -z "$only" ] || [[ ",$only," == *",$1,"* ]]; }
need() {  # need FILE...: ends the step as skipped (exit 77) unless every FILE exists
  local f
  for f in "$@"; do
    [ -f "$f" ] || { echo "reproduce: $f not found (LOOPBENCH_DATA)" >&2; exit 77; }
  done
}
step() {  # step NAME COMMAND...: one step in a subshell that stops at its first failing command (set -e);
  local name=$1 start=$SECONDS status=0  # a failure is recorded and the other steps still run
  shift
  wanted "$name" || return 0
  echo "reproduce: $name ..." >&2
  set +e
  (set -e; "$@")
  status=$?
  set -e
  case $status in
    0) echo "reproduce: $name took $((SECONDS - start)) s" >&2 ;;
    77) echo "reproduce: $name skipped" >&2; skipped+=("$name") ;;
    *) echo "reproduce: $name FAILED (exit $status) after $((SECONDS - start)) s" >&2; failed+=("$name") ;;
  esac
}

olson2006() {
  local args=(--seconds 20 --scale-poses 1000000)
  [ "$quick" = yes ] && args=(--poses 1000 --seconds 1 --rotation-noise 0.1)
  need "$m3500" "$intel"
  "$b/experiments/olson2006/olson2006" "${args[@]}" --file "$m3500" --poor-file "$intel" --out "$r/olson2006" >/dev/null
  "$lb" solve --engine sgd --iterations 100 --polish --in "$m3500" --report "$r/olson2006/m3500_sgd100_polish.json"
  if [ -f "$mitb" ]; then  # Killian Court and the state-space study (README of results/olson2006)
    local seconds=20
    [ "$quick" = yes ] && seconds=1
    "$b/experiments/olson2006/olson2006" --no-generated --tag killian --seconds "$seconds" --file "$mitb" \
      --poor-file "$mitb" --out "$r/olson2006" >/dev/null
    "$b/experiments/olson2006/olson2006" --state-space --state-space-seconds "$seconds" --file "$m3500" \
      --file "$mitb" --out "$r/olson2006" >/dev/null
  fi
  local reps=(--benchmark_repetitions=3)
  [ "$quick" = yes ] && reps=(--benchmark_repetitions=1 --benchmark_min_time=0.01)
  "$b/bench/olson_benchmark" "${reps[@]}" --benchmark_context=build_type=Release,git_sha=$(git rev-parse HEAD) \
    --benchmark_out="$r/olson2006/olson_benchmark.json" --benchmark_out_format=json >/dev/null
}

building() {  # building OUT_SUBDIR [treemap_building options...]
  local dir=$r/treemap_building$1
  shift
  local scale=()
  [ "$quick" = yes ] && scale=(--repetitions 0 --no-cost-fit)
  "$b/experiments/treemap_building/treemap_building" "$@" "${scale[@]}" --out "$dir" >/dev/null
}
treemap_building() {
  building ""
  local time=()
  [ "$quick" = yes ] && time=(--benchmark_min_time=0.01)
  "$b/bench/treemap_building_benchmark" "${time[@]}" --benchmark_context=git_sha=$(git rev-parse HEAD) \
    --benchmark_out="$r/treemap_building/treemap_building_benchmark.json" --benchmark_out_format=json >/dev/null
}
laps() {
  local laps=10
  [ "$quick" = yes ] && laps=2
  "$b/experiments/treemap_building/treemap_building" --laps $laps --variants default,sparsified,revisits \
    --repetitions 0 --no-cost-fit --series-every 50 --out "$r/treemap_building/laps" >/dev/null
}
laps20() {  # does the revisit filter keep the tree flat for longer? (docs/treemap.md §1.9)
  local laps=20
  [ "$quick" = yes ] && laps=3
  "$b/experiments/treemap_building/treemap_building" --laps $laps --variants sparsified,revisits --repetitions 0 \
    --no-cost-fit --no-optimum --series-every 50 --out "$r/treemap_building/laps20" >/dev/null
}

pose_graphs() {
  local d=$r/treemap_pose_graphs scratch windows=(3 10 30 50 100)
  need "$m3500" "$intel"
  [ "$quick" = yes ] && windows=(3)
  scratch=$(mktemp -d)
  mkdir -p "$d"
  for w in "${windows[@]}"; do
    "$lb" solve --engine treemap --quality --in "$m3500" --window "$w" --out "$scratch/m35_$w.g2o" > "$d/M3500_window$w.json"
  done
  [ "$quick" = yes ] ||
    "$lb" solve --engine treemap --quality --in "$m3500" --relinearize 5 --out "$scratch/m_r.g2o" > "$d/M3500_window3_relinearize5.json"
  [ "$quick" = yes ] || "$lb" solve --engine treemap --quality --in "$m3500" --relinearize-threshold 1 \
    --out "$scratch/m_t.g2o" > "$d/M3500_window3_threshold1.json"
  [ "$quick" = yes ] || "$lb" solve --engine treemap --quality --in "$m3500" --relinearize-error 0.05 \
    --relinearize-threshold 0.1 --relinearize-max-drift 2 --out "$scratch/m_e.g2o" > "$d/M3500_window3_error_and_drift.json"
  "$lb" solve --engine treemap --quality --in "$intel" --out "$scratch/intel_3.g2o" > "$d/INTEL_window3.json"
  "$lb" solve --engine treemap --quality --in "$intel" --relinearize 2 --out "$scratch/intel_r.g2o" > "$d/INTEL_window3_relinearize2.json"
  rm -rf "$scratch"
}

million_loop() {
  local args=(--full-estimate-every 4 --checkpoint-seconds 300)
  [ "$quick" = yes ] && args=(--quick)
  "$b/experiments/million_loop/million_loop" "${args[@]}" --out "$r/million_loop" >/dev/null
}

million_loop_rotated() {  # the same run with joined leaves rotated exactly (docs/treemap.md §1.11)
  local args=(--full-estimate-every 4 --checkpoint-seconds 300)
  [ "$quick" = yes ] && args=(--quick)
  "$b/experiments/million_loop/million_loop" "${args[@]}" --rotate-joined 0.03 --out "$r/million_loop/rotated" \
    >/dev/null
}

complexity() {
  local args=(--worlds building:100,building:200,building:400,building,million:1x1,million:1x2,million:1x4,million:1x10)
  [ "$quick" = yes ] && args=(--quick)
  "$b/experiments/complexity/complexity" "${args[@]}" --out "$r/complexity" >/dev/null
}

solver_speed() {  # auto and gn beside Ceres on M3500 and a generated 10,000-pose world
  local world runs=5
  need "$m3500"
  [ "$quick" = yes ] && runs=1
  world=$(mktemp -d)
  "$lb" generate manhattan --poses 10000 --seed 1 --out "$world" >/dev/null
  /usr/bin/python3 scripts/solver_speed.py --loopbench "$lb" --runs $runs --out "$r/solver_speed" "$m3500" \
    "$world/world.g2o"
  rm -rf "$world"
}

bench() {
  if [ "$quick" = yes ]; then BUILD_DIR=$b scripts/bench.sh run --quick --out "$r/bench"; else BUILD_DIR=$b scripts/bench.sh record; fi
}

step olson2006 olson2006
step treemap_building treemap_building
step corridors_first building /corridors_first --corridors-first
step laps laps
step laps20 laps20
step pose_graphs pose_graphs
step million_loop million_loop
step million_loop_rotated million_loop_rotated
step complexity complexity
step solver_speed solver_speed
step bench bench
step figures env BUILD_DIR="$b" scripts/figures.sh "$r" "$r/figures"

# Provenance of every JSON written: a "provenance" object (or, for Google Benchmark files, the context's
# git_sha) whose git_sha does not end in -dirty.
echo "reproduce: JSON written under $r, and their provenance:" >&2
find "$r" -name '*.json' -newer "$marker" | sort | /usr/bin/python3 -c '
import json, sys
bad = 0
for path in sys.stdin.read().split():
    data = json.load(open(path))
    prov = data.get("provenance") if isinstance(data, dict) else None
    kind = "provenance"
    if not isinstance(prov, dict) and isinstance(data, dict) and isinstance(data.get("context"), dict) \
            and "git_sha" in data["context"]:
        prov, kind = data["context"], "benchmark context"
    if not isinstance(prov, dict):
        print("  NO PROVENANCE  %s" % path)
        bad += 1
        continue
    sha = str(prov.get("git_sha", ""))
    clean = prov["clean"] if "clean" in prov else bool(sha) and not sha.endswith("-dirty")
    print("  %-14s %s (%s, git_sha %s)" % ("clean" if clean else "NOT CLEAN", path, kind, sha or "none"))
    bad += 0 if clean else 1
print("reproduce: %d JSON file(s) without a clean provenance" % bad)
' >&2
[ ${#skipped[@]} -eq 0 ] || echo "reproduce: skipped (missing data): ${skipped[*]}" >&2
[ ${#failed[@]} -eq 0 ] || { echo "reproduce: FAILED: ${failed[*]}" >&2; exit 1; }
[ "$quick" = yes ] || [ ${#skipped[@]} -eq 0 ] || exit 1
echo "reproduce: done ($r)" >&2
