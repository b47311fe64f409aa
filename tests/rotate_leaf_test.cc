// Rotating a leaf of relative measurements must equal linearising its measurements at the rotated point.

#include "treemap/rotate_leaf.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "loopbench/treemap/linearize.h"

namespace loopbench {
namespace {

// About the origin: the position rotated, the heading plus phi.
SE2 Rotated(const SE2& x, double phi) { return SE2(0, 0, phi) * x; }
Vector2 Rotated(const Vector2& p, double phi) { return TransformPoint(SE2(0, 0, phi), p); }

// Variables: pose 0 at ids 0-2, pose 1 at 3-5, landmark at 6-7.
VariableKind Kind(int v) {
  if (v == 6) return VariableKind::kPositionX;
  if (v == 7) return VariableKind::kPositionY;
  const int c = v % 3;
  return c == 0 ? VariableKind::kPositionX : c == 1 ? VariableKind::kPositionY : VariableKind::kHeading;
}

TreemapLeaf Leaf(const SE2& x0, const SE2& x1, const Vector2& l) {
  Matrix3 edge_info;
  edge_info << 40, 3, 1, 3, 25, 2, 1, 2, 90;
  Matrix2 obs_info;
  obs_info << 30, 4, 4, 12;
  LeafBuilder builder;
  builder.Add({0, 1, 2, 3, 4, 5}, LinearizePoseEdge(x0, x1, SE2(1.0, 0.2, 0.3), edge_info));
  builder.Add({3, 4, 5, 6, 7}, LinearizeObservation(x1, l, Vector2(2.1, -0.4), obs_info));
  builder.Add({0, 1, 2, 6, 7}, LinearizeObservation(x0, l, Vector2(3.0, 0.5), obs_info));
  return builder.Build();
}

TEST(RotateLeaf, EqualsTheLeafLinearisedAtTheRotatedPoint) {
  // Linearisation points away from the measurements, so the rows are not at a minimum.
  const SE2 x0(0.4, -1.2, 0.7), x1(1.6, -0.5, 1.15);
  const Vector2 l(2.0, 1.9);
  for (double phi : {0.3, -1.1, 2.9}) {
    TreemapLeaf rotated = Leaf(x0, x1, l);
    RotateLeaf(phi, Kind, &rotated);
    const TreemapLeaf expected = Leaf(Rotated(x0, phi), Rotated(x1, phi), Rotated(l, phi));
    ASSERT_EQ(rotated.variables, expected.variables);
    EXPECT_LT((rotated.a - expected.a).cwiseAbs().maxCoeff(), 1e-12) << phi;
    EXPECT_LT((rotated.b - expected.b).cwiseAbs().maxCoeff(), 1e-12) << phi;
  }
}

TEST(RotateLeaf, LeavesTheCostOfTheRotatedPointUnchanged) {
  const SE2 x0(0.4, -1.2, 0.7), x1(1.6, -0.5, 1.15);
  const Vector2 l(2.0, 1.9);
  const TreemapLeaf leaf = Leaf(x0, x1, l);
  TreemapLeaf rotated = leaf;
  const double phi = 0.8;
  RotateLeaf(phi, Kind, &rotated);
  // Any point x: the rotated factor at R(phi) x equals the original at x (translation-free check).
  Eigen::VectorXd x(8), rx(8);
  x << 0.1, 0.2, 0.3, 1.0, -0.4, 0.9, 2.5, 1.0;
  const SE2 p0 = Rotated(SE2(x(0), x(1), x(2)), phi), p1 = Rotated(SE2(x(3), x(4), x(5)), phi);
  const Vector2 q = Rotated(Vector2(x(6), x(7)), phi);
  rx << p0.x(), p0.y(), x(2) + phi, p1.x(), p1.y(), x(5) + phi, q.x(), q.y();
  EXPECT_NEAR((rotated.a * rx - rotated.b).squaredNorm(), (leaf.a * x - leaf.b).squaredNorm(), 1e-9);
}

TEST(RotateLeaf, RejectsAPositionWithoutItsY) {
  TreemapLeaf leaf;
  leaf.variables = {6};
  leaf.a = Eigen::MatrixXd::Ones(1, 1);
  leaf.b = Eigen::VectorXd::Zero(1);
  EXPECT_THROW(RotateLeaf(0.1, Kind, &leaf), std::invalid_argument);
}

TEST(FitRotation, RecoversARigidMotion) {
  std::vector<Vector2> from = {{0, 0}, {1, 0}, {3, 2}, {-1, 4}}, to;
  const SE2 t(5.0, -2.0, -2.5);
  for (const Vector2& p : from) to.push_back(TransformPoint(t, p));
  EXPECT_NEAR(FitRotation(from, to), -2.5, 1e-12);
  EXPECT_EQ(FitRotation(std::vector<Vector2>{{1, 1}}, std::vector<Vector2>{{2, 2}}), 0.0);
}

}  // namespace
}  // namespace loopbench
