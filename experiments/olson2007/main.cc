// olson2007: online SGD on a pose graph fed in pose order, against the batch optimum of the data so far.

#include <CLI/CLI.hpp>
#include <iostream>

#include "loopbench/model/input_error.h"
#include "olson2007.h"

int main(int argc, char** argv) {
  namespace ex = loopbench::olson2007;
  ex::Options o;
  for (int i = 0; i < argc; ++i) o.command_line.append(i ? " " : "").append(argv[i]);
  CLI::App app{
      "Olson 2007 (online SGD): chi2 of the incremental estimate against the prefix optimum at every\n"
      "--every-th pose, and step times beside treemap's. Writes JSON and summary.md under --out."};
  app.add_option("--file", o.file, "Pose graph fed in pose order (skipped cleanly when absent)")
      ->capture_default_str();
  app.add_option("--every", o.every, "Compare at every N-th pose (and the last)")->capture_default_str();
  app.add_option("--updates-per-step", o.sgd.updates_per_step, "Refresh updates per step")
      ->capture_default_str();
  app.add_option("--relaxation", o.sgd.relaxation, "Refresh step fraction")->capture_default_str();
  app.add_option("--relaxations-per-step", o.sgd.relaxations_per_step, "Single-pose relaxations per step")
      ->capture_default_str();
  app.add_option("--decay", o.sgd.decay, "Per-constraint decay of the refresh step")->capture_default_str();
  app.add_option("--volatile-sigmas", o.sgd.volatile_sigmas, "Volatility threshold (sigmas)")
      ->capture_default_str();
  app.add_option("--timing-runs", o.timing_runs, "Interleaved timing runs per engine (0: no treemap)")
      ->capture_default_str();
  app.add_option("--out", o.out_dir, "Output directory")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (std::string why; !o.IsValid(&why)) {
    std::cerr << "olson2007: " << why << "\n";
    return 2;
  }
  try {
    std::cout << ex::Run(o);
  } catch (const loopbench::InputError& e) {
    std::cerr << "olson2007: error: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "olson2007: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
