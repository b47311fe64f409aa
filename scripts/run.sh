#!/usr/bin/env bash
# The main job at its quick default: set up, build, then under OUT_DIR (default: out/quick)
#  1. a small generated world solved by Ceres from every start (world, solution, report);
#  2. Olson 2006 at a quick scale (1000-pose Manhattan world, 1 s per engine; M3500 and Intel from
#     ../shared/data when present), with video frames of SGD (and the video when ffmpeg is installed).
#     The full-scale run that fills results/olson2006 is in the README.
#  3. Treemap on the generated building, three variants, one run each (about 15 s); the full run that
#     fills results/treemap_building is in the README.
#  4. The million-landmark loop at its quick scale (1 tower x 3 stories, about a minute with the Ceres
#     check), and the complexity sweep's quick worlds (treemap, EKF, Ceres; a few seconds); the full runs
#     that fill results/million_loop and results/complexity are in the README.
#  5. The figures of what ran (scripts/figures.sh) under OUT_DIR/figures; a missing matplotlib is
#     reported and the charts skipped.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/quick}
scripts/setup.sh
scripts/build.sh
lb=build/apps/loopbench/loopbench
mkdir -p "$out"
"$lb" generate small --poses 500 --landmarks 100 --seed 1 --out "$out/world"
"$lb" solve --engine ceres --init best --in "$out/world/world.g2o" --out "$out/solution.g2o" \
  --report "$out/report.json"
"$lb" stats "$out/solution.g2o" > "$out/solution_stats.txt"
echo "main job: wrote $out/report.json" >&2
grep -E '"(initial_chi2|final_chi2|best_init|iterations|seconds)"' "$out/report.json" | head -5 >&2

olson=(build/experiments/olson2006/olson2006 --poses 1000 --seconds 1 --rotation-noise 0.1 --out "$out/olson2006"
  --frames "$out/frames/sgd_manhattan1000" --every 40)
[ -f ../shared/data/input_M3500_g2o.g2o ] && olson+=(--file ../shared/data/input_M3500_g2o.g2o)
[ -f ../shared/data/input_INTEL_g2o.g2o ] && olson+=(--poor-file ../shared/data/input_INTEL_g2o.g2o)
"${olson[@]}" > "$out/olson2006.md"
cat "$out/olson2006.md" >&2
if command -v ffmpeg >/dev/null; then
  "$lb" video "$out/frames/sgd_manhattan1000" "$out/sgd_manhattan1000.mp4" --fps 10
else
  echo "main job: ffmpeg not installed; frames in $out/frames/sgd_manhattan1000, no video" >&2
fi

build/experiments/treemap_building/treemap_building --repetitions 0 --no-cost-fit --out "$out/treemap_building" \
  > "$out/treemap_building.md"
cat "$out/treemap_building.md" >&2

build/experiments/million_loop/million_loop --quick --out "$out/million_loop" > "$out/million_loop.md"
cat "$out/million_loop.md" >&2
build/experiments/complexity/complexity --quick --out "$out/complexity" > "$out/complexity.md"

scripts/figures.sh "$out" "$out/figures" || echo "main job: some figures failed (see above)" >&2
