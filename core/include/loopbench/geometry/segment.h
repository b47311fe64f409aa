#pragma once

#include "loopbench/geometry/se2.h"

namespace loopbench {

// A straight piece of wall or path from a to b (metres, world frame): the worlds' plans and the renderer's
// line lists.
struct Segment {
  Vector2 a = Vector2::Zero();
  Vector2 b = Vector2::Zero();
};

}  // namespace loopbench
