#!/usr/bin/env bash
# Draws the papers' figures from the result JSON: every figure whose data exists, each step reporting what
# it wrote or why it skipped (no data, matplotlib missing), never stopping the others.
# Usage: scripts/figures.sh [RESULTS_DIR [OUT_DIR]]   (default: results -> results/figures)
# Needs a build (BUILD_DIR, default build) for the map panels; charts run on /usr/bin/python3 with
# python3-matplotlib (scripts/setup.sh installs both).
#
# (a) Olson 2006, from RESULTS_DIR/olson2006/comparison_*.json: olson2006_panels_<input>.png (input,
#     ground truth, Gauss-Seidel, MLR and SGD at equal time budgets; the panel PNGs, with provenance text
#     chunks, stay in OUT_DIR/olson2006/<input>/) and olson2006_chi2_<input>.png (chi2 against time and
#     iterations, chi2* as a line). Budgets: OLSON_BUDGETS (e.g. 1,20), default 1/20 of the run's and all.
# (b)-(d) Other experiments: one chart per plots/charts/specs/*.json whose data files exist under
#     RESULTS_DIR (see plots/charts/chart.py for the spec).
set -uo pipefail
cd "$(dirname "$0")/.."
results=${1:-results}
out=${2:-$results/figures}
build=${BUILD_DIR:-build}
python=${PYTHON:-/usr/bin/python3}  # Debian's, where python3-matplotlib installs
charts=plots/charts
failed=0

say() { echo "figures: $*" >&2; }
have_matplotlib=1
if ! "$python" -c 'import matplotlib' 2>/dev/null; then
  have_matplotlib=0
  say "matplotlib missing ($python; Debian: apt-get install python3-matplotlib): charts skipped, map panels still drawn"
fi
chart() {  # chart OUT SCRIPT INPUT [OPTIONS...]: run a chart script, report, keep going
  local target=$1 script=$2 input=$3
  shift 3
  [ "$have_matplotlib" = 1 ] || return 0
  if "$python" "$script" "$input" "$target" "$@"; then say "wrote $target"; else say "FAILED $target"; failed=1; fi
}

mkdir -p "$out"

# (a) Olson 2006.
shopt -s nullglob
comparisons=("$results"/olson2006/comparison_*.json)
[ ${#comparisons[@]} -gt 0 ] || say "(a) skipped: no $results/olson2006/comparison_*.json"
for comparison in "${comparisons[@]}"; do
  name=$(basename "$comparison" .json)
  name=${name#comparison_}
  panel_dir="$out/olson2006/$name"
  panels=("$build/experiments/figures/olson_panels" --comparison "$comparison" --out-dir "$panel_dir")
  [ -n "${OLSON_BUDGETS:-}" ] && panels+=(--budgets "$OLSON_BUDGETS")
  if [ ! -x "$build/experiments/figures/olson_panels" ]; then
    say "(a) $name: panels skipped, $build/experiments/figures/olson_panels not built (scripts/build.sh)"
  elif "${panels[@]}"; then
    say "wrote $panel_dir/*.png"
    chart "$out/olson2006_panels_$name.png" "$charts/panels.py" "$panel_dir/panels.json" \
      --title "Olson 2006 on $name: maps at equal time budgets (every engine from dead reckoning)"
  else
    say "(a) $name: panels FAILED (see above)"
    failed=1
  fi
  budgets=$("$python" -c 'import json,sys; print(",".join("%g" % b for b in json.load(open(sys.argv[1]))["budgets_seconds"]))' \
    "$panel_dir/panels.json" 2>/dev/null || true)
  chart "$out/olson2006_chi2_$name.png" "$charts/olson2006_chi2.py" "$comparison" --budgets "$budgets"
done

# (a') Olson's state-space study, from RESULTS_DIR/olson2006/state_space_<input>.json: olson2006_state_space.png.
spaces=()
for f in "$results"/olson2006/state_space_*.json; do
  [ "$(basename "$f")" = state_space_scaling.json ] || spaces+=("$f")
done
if [ ${#spaces[@]} -gt 0 ] && [ "$have_matplotlib" = 1 ]; then
  if "$python" experiments/figures/olson2006_state_space.py "$out/olson2006_state_space.png" "${spaces[@]}"; then
    say "wrote $out/olson2006_state_space.png"
  else
    say "FAILED $out/olson2006_state_space.png"
    failed=1
  fi
fi

# (b)-(d): spec-driven charts; a spec whose data is not there yet is skipped.
for spec in "$charts"/specs/*.json; do
  name=$(basename "$spec" .json)
  missing=$("$python" -c '
import json, os, sys
spec = json.load(open(sys.argv[1]))
files = [s["file"] for s in spec["series"]] + [h["file"] for h in spec.get("hlines", []) + spec.get("vlines", []) if "file" in h]
print(" ".join(f for f in files if not os.path.exists(os.path.join(sys.argv[2], f))))' "$spec" "$results")
  if [ -n "$missing" ]; then
    say "$name skipped: no data ($missing under $results)"
  else
    chart "$out/$name.png" "$charts/chart.py" "$spec" --data "$results"
  fi
done

# (c) the start story of the quick million world (1 tower x 3 stories, where the optimum can be computed)
# before its final loop, against the optimum of the data seen by then, and after the run, against the
# optimum of all the data: drawn by million_loop --quick itself (OSMesa), copied here.
for when in before after; do
  src="$results/million_loop/quick/start_$when.png"
  if [ -f "$src" ]; then
    cp "$src" "$out/million_loop_start_$when.png" && say "wrote $out/million_loop_start_$when.png"
  else
    say "(c) million_loop_start_$when skipped: no $src (million_loop --quick --out $results/million_loop/quick)"
  fi
done
exit $failed
