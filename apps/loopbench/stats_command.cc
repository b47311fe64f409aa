// loopbench stats: what a graph file holds.

#include <algorithm>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "common.h"
#include "loopbench/model/chi2.h"

namespace loopbench::cli {

int RunStats(const StatsCommandOptions& o) {
  ReadSummary read;
  FileFormat format;
  // Reading validates: a disconnected or otherwise invalid graph is reported as bad input (exit 3).
  const Problem2D problem = ReadInput(o.in, o.format, {o.strict, o.quiet}, &read, &format);
  const std::vector<bool> odometry = problem.OdometryMask();
  const auto odometry_edges = std::count(odometry.begin(), odometry.end(), true);
  const Chi2Breakdown chi2 = EvaluateChi2(problem);
  const std::vector<int> gauge = problem.GaugePoses();

  nlohmann::json s;
  s["file"] = o.in;
  s["format"] = std::string(ToString(format));
  s["lines"] = read.lines;
  s["poses"] = problem.poses.size();
  s["points"] = problem.points.size();
  s["pose_edges"] = problem.edges.size();
  s["observations"] = problem.observations.size();
  s["odometry_edges"] = odometry_edges;
  s["loop_closures"] = static_cast<long>(problem.edges.size()) - odometry_edges;
  s["chi2"] = chi2.total();
  s["chi2_pose_edges"] = chi2.pose_edges;
  s["chi2_observations"] = chi2.observations;
  s["connected"] = true;  // Validate() passed: every vertex reaches the gauge
  nlohmann::json anchor = nlohmann::json::array();
  for (int g : gauge) anchor.push_back(problem.poses[g].id);
  s["anchor_poses"] = anchor;
  s["unknown_records"] = read.unknown_records;
  s["unknown_tags"] = read.unknown_tags;

  if (o.json) {
    WriteText("", s.dump(2) + "\n");
    return 0;
  }
  std::ostringstream text;
  text.precision(10);
  for (const auto& [key, value] : s.items())
    text << key << ": " << (value.is_string() ? value.get<std::string>() : value.dump()) << "\n";
  WriteText("", text.str());
  return 0;
}

}  // namespace loopbench::cli
