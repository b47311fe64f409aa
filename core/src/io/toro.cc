#include "loopbench/io/toro.h"

#include <istream>
#include <ostream>
#include <utility>

#include "io/text_records.h"
#include "loopbench/model/input_error.h"
#include "loopbench/model/problem2d_builder.h"
#include "loopbench/model/validate.h"

namespace loopbench {
namespace {

using internal::ExpectValues;
using internal::FormatDouble;
using internal::ParseDouble;
using internal::ParseId;
using internal::Record;

// TORO order I_xx I_xy I_yy I_tt I_xt I_yt -> [v0 v1 v4; v1 v2 v5; v4 v5 v3] (GTSAM dataset.cpp).
Matrix3 ToroInformation(const Record& r, std::size_t first) {
  const double xx = ParseDouble(r, first, "I_xx"), xy = ParseDouble(r, first + 1, "I_xy");
  const double yy = ParseDouble(r, first + 2, "I_yy"), tt = ParseDouble(r, first + 3, "I_tt");
  const double xt = ParseDouble(r, first + 4, "I_xt"), yt = ParseDouble(r, first + 5, "I_yt");
  // GTSAM's sanity check: a zero on the diagonal usually means the file is in g2o order.
  if (xx == 0.0 || yy == 0.0 || tt == 0.0) {
    r.Fail(r.tag() + ": information diagonal is zero (I_xx=" + FormatDouble(xx) +
           " I_yy=" + FormatDouble(yy) + " I_tt=" + FormatDouble(tt) +
           "); the file may be in g2o order (I11 I12 I13 I22 I23 I33) instead of TORO order "
           "(I_xx I_xy I_yy I_tt I_xt I_yt)");
  }
  Matrix3 info;
  info << xx, xy, xt, xy, yy, yt, xt, yt, tt;
  return info;
}

}  // namespace

Problem2D ReadToro(std::istream& in, const std::string& name, const ReadOptions& options,
                   ReadSummary* summary) {
  ReadSummary local;
  ReadSummary& seen = summary != nullptr ? *summary : local;
  seen = ReadSummary{};
  internal::RecordReader reader(in, name);
  Problem2DBuilder builder(name);
  Record r;
  while (reader.Next(&r)) {
    const std::string& tag = r.tag();
    if (tag == "VERTEX2" || tag == "VERTEX") {
      ExpectValues(r, 4);
      const VertexId id = ParseId(r, 1, "id");
      const double x = ParseDouble(r, 2, "x"), y = ParseDouble(r, 3, "y"), theta = ParseDouble(r, 4, "theta");
      builder.AddPose(id, SE2(x, y, theta), r.line);
    } else if (tag == "EDGE2" || tag == "EDGE") {
      ExpectValues(r, 11);
      const VertexId from = ParseId(r, 1, "from id"), to = ParseId(r, 2, "to id");
      const double dx = ParseDouble(r, 3, "dx"), dy = ParseDouble(r, 4, "dy");
      const double dtheta = ParseDouble(r, 5, "dtheta");
      builder.AddEdge(from, to, SE2(dx, dy, dtheta), ToroInformation(r, 6), r.line);
    } else if (tag == "EQUIV") {
      internal::HandleUnknownTag(r, options, &seen, "TORO vertex merging");
    } else if (tag == "FIX") {
      internal::HandleUnknownTag(r, options, &seen,
                                 "a fixed vertex; a TORO file's gauge is its lowest-id pose");
    } else {
      internal::HandleUnknownTag(r, options, &seen);
    }
  }
  seen.lines = reader.lines();
  Problem2D problem = std::move(builder).Build();
  ValidateChi2(problem);
  return problem;
}

Problem2D ReadToroFile(const std::string& path, const ReadOptions& options, ReadSummary* summary) {
  std::ifstream in = internal::OpenInputFile(path);
  return ReadToro(in, path, options, summary);
}

void WriteToro(const Problem2D& problem, std::ostream& out) {
  if (!problem.points.empty()) {
    throw InputError(problem.source, 0,
                     "cannot write TORO: the problem has " + std::to_string(problem.points.size()) +
                         " landmarks and TORO holds poses only");
  }
  for (const PoseVertex& pose : problem.poses) {
    out << "VERTEX2 " << pose.id << ' ' << FormatDouble(pose.estimate.x()) << ' '
        << FormatDouble(pose.estimate.y()) << ' ' << FormatDouble(pose.estimate.theta()) << '\n';
  }
  for (const PoseEdge& edge : problem.edges) {
    const Matrix3& I = edge.information;
    out << "EDGE2 " << problem.poses[edge.from].id << ' ' << problem.poses[edge.to].id << ' '
        << FormatDouble(edge.measurement.x()) << ' ' << FormatDouble(edge.measurement.y()) << ' '
        << FormatDouble(edge.measurement.theta()) << ' ' << FormatDouble(I(0, 0)) << ' '
        << FormatDouble(I(0, 1)) << ' ' << FormatDouble(I(1, 1)) << ' ' << FormatDouble(I(2, 2)) << ' '
        << FormatDouble(I(0, 2)) << ' ' << FormatDouble(I(1, 2)) << '\n';
  }
}

void WriteToroFile(const Problem2D& problem, const std::string& path) {
  internal::WriteOutputFile(path, [&problem](std::ostream& out) { WriteToro(problem, out); });
}

}  // namespace loopbench
