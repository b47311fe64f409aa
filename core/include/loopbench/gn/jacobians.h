#pragma once

// The gn engine's linearisation of loopbench's two error terms (model/residuals.h), written out for speed:
// the same errors, with analytic Jacobians over the (x, y, theta) coordinates of each pose and (x, y) of
// each point. gn_test checks them against PoseEdgeError/ObservationError and against numeric derivatives.

#include <cmath>

#include "loopbench/geometry/angles.h"
#include "loopbench/geometry/se2.h"

namespace loopbench::gn {

// e = t2v(Z^-1 Xi^-1 Xj). With phi = theta_i + theta_z and d = t_j - t_i:
//   e_t = R(phi)^T d - R_z^T t_z,  e_theta = wrap(theta_j - theta_i - theta_z),
// so J_e_xj = [R(phi)^T 0; 0 1] and J_e_xi = [-R(phi)^T  dR(phi)^T/dphi d; 0 -1].
inline Vector3 LinearizePoseEdge(const SE2& xi, const SE2& xj, const SE2& z, Matrix3* J_e_xi,
                                 Matrix3* J_e_xj) {
  const double phi = xi.theta() + z.theta();
  const double c = std::cos(phi), s = std::sin(phi);
  const double cz = std::cos(z.theta()), sz = std::sin(z.theta());
  const Vector2 d = xj.translation() - xi.translation();
  const Vector2 k(cz * z.x() + sz * z.y(), -sz * z.x() + cz * z.y());  // R_z^T t_z
  const Vector3 e(c * d.x() + s * d.y() - k.x(), -s * d.x() + c * d.y() - k.y(),
                  NormalizeAngle(xj.theta() - xi.theta() - z.theta()));
  *J_e_xj << c, s, 0, -s, c, 0, 0, 0, 1;
  *J_e_xi << -c, -s, -s * d.x() + c * d.y(), s, -c, -c * d.x() - s * d.y(), 0, 0, -1;
  return e;
}

// e = R_i^T (l - t_i) - z. With d = l - t_i: J_e_l = R_i^T and J_e_xi = [-R_i^T  dR_i^T/dtheta d].
inline Vector2 LinearizeObservation(const SE2& xi, const Vector2& l, const Vector2& z, Matrix23* J_e_xi,
                                    Matrix2* J_e_l) {
  const double c = std::cos(xi.theta()), s = std::sin(xi.theta());
  const Vector2 d = l - xi.translation();
  *J_e_l << c, s, -s, c;
  *J_e_xi << -c, -s, -s * d.x() + c * d.y(), s, -c, -c * d.x() - s * d.y();
  return Vector2(c * d.x() + s * d.y() - z.x(), -s * d.x() + c * d.y() - z.y());
}

}  // namespace loopbench::gn
