#include "io/toro_isam.h"

#include <istream>
#include <ostream>
#include <utility>

#include "io/text_records.h"
#include "loopbench/model/input_error.h"
#include "loopbench/model/problem2d_builder.h"
#include "loopbench/model/validate.h"

namespace loopbench {
namespace {

using internal::FormatDouble;
using internal::Record;

// TORO order I_xx I_xy I_yy I_tt I_xt I_yt (GTSAM dataset.cpp).
Matrix3 ToroInformation(const Record& r, std::size_t first) {
  const Matrix3 info = internal::ParseSymmetric<3>(
      r, first,
      {{"I_xx", 0, 0}, {"I_xy", 0, 1}, {"I_yy", 1, 1}, {"I_tt", 2, 2}, {"I_xt", 0, 2}, {"I_yt", 1, 2}});
  // GTSAM's sanity check: a zero on the diagonal usually means the file is in g2o order.
  if (info(0, 0) == 0.0 || info(1, 1) == 0.0 || info(2, 2) == 0.0) {
    r.Fail(r.tag() + ": information diagonal is zero (I_xx=" + FormatDouble(info(0, 0)) +
           " I_yy=" + FormatDouble(info(1, 1)) + " I_tt=" + FormatDouble(info(2, 2)) +
           "); the file may be in g2o order (I11 I12 I13 I22 I23 I33) instead of TORO order "
           "(I_xx I_xy I_yy I_tt I_xt I_yt)");
  }
  return info;
}

}  // namespace

Problem2D internal::ReadToro(std::istream& in, const std::string& name, const ReadOptions& options,
                   ReadSummary* summary) {
  Problem2DBuilder builder = internal::ReadRecords(
      in, name, {}, summary, [&options](const Record& r, Problem2DBuilder& b, ReadSummary& seen) {
        const std::string& tag = r.tag();
        if (tag == "VERTEX2" || tag == "VERTEX") {
          internal::AddPoseVertex(r, &b);
        } else if (tag == "EDGE2" || tag == "EDGE") {
          internal::AddPoseEdge(r, ToroInformation, &b);
        } else if (tag == "EQUIV") {
          internal::HandleUnknownTag(r, options, &seen, "TORO vertex merging");
        } else if (tag == "FIX") {
          internal::HandleUnknownTag(r, options, &seen,
                                     "a fixed vertex; a TORO file's gauge is its lowest-id pose");
        } else {
          internal::HandleUnknownTag(r, options, &seen);
        }
      });
  Problem2D problem = std::move(builder).Build();
  ValidateChi2(problem);
  return problem;
}


void internal::WriteToro(const Problem2D& problem, std::ostream& out) {
  if (!problem.points.empty()) {
    throw InputError(problem.source, 0,
                     "cannot write TORO: the problem has " + std::to_string(problem.points.size()) +
                         " landmarks and TORO holds poses only");
  }
  for (const PoseVertex& pose : problem.poses) internal::WritePoseVertex(out, "VERTEX2", pose);
  for (const PoseEdge& edge : problem.edges) {
    const Matrix3& I = edge.information;
    internal::WritePoseEdgeHead(out, "EDGE2", problem, edge);
    out << ' ' << FormatDouble(I(0, 0)) << ' ' << FormatDouble(I(0, 1)) << ' ' << FormatDouble(I(1, 1)) << ' '
        << FormatDouble(I(2, 2)) << ' ' << FormatDouble(I(0, 2)) << ' ' << FormatDouble(I(1, 2)) << '\n';
  }
}

}  // namespace loopbench
