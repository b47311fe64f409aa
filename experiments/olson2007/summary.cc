#include "summary.h"

#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

namespace loopbench::olson2007 {
namespace {

using nlohmann::json;

// "max / median / last" of a Spread (olson2007.cc).
std::string Spread(const json& s) {
  std::ostringstream out;
  out << std::setprecision(4) << s["max"].get<double>() << " / " << s["median"].get<double>() << " / "
      << s["last"].get<double>();
  return out.str();
}

// The method's largest work counters in a step, joined by " / ": their names, or a row's values.
std::string Work(const json& method, const json* row) {
  std::string out;
  for (const json& name : method["work"]) {
    if (!out.empty()) out += " / ";
    const std::string key = "max_" + name.get<std::string>() + "_in_a_step";
    out += row ? std::to_string((*row)[key].get<long long>()) : name.get<std::string>();
  }
  return out;
}

void Checkpoints(const json& method, const json& optima, std::ostream& md) {
  md << "\n## " << method["name"].get<std::string>() << "\n\n"
     << "| poses | chi2 | prefix optimum | ratio | Delta chi2 / dof | aligned RMS to the optimum (m) | mean "
        "/ "
        "max step (us) | max "
     << Work(method, nullptr) << " in a step |\n"
     << "|---|---|---|---|---|---|---|---|\n";
  for (size_t c = 0; c < method["checkpoints"].size(); ++c) {
    const json& r = method["checkpoints"][c];
    md << "| " << r["poses"].get<int>() << " | " << r["chi2"].get<double>() << " | "
       << optima[c]["optimum_chi2"].get<double>() << " | " << r["ratio"].get<double>() << " | "
       << r["delta_chi2_per_dof"].get<double>() << " | " << r["rms_to_optimum_m"].get<double>() << " | "
       << 1e6 * r["mean_step_seconds"].get<double>() << " / " << 1e6 * r["max_step_seconds"].get<double>()
       << " | " << Work(method, &r) << " |\n";
  }
}

}  // namespace

std::string Summary(const json& result) {
  const json& o = result["options"];
  const json& methods = result["methods"];
  const double reference = methods.front()["timing"]["median_mean_step_seconds"].get<double>();
  std::ostringstream md;
  md << std::setprecision(4) << "# olson2007 on " << result["input"].get<std::string>() << "\n\n"
     << "Ratio: chi2 of the method's estimate / chi2 of the prefix optimum, at every "
     << o["every"].get<int>() << "th pose and the last (max / median / last). Step times: the median over "
     << std::max(1, o["timing_runs"].get<int>())
     << " interleaved runs of each run's mean, slowest and total step. Delta chi2 / dof: chi2 less the "
        "prefix optimum's, per estimated scalar (3 per pose less the fixed first); RMS: pose positions after "
        "the rigid alignment onto the optimum.\n\n"
     << "| method | ratio max / median / last | Delta chi2 / dof max / median / last | aligned RMS (m) max / "
        "median / last | mean step (us) | / "
     << methods.front()["name"].get<std::string>() << " | slowest step (ms) | total (s) |\n"
     << "|---|---|---|---|---|---|---|---|\n";
  for (const json& m : methods) {
    const json& t = m["timing"];
    const double mean = t["median_mean_step_seconds"].get<double>();
    md << "| " << m["name"].get<std::string>() << " | ";
    if (m.contains("checkpoints")) {
      md << m["max_ratio"].get<double>() << " / " << m["median_ratio"].get<double>() << " / "
         << m["final_ratio"].get<double>() << " | " << Spread(m["delta_chi2_per_dof"]) << " | "
         << Spread(m["rms_to_optimum_m"]);
    } else {
      md << "- | - | -";
    }
    md << " | " << 1e6 * mean << " | " << (reference > 0 ? mean / reference : 0.0) << " | "
       << 1e3 * t["median_max_step_seconds"].get<double>() << " | "
       << t["median_total_step_seconds"].get<double>() << " |\n";
  }
  const json& dr = result["dead_reckoning"];
  md << "| dead reckoning | - | " << Spread(dr["delta_chi2_per_dof"]) << " | "
     << Spread(dr["rms_to_optimum_m"]) << " | - | - | - | - |\n";
  for (const json& m : methods)
    if (m.contains("checkpoints")) Checkpoints(m, result["prefix_optima"], md);
  return md.str();
}

}  // namespace loopbench::olson2007
