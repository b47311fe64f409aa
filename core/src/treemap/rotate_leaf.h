#pragma once

// Exact rotation of a leaf made of relative measurements (docs/treemap.md §1.11, "exact rotation"): such a
// leaf's nonlinear cost is unchanged when every variable moves by one rigid motion of the plane, so its
// linear factor ||A x - b||^2, linearised at x0, becomes the factor linearised at the rotated x0 by a change
// of columns alone. Translations need nothing (they are in A's null space).

#include <span>
#include <vector>

#include "loopbench/geometry/se2.h"
#include "loopbench/treemap/backend.h"

namespace loopbench {

// What a scalar variable of the 2-D driver is. A position is two consecutive ids, x then y.
enum class VariableKind { kPositionX, kPositionY, kHeading };

// Re-expresses the leaf's rows so that f'(x) = f(R(-phi) x): each position pair's columns times R(-phi), and
// b plus phi times the heading columns. kind(id) must name each of leaf->variables; a position's x and y must
// both be in the leaf. Throws std::invalid_argument otherwise.
template <typename KindOf>
void RotateLeaf(double phi, const KindOf& kind, TreemapLeaf* leaf);

// The rotation (radians, in (-pi, pi]) that best maps `from` onto `to` in the least-squares sense, each
// point set about its own centroid (2-D Procrustes). 0 for fewer than two points or coincident ones.
double FitRotation(std::span<const Vector2> from, std::span<const Vector2> to);

// The non-template part of RotateLeaf: kinds[c] is the kind of leaf->variables[c].
void RotateLeafColumns(double phi, const std::vector<VariableKind>& kinds, TreemapLeaf* leaf);

template <typename KindOf>
void RotateLeaf(double phi, const KindOf& kind, TreemapLeaf* leaf) {
  std::vector<VariableKind> kinds;
  kinds.reserve(leaf->variables.size());
  for (int v : leaf->variables) kinds.push_back(kind(v));
  RotateLeafColumns(phi, kinds, leaf);
}

}  // namespace loopbench
