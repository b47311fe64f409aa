// Exact rotation of a leaf of relative measurements (docs/treemap.md §1.11).

#include "treemap/rotate_leaf.h"

#include <cmath>
#include <stdexcept>
#include <unordered_map>

namespace loopbench {

void RotateLeafColumns(double phi, const std::vector<VariableKind>& kinds, TreemapLeaf* leaf) {
  const std::vector<int>& vars = leaf->variables;
  if (kinds.size() != vars.size() || leaf->a.cols() != static_cast<Eigen::Index>(vars.size())) {
    throw std::invalid_argument("RotateLeaf: one kind per column is needed");
  }
  std::unordered_map<int, Eigen::Index> column;
  for (size_t c = 0; c < vars.size(); ++c) column[vars[c]] = static_cast<Eigen::Index>(c);
  const double cs = std::cos(phi), sn = std::sin(phi);
  for (size_t c = 0; c < vars.size(); ++c) {
    if (kinds[c] == VariableKind::kHeading) {
      leaf->b += phi * leaf->a.col(static_cast<Eigen::Index>(c));
      continue;
    }
    if (kinds[c] != VariableKind::kPositionX) continue;
    const auto y = column.find(vars[c] + 1);
    if (y == column.end() || kinds[static_cast<size_t>(y->second)] != VariableKind::kPositionY) {
      throw std::invalid_argument("RotateLeaf: position " + std::to_string(vars[c]) + " has no y column");
    }
    const Eigen::VectorXd ax = leaf->a.col(static_cast<Eigen::Index>(c));
    const Eigen::VectorXd ay = leaf->a.col(y->second);
    leaf->a.col(static_cast<Eigen::Index>(c)) = cs * ax - sn * ay;
    leaf->a.col(y->second) = sn * ax + cs * ay;
  }
}

double FitRotation(std::span<const Vector2> from, std::span<const Vector2> to) {
  if (from.size() != to.size()) throw std::invalid_argument("FitRotation: point sets differ in size");
  if (from.size() < 2) return 0.0;
  Vector2 cf = Vector2::Zero(), ct = Vector2::Zero();
  for (size_t i = 0; i < from.size(); ++i) cf += from[i], ct += to[i];
  cf /= static_cast<double>(from.size());
  ct /= static_cast<double>(to.size());
  double dot = 0.0, cross = 0.0;
  for (size_t i = 0; i < from.size(); ++i) {
    const Vector2 p = from[i] - cf, q = to[i] - ct;
    dot += p.dot(q);
    cross += p.x() * q.y() - p.y() * q.x();
  }
  return dot == 0.0 && cross == 0.0 ? 0.0 : std::atan2(cross, dot);
}

}  // namespace loopbench
