// treemap_building: treemap on the 29-room building, three variants. See treemap_building.h.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "loopbench/model/input_error.h"
#include "treemap_building.h"

int main(int argc, char** argv) {
  namespace ex = loopbench::treemap_building;
  ex::Options o;
  for (int i = 0; i < argc; ++i) o.command_line.append(i ? " " : "").append(argv[i]);
  CLI::App app{
      "Treemap on the generated 29-room building (or --in FILE): exact, default (poses marginalised) and\n"
      "sparsified runs; per-step series, totals, k, memory; accuracy against Ceres on the same leaves, "
      "Ceres'\n"
      "nonlinear optimum and the ground truth. Writes JSON and summary.md under --out; prints the summary."};
  app.add_option("--seed", o.seed, "Seed of the generated building")->capture_default_str();
  app.add_option("--laps", o.laps,
                 "Times the generated building's tour is driven (the map is complete after one)")
      ->capture_default_str();
  app.add_flag("--corridors-first", o.corridors_first,
               "Generated building: drive the corridors (closing the large loops) before visiting the rooms");
  app.add_option("--in", o.in, "Landmark file (g2o) instead of the generated building");
  app.add_option("--truth", o.truth, "Its ground truth (same vertices, true estimates)");
  app.add_option("--out", o.out_dir, "Output directory")->capture_default_str();
  app.add_option("--window", o.window, "Relinearised leaves")->capture_default_str();
  app.add_option("--join-factor", o.join_factor,
                 "Price of a leaf the optimiser would join, relative to the cost model (0: no joins)")
      ->capture_default_str();
  app.add_option(
         "--rotate-joined", o.rotate_joined,
         "Rotate joined leaves whose positions turned more than this (rad) since they were formed, exactly "
         "(docs/treemap.md §1.11; 0: off)")
      ->capture_default_str();
  app.add_option("--rotate-max-leaves", o.rotate_max_leaves, "At most this many rotations a step (0: no cap)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--rotate-checks", o.rotate_checks,
                 "Fit at most this many joined leaves a step, in turn (0: all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  std::string storage = "double";
  app.add_option("--storage", storage, "Precision the node factors are stored in (arithmetic stays double)")
      ->check(CLI::IsMember({"double", "float"}))
      ->capture_default_str();
  app.add_option("--sparsification-distance", o.sparsification_distance,
                 "Path length (m) behind the robot before a pose may be sparsified")
      ->capture_default_str();
  app.add_option("--settle-steps", o.settle_steps,
                 "revisits variant: steps after which a landmark's couplings are settled (docs/treemap.md §1.9)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--first-pose-variance", o.first_pose_variance,
                 "Variance of each component of the prior on the first pose (the gauge)")
      ->capture_default_str();
  app.add_option("--repetitions", o.repetitions, "Runs per variant (per-step times are medians)")
      ->capture_default_str();
  app.add_option("--relinearize", o.exact_relinearizations,
                 "Gauss-Newton passes after the exact variant's run")
      ->capture_default_str();
  app.add_option("--series-every", o.series_every, "Keep every N-th step in the JSON series")
      ->capture_default_str();
  app.add_option("--loop-gap", o.loop_gap,
                 "Steps a landmark goes unseen before seeing it again closes a large loop")
      ->capture_default_str();
  app.add_option("--variants", o.variants, "Variants to run: exact, default, sparsified, revisits")
      ->delimiter(',')
      ->capture_default_str();
  bool no_optimum = false, no_fit = false;
  app.add_flag("--no-optimum", no_optimum, "Skip Ceres' nonlinear optimum (and the comparisons with it)");
  app.add_flag("--no-cost-fit", no_fit, "Skip timing this machine's QRs for the cost model");
  app.add_flag("--maps", o.write_maps, "Also write each variant's final estimate as <variant>.g2o");
  app.add_option("--frames", o.frames_dir,
                 "Video frames of each variant's growing map into DIR/<variant>/frame_00000.png, ...");
  app.add_option("--every", o.frames_every, "With --frames: a frame every N steps and after the last")
      ->capture_default_str();
  std::string frame_size;
  app.add_option("--frame-size", frame_size, "With --frames: frame size WxH (even; default 1280x720)");
  app.add_option("--plan", o.plan, "With --in and --frames: floor-plan JSON drawn under the frames");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if ((app.count("--every") > 0 || !frame_size.empty()) && o.frames_dir.empty()) {
    std::cerr << "treemap_building: --every and --frame-size need --frames\n";
    return 2;
  }
  if (!frame_size.empty()) {
    char x = 0, rest = 0;
    if (std::sscanf(frame_size.c_str(), "%d%c%d%c", &o.frame_width, &x, &o.frame_height, &rest) != 3 ||
        x != 'x') {
      std::cerr << "treemap_building: --frame-size must be WxH, got '" << frame_size << "'\n";
      return 2;
    }
  }
  o.nonlinear_optimum = !no_optimum;
  o.fit_cost_model = !no_fit;
  o.storage = storage == "float" ? loopbench::TreemapOptions::Storage::kFloat
                                 : loopbench::TreemapOptions::Storage::kDouble;
  if (std::string why; !o.IsValid(&why)) {
    std::cerr << "treemap_building: " << why << "\n";
    return 2;
  }
  try {
    std::cout << ex::Run(o);
  } catch (const loopbench::InputError& e) {
    std::cerr << "treemap_building: error: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "treemap_building: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
