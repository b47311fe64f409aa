#pragma once

// Initial estimates for a Problem2D. Each overwrites the estimates of every vertex except the gauge poses
// (Problem2D::GaugePoses), which keep theirs and anchor the result.

#include <string>
#include <string_view>

#include "loopbench/model/problem2d.h"

namespace loopbench {

enum class Initialisation {
  kFile,         // keep the estimates as read
  kOdometry,     // compose the odometry chain (edges between id-neighbours) from the gauge; poses it cannot
                 // reach are composed along a BFS spanning tree; points from their first observation
  kTree,         // BFS spanning tree over pose edges from the gauge, composing measurements; points from
                 // their first observation
  kChordal,      // chordal relaxation: rotations by linear least squares on (cos, sin), projected to SO(2),
                 // then positions (poses and points) by linear least squares with the rotations held
  kIncremental,  // poses in id order, prefixes solved by Gauss-Newton as they grow: needs a solver, so
                 // it lives in loopbench/ceres/incremental_start.h (InitialiseStart); Initialise throws
};

std::string_view ToString(Initialisation init);
// Parses "file", "odometry", "tree", "chordal", "incremental"; returns false on anything else.
bool ParseInitialisation(std::string_view text, Initialisation* init);

// The batch starts. Throws std::invalid_argument for kIncremental (use InitialiseStart).
void Initialise(Initialisation init, Problem2D* problem);

}  // namespace loopbench
