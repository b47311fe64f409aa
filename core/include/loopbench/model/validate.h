#pragma once

#include "loopbench/model/problem2d.h"

namespace loopbench {

// Checks a problem and throws InputError (source, line of the offending record, reason) on the first fault:
// at least one pose; finite estimates and measurements; symmetric positive-definite information matrices;
// edges referring to existing, distinct vertices; fixed vertices that exist; every vertex connected to the
// gauge (Problem2D::GaugePoses) through edges and observations.
void Validate(const Problem2D& problem);

// Checks that chi2 at the problem's estimate is finite, as the readers do once the estimate is set (after
// any initialisation a format implies). Throws InputError at the line of the first edge or observation, in
// line order, whose own term or the running total up to it is not finite: a measurement, estimate or
// information too large for double precision (e.g. a measurement of 1e300, or coordinates of 1e155 whose
// squared residual overflows). Large information on a residual of zero is fine.
void ValidateChi2(const Problem2D& problem);

}  // namespace loopbench
