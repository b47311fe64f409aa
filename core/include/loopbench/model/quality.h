#pragma once

// How far an estimate is from the optimum of the same data, in the posterior's metric: the excess chi2
// over the optimum against the number of estimated scalars, beside the RMS distance after a rigid alignment
// (docs/cli.md "Judging a map").

#include <limits>
#include <nlohmann/json_fwd.hpp>
#include <vector>

#include "loopbench/model/problem2d.h"

namespace loopbench {

struct MapQuality {
  double chi2 = 0.0;
  double chi2_star = 0.0;   // of the optimum
  double delta_chi2 = 0.0;  // chi2 - chi2_star (>= 0 when the optimum is one)
  int dof = 0;              // estimated scalars: 3 per pose and 2 per point that is not fixed
  double delta_chi2_per_dof = 0.0;
  // Positions (poses and points alike) after the rigid motion that fits them best onto the other map.
  double rms_to_optimum_m = 0.0;
  double rms_to_truth_m = std::numeric_limits<double>::quiet_NaN();  // NaN without a truth
};

// The rigid motion T that minimises sum |T a_i - b_i|^2 (2-D Procrustes, no scale), and the RMS distance it
// leaves. Both throw std::invalid_argument when the sizes differ or both are empty.
SE2 RigidAlignment(const std::vector<Vector2>& a, const std::vector<Vector2>& b);
double AlignedRms(const std::vector<Vector2>& a, const std::vector<Vector2>& b);

// Every pose position, then every point, by index.
std::vector<Vector2> Positions(const Problem2D& problem);

// `estimate` and `optimum` (and `truth`, when given) are the same problem with different estimates: the
// same vertices in the same order. Throws std::invalid_argument otherwise.
MapQuality CompareToOptimum(const Problem2D& estimate, const Problem2D& optimum,
                            const Problem2D* truth = nullptr);

// Every field; rms_to_truth_m is null without a truth.
nlohmann::json ToJson(const MapQuality& quality);

}  // namespace loopbench
