#include "loopbench/model/quality.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "loopbench/model/chi2.h"
#include "loopbench/report/json_fields.h"

namespace loopbench {

SE2 RigidAlignment(const std::vector<Vector2>& a, const std::vector<Vector2>& b) {
  if (a.size() != b.size() || a.empty())
    throw std::invalid_argument("RigidAlignment: maps of different sizes");
  const double n = static_cast<double>(a.size());
  Vector2 ca = Vector2::Zero(), cb = Vector2::Zero();
  for (size_t i = 0; i < a.size(); ++i) ca += a[i], cb += b[i];
  ca /= n;
  cb /= n;
  double s = 0, c = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const Vector2 p = a[i] - ca, q = b[i] - cb;
    c += p.dot(q);
    s += p.x() * q.y() - p.y() * q.x();
  }
  const double theta = std::atan2(s, c);
  return SE2(cb - Rotation(theta) * ca, theta);  // T a = R (a - ca) + cb
}

double AlignedRms(const std::vector<Vector2>& a, const std::vector<Vector2>& b) {
  const SE2 t = RigidAlignment(a, b);
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += (TransformPoint(t, a[i]) - b[i]).squaredNorm();
  return std::sqrt(sum / static_cast<double>(a.size()));
}

std::vector<Vector2> Positions(const Problem2D& problem) {
  std::vector<Vector2> out;
  out.reserve(problem.poses.size() + problem.points.size());
  for (const PoseVertex& v : problem.poses) out.push_back(v.estimate.translation());
  for (const PointVertex& v : problem.points) out.push_back(v.estimate);
  return out;
}

MapQuality CompareToOptimum(const Problem2D& estimate, const Problem2D& optimum, const Problem2D* truth) {
  const auto same = [&](const Problem2D& other) {
    return other.poses.size() == estimate.poses.size() && other.points.size() == estimate.points.size();
  };
  if (!same(optimum) || (truth && !same(*truth)))
    throw std::invalid_argument("CompareToOptimum: the maps do not hold the same vertices");
  MapQuality q;
  q.chi2 = Chi2(estimate);
  q.chi2_star = Chi2(optimum);
  q.delta_chi2 = q.chi2 - q.chi2_star;
  const int fixed = static_cast<int>(estimate.GaugePoses().size());
  q.dof = 3 * (static_cast<int>(estimate.poses.size()) - fixed) +
          2 * (static_cast<int>(estimate.points.size()) - static_cast<int>(estimate.fixed_points.size()));
  q.delta_chi2_per_dof = q.dof > 0 ? q.delta_chi2 / q.dof : 0.0;
  const std::vector<Vector2> here = Positions(estimate);
  q.rms_to_optimum_m = AlignedRms(here, Positions(optimum));
  if (truth) q.rms_to_truth_m = AlignedRms(here, Positions(*truth));
  return q;
}

LOOPBENCH_JSON_FIELDS(MapQuality, chi2, chi2_star, delta_chi2, dof, delta_chi2_per_dof, rms_to_optimum_m)

nlohmann::json ToJson(const MapQuality& q) {
  nlohmann::json j = q;
  j["rms_to_truth_m"] =
      std::isnan(q.rms_to_truth_m) ? nlohmann::json(nullptr) : nlohmann::json(q.rms_to_truth_m);
  return j;
}

}  // namespace loopbench
