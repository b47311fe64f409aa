#include "loopbench/io/isam.h"

#include <Eigen/Cholesky>
#include <istream>
#include <ostream>
#include <utility>
#include <vector>

#include "io/text_records.h"
#include "loopbench/model/initialise.h"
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

// Some iSAM files write "(x, y, t)" and "{...}"; these characters only separate values.
constexpr std::string_view kIsamPunctuation = "(){},";

// Upper-triangular square-root information R (sxx sxy sxt syy syt stt) -> Omega = R^T R.
Matrix3 SqrtInformation3(const Record& r, std::size_t first) {
  const double sxx = ParseDouble(r, first, "sxx"), sxy = ParseDouble(r, first + 1, "sxy");
  const double sxt = ParseDouble(r, first + 2, "sxt"), syy = ParseDouble(r, first + 3, "syy");
  const double syt = ParseDouble(r, first + 4, "syt"), stt = ParseDouble(r, first + 5, "stt");
  Matrix3 R;
  R << sxx, sxy, sxt, 0.0, syy, syt, 0.0, 0.0, stt;
  return R.transpose() * R;
}

Matrix2 SqrtInformation2(const Record& r, std::size_t first) {
  const double sxx = ParseDouble(r, first, "sxx"), sxy = ParseDouble(r, first + 1, "sxy");
  const double syy = ParseDouble(r, first + 2, "syy");
  Matrix2 R;
  R << sxx, sxy, 0.0, syy;
  return R.transpose() * R;
}

// Upper Cholesky factor U with information = U^T U.
template <int N>
Eigen::Matrix<double, N, N> SqrtOf(const Eigen::Matrix<double, N, N>& information, const Problem2D& problem,
                                   int line) {
  const Eigen::LLT<Eigen::Matrix<double, N, N>> llt(information);
  if (llt.info() != Eigen::Success) {
    throw InputError(problem.source, line, "cannot write iSAM: information matrix is not positive definite");
  }
  return llt.matrixU();
}

}  // namespace

Problem2D ReadIsam(std::istream& in, const std::string& name, const ReadOptions& options,
                   ReadSummary* summary) {
  ReadSummary local;
  ReadSummary& seen = summary != nullptr ? *summary : local;
  seen = ReadSummary{};
  internal::RecordReader reader(in, name, kIsamPunctuation);
  Problem2DBuilder builder(name);
  Record r;
  while (reader.Next(&r)) {
    const std::string& tag = r.tag();
    if (tag == "ODOMETRY" || tag == "EDGE2") {
      ExpectValues(r, 11);
      const VertexId from = ParseId(r, 1, "from id"), to = ParseId(r, 2, "to id");
      const double dx = ParseDouble(r, 3, "dx"), dy = ParseDouble(r, 4, "dy");
      const double dtheta = ParseDouble(r, 5, "dtheta");
      builder.AddEdge(from, to, SE2(dx, dy, dtheta), SqrtInformation3(r, 6), r.line);
    } else if (tag == "LANDMARK") {
      ExpectValues(r, 7);
      const VertexId pose = ParseId(r, 1, "pose id"), point = ParseId(r, 2, "landmark id");
      const double dx = ParseDouble(r, 3, "dx"), dy = ParseDouble(r, 4, "dy");
      builder.AddObservation(pose, point, Vector2(dx, dy), SqrtInformation2(r, 5), r.line);
    } else {
      internal::HandleUnknownTag(r, options, &seen);
    }
  }
  seen.lines = reader.lines();
  BuildOptions build;
  build.create_missing_vertices = true;
  build.shared_id_space = false;
  build.validate = true;
  Problem2D problem = std::move(builder).Build(build);
  Initialise(Initialisation::kOdometry, &problem);
  ValidateChi2(problem);  // at the estimate the file implies (its odometry)
  return problem;
}

Problem2D ReadIsamFile(const std::string& path, const ReadOptions& options, ReadSummary* summary) {
  std::ifstream in = internal::OpenInputFile(path);
  return ReadIsam(in, path, options, summary);
}

void WriteIsam(const Problem2D& problem, std::ostream& out) {
  const std::vector<bool> odometry = problem.OdometryMask();
  for (std::size_t e = 0; e < problem.edges.size(); ++e) {
    const PoseEdge& edge = problem.edges[e];
    const Matrix3 R = SqrtOf<3>(edge.information, problem, edge.line);
    out << (odometry[e] ? "ODOMETRY " : "EDGE2 ") << problem.poses[edge.from].id << ' '
        << problem.poses[edge.to].id << ' ' << FormatDouble(edge.measurement.x()) << ' '
        << FormatDouble(edge.measurement.y()) << ' ' << FormatDouble(edge.measurement.theta());
    for (int row = 0; row < 3; ++row) {
      for (int col = row; col < 3; ++col) out << ' ' << FormatDouble(R(row, col));
    }
    out << '\n';
  }
  for (const Observation& obs : problem.observations) {
    const Matrix2 R = SqrtOf<2>(obs.information, problem, obs.line);
    out << "LANDMARK " << problem.poses[obs.pose].id << ' ' << problem.points[obs.point].id << ' '
        << FormatDouble(obs.measurement.x()) << ' ' << FormatDouble(obs.measurement.y()) << ' '
        << FormatDouble(R(0, 0)) << ' ' << FormatDouble(R(0, 1)) << ' ' << FormatDouble(R(1, 1)) << '\n';
  }
}

void WriteIsamFile(const Problem2D& problem, const std::string& path) {
  internal::WriteOutputFile(path, [&problem](std::ostream& out) { WriteIsam(problem, out); });
}

}  // namespace loopbench
