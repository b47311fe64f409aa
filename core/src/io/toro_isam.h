#pragma once

// The TORO and iSAM readers and writers behind ReadProblem and WriteProblem (loopbench/io/format.h).

#include <iosfwd>
#include <string>

#include "loopbench/io/read_options.h"
#include "loopbench/model/problem2d.h"

namespace loopbench::internal {

// TORO 2-D text format (openslam_toro posegraph2.cpp), poses only:
//   VERTEX2 id x y theta                                     (alias VERTEX)
//   EDGE2   i j dx dy dtheta  I_xx I_xy I_yy I_tt I_xt I_yt  (alias EDGE)  -- NOT g2o's order
// The information maps to [v0 v1 v4; v1 v2 v5; v4 v5 v3].
Problem2D ReadToro(std::istream& in, const std::string& name, const ReadOptions& options, ReadSummary* summary);
// Throws InputError when the problem has landmarks (TORO holds poses only). TORO has no FIX record: fixed
// poses are not written, so the file's gauge is the lowest-id pose when read back.
void WriteToro(const Problem2D& problem, std::ostream& out);

// iSAM 2-D text format (iSAM data/README): no vertex records.
//   ODOMETRY i j dx dy dtheta  sxx sxy sxt syy syt stt   upper-triangular square-root information R,
//   EDGE2    i j ...same...                                Omega = R^T R, over (x, y, theta)
//   LANDMARK i l dx dy         sxx sxy syy                 landmark l seen from pose i, in i's frame
// Landmark ids are numbered apart from pose ids. Poses are initialised from odometry
// (Initialisation::kOdometry), points from their first observation.
Problem2D ReadIsam(std::istream& in, const std::string& name, const ReadOptions& options, ReadSummary* summary);
// Writes id-neighbour constraints as ODOMETRY and the rest as EDGE2, information as its Cholesky factor.
// Vertex estimates and fixed vertices are not written (the format has no records for them). Throws
// InputError when an information matrix is not positive definite.
void WriteIsam(const Problem2D& problem, std::ostream& out);

}  // namespace loopbench::internal
