#include "io/toro_isam.h"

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

using internal::Record;

// Some iSAM files write "(x, y, t)" and "{...}"; these characters only separate values.
constexpr std::string_view kIsamPunctuation = "(){},";

// Upper-triangular square-root information R (sxx sxy sxt syy syt stt) -> Omega = R^T R.
Matrix3 SqrtInformation3(const Record& r, std::size_t first) {
  const auto [sxx, sxy, sxt, syy, syt, stt] =
      internal::ParseDoubles(r, first, {"sxx", "sxy", "sxt", "syy", "syt", "stt"});
  Matrix3 R;
  R << sxx, sxy, sxt, 0.0, syy, syt, 0.0, 0.0, stt;
  return R.transpose() * R;
}

Matrix2 SqrtInformation2(const Record& r, std::size_t first) {
  const auto [sxx, sxy, syy] = internal::ParseDoubles(r, first, {"sxx", "sxy", "syy"});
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

Problem2D internal::ReadIsam(std::istream& in, const std::string& name, const ReadOptions& options,
                   ReadSummary* summary) {
  Problem2DBuilder builder =
      internal::ReadRecords(in, name, kIsamPunctuation, summary,
                            [&options](const Record& r, Problem2DBuilder& b, ReadSummary& seen) {
                              const std::string& tag = r.tag();
                              if (tag == "ODOMETRY" || tag == "EDGE2") {
                                internal::AddPoseEdge(r, SqrtInformation3, &b);
                              } else if (tag == "LANDMARK") {
                                internal::AddObservation(r, "landmark id", SqrtInformation2, &b);
                              } else {
                                internal::HandleUnknownTag(r, options, &seen);
                              }
                            });
  BuildOptions build;
  build.create_missing_vertices = true;
  build.shared_id_space = false;
  build.validate = true;
  Problem2D problem = std::move(builder).Build(build);
  Initialise(Initialisation::kOdometry, &problem);
  ValidateChi2(problem);  // at the estimate the file implies (its odometry)
  return problem;
}


void internal::WriteIsam(const Problem2D& problem, std::ostream& out) {
  const std::vector<bool> odometry = problem.OdometryMask();
  for (std::size_t e = 0; e < problem.edges.size(); ++e) {
    const PoseEdge& edge = problem.edges[e];
    const Matrix3 R = SqrtOf<3>(edge.information, problem, edge.line);
    internal::WritePoseEdgeHead(out, odometry[e] ? "ODOMETRY" : "EDGE2", problem, edge);
    internal::WriteUpperTriangle(out, R);
    out << '\n';
  }
  for (const Observation& obs : problem.observations) {
    internal::WriteObservation(out, "LANDMARK", problem, obs, SqrtOf<2>(obs.information, problem, obs.line));
  }
}

}  // namespace loopbench
