// million_loop: treemap on the million-landmark loop (4 towers x 100 stories by default). See
// million_loop.h.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "million_loop.h"

int main(int argc, char** argv) {
  namespace ex = loopbench::million_loop;
  ex::Options o;
  for (int i = 0; i < argc; ++i) o.command_line.append(i ? " " : "").append(argv[i]);
  CLI::App app{
      "Treemap on the generated million-landmark loop (Frese & Schroeder, IROS 2006, run F): the world is\n"
      "streamed step by step into the 2-D landmark driver (per-story estimate every step, poses\n"
      "marginalised, sparsification). Writes million_loop.json, summary.md and the start story's\n"
      "before/after maps under --out; prints the summary. --quick: 1 tower x 3 stories, checked against\n"
      "Ceres (exit status 4 when the check fails)."};
  bool quick = false;
  app.add_flag("--quick", quick, "1 tower x 3 stories with the Ceres check (what CI runs)");
  app.add_option("--seed", o.world.seed, "World seed")->capture_default_str();
  app.add_option("--towers", o.world.towers, "Towers")->capture_default_str();
  app.add_option("--stories", o.world.stories, "Stories per tower (ground floor included)")
      ->capture_default_str();
  app.add_option("--out", o.out_dir, "Output directory")->capture_default_str();
  app.add_option("--window", o.window, "Relinearised leaves")->capture_default_str();
  bool no_sparsify = false;
  app.add_flag("--no-sparsify", no_sparsify, "Marginalise poses only, no sparsification");
  app.add_option("--budget-factor", o.budget_factor, "Optimiser effort per step (TreemapOptions)")
      ->capture_default_str();
  std::string storage = "double";
  app.add_option("--storage", storage, "Precision the node factors are stored in (arithmetic stays double)")
      ->check(CLI::IsMember({"double", "float"}))
      ->capture_default_str();
  app.add_option("--rotate-joined", o.rotate_joined,
                 "Rotate joined leaves whose positions turned more than this (rad), exactly (0: off)")
      ->capture_default_str();
  app.add_option("--rotate-max-leaves", o.rotate_max_leaves, "At most this many rotations a step (0: no cap)")
      ->capture_default_str();
  app.add_option("--rotate-checks", o.rotate_checks, "Fit at most this many joined leaves a step (0: all)")
      ->capture_default_str();
  app.add_option("--checkpoint-seconds", o.checkpoint_seconds,
                 "Write million_loop.partial.json this often (0: never)")
      ->capture_default_str();
  app.add_option("--block", o.block, "Steps per row of the JSON series")->capture_default_str();
  app.add_option("--full-estimate-every", o.full_estimate_every,
                 "Time a full estimate at every k-th waypoint (0: only at the end)")
      ->capture_default_str();
  app.add_option("--memory-walk-every", o.memory_walk_every, "Steps between walks over the tree")
      ->capture_default_str();
  app.add_option("--slow-step-ms", o.slow_step_ms,
                 "List the steps slower than this (thread CPU, ms) with their kernel time and stalls")
      ->capture_default_str();
  app.add_flag("--ceres-check", o.ceres_check, "Keep the world and compare with Ceres (small worlds only)");
  app.add_option("--linear-tolerance", o.linear_tolerance,
                 "Ceres check: max landmark difference (m) to Ceres on the same linearisation")
      ->capture_default_str();
  app.add_option("--optimum-fraction", o.optimum_fraction,
                 "Ceres check: RMS distance to the optimum allowed, as a fraction of dead reckoning's")
      ->capture_default_str();
  app.add_option("--frames", o.frames.dir, "Video frames of the current story into DIR/frame_00000.png, ...");
  app.add_option("--every", o.frames.every, "With --frames: a frame every N steps")->capture_default_str();
  app.add_option("--frames-from", o.frames.from, "With --frames: first step drawn")->capture_default_str();
  app.add_option("--frames-to", o.frames.to, "With --frames: last step drawn (-1: the end)")
      ->capture_default_str();
  std::string frame_size;
  app.add_option("--frame-size", frame_size, "With --frames: WxH, even (default 1024x1024)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (quick) {
    if (app.count("--towers") == 0) o.world.towers = 1;
    if (app.count("--stories") == 0) o.world.stories = 3;
    o.ceres_check = true;
  }
  o.sparsify = !no_sparsify;
  o.storage = storage == "float" ? loopbench::TreemapOptions::Storage::kFloat
                                 : loopbench::TreemapOptions::Storage::kDouble;
  if (!frame_size.empty()) {
    char x = 0, rest = 0;
    if (std::sscanf(frame_size.c_str(), "%d%c%d%c", &o.frames.width, &x, &o.frames.height, &rest) != 3 ||
        x != 'x') {
      std::cerr << "million_loop: --frame-size must be WxH, got '" << frame_size << "'\n";
      return 2;
    }
  }
  if (o.frames.dir.empty() && (app.count("--every") + app.count("--frames-from") + app.count("--frames-to") +
                               app.count("--frame-size")) > 0) {
    std::cerr << "million_loop: --every, --frames-from, --frames-to and --frame-size need --frames\n";
    return 2;
  }
  if (std::string why; !o.IsValid(&why)) {
    std::cerr << "million_loop: " << why << "\n";
    return 2;
  }
  try {
    const ex::Result r = ex::Run(o);
    std::cout << r.summary;
    return r.check_passed ? 0 : 4;
  } catch (const std::exception& e) {
    std::cerr << "million_loop: error: " << e.what() << "\n";
    return 1;
  }
}
