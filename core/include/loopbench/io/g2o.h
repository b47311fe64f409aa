#pragma once

// g2o 2-D text format (g2o/types/slam2d):
//   VERTEX_SE2  id x y theta
//   VERTEX_XY   id x y
//   EDGE_SE2    i j dx dy dtheta  I11 I12 I13 I22 I23 I33   information, row-major upper triangle over (x, y, theta)
//   EDGE_SE2_XY i l dx dy         I11 I12 I22
//   FIX         id [id ...]
// Lines starting with '#' are comments; unknown tags are skipped and counted (an error with strict).
// A file with no VERTEX_SE2 / VERTEX_XY record (as SE-Sync publishes them) gets its vertices from the edges'
// ids: the anchor (FIX'd poses, else the lowest id) at the identity, the other poses composed along the BFS
// spanning tree of EDGE_SE2 records (all must be reached), points from their first observation.

#include <iosfwd>
#include <string>

#include "loopbench/io/read_options.h"
#include "loopbench/model/problem2d.h"

namespace loopbench {

// Throws InputError (file:line: reason) on any malformed record or invalid problem.
Problem2D ReadG2o(std::istream& in, const std::string& name, const ReadOptions& options = {},
                  ReadSummary* summary = nullptr);
Problem2D ReadG2oFile(const std::string& path, const ReadOptions& options = {}, ReadSummary* summary = nullptr);

// Writes every number in its shortest round-trip form (std::to_chars; at most 17 significant digits) so
// the file reads back bit for bit; theta is written as stored (not wrapped). Throws InputError if the problem
// cannot be expressed in g2o (pose and point ids colliding in one id space).
void WriteG2o(const Problem2D& problem, std::ostream& out);
void WriteG2oFile(const Problem2D& problem, const std::string& path);

}  // namespace loopbench
