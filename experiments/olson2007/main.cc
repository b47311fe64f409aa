// olson2007: online SGD on a pose graph fed in pose order, against the batch optimum of the data so far.

#include <CLI/CLI.hpp>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "loopbench/model/input_error.h"
#include "olson2007.h"

namespace {

// "none" (empty) or comma-separated integers.
bool ParseList(const std::string& text, std::vector<int>* out) {
  out->clear();
  if (text == "none") return true;
  std::istringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    size_t used = 0;
    try {
      out->push_back(std::stoi(item, &used));
    } catch (const std::exception&) {
      return false;
    }
    if (used != item.size()) return false;
  }
  return !out->empty() && text.back() != ',';
}

}  // namespace

int main(int argc, char** argv) {
  namespace ex = loopbench::olson2007;
  ex::Options o;
  for (int i = 0; i < argc; ++i) o.command_line.append(i ? " " : "").append(argv[i]);
  CLI::App app{
      "Olson 2007 (online SGD) beside a batch gn solve every k poses: chi2 of each online estimate against\n"
      "the prefix optimum at every --every-th pose, and step times beside treemap's. Writes JSON and\n"
      "summary.md under --out."};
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
  std::string batch_every;
  for (int k : o.batch_every) batch_every.append(batch_every.empty() ? "" : ",").append(std::to_string(k));
  app.add_option("--batch-every", batch_every,
                 "k of each batch method: gn on the data so far after every k-th pose, dead reckoning "
                 "between (comma-separated; none: no batch method)")
      ->capture_default_str();
  app.add_option("--timing-runs", o.timing_runs,
                 "Interleaved runs per method (checkpoints from the first; 0: one run, no treemap)")
      ->capture_default_str();
  app.add_option("--out", o.out_dir, "Output directory")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (!ParseList(batch_every, &o.batch_every)) {
    std::cerr << "olson2007: --batch-every: expected comma-separated integers or none, got '" << batch_every
              << "'\n";
    return 2;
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
