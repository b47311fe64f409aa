#include "loopbench/model/validate.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "loopbench/model/input_error.h"
#include "loopbench/model/residuals.h"

namespace loopbench {
namespace {

template <typename Derived>
bool AllFinite(const Eigen::MatrixBase<Derived>& m) {
  return m.array().isFinite().all();
}

// Symmetric within rounding, and positive definite (Cholesky succeeds with a positive pivot).
template <int N>
std::string InformationFault(const Eigen::Matrix<double, N, N>& info) {
  if (!AllFinite(info)) return "information matrix is not finite";
  const double scale = info.cwiseAbs().maxCoeff();
  if ((info - info.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale)
    return "information matrix is not symmetric";
  Eigen::LLT<Eigen::Matrix<double, N, N>> llt(info);
  if (llt.info() != Eigen::Success || !(llt.matrixL().toDenseMatrix().diagonal().array() > 0.0).all()) {
    return "information matrix is not positive definite";
  }
  return {};
}

// One edge's (index < edges.size()) or observation's chi2 term; what the message says about it is only
// written for the term that fails (formatting every term cost more than reading the file).
struct Chi2Term {
  int line;
  double chi2;
  size_t index;  // edges first, then observations
};

template <int N>
std::string ErrorText(const Eigen::Matrix<double, N, 1>& e) {
  std::string text = "(";
  for (int i = 0; i < N; ++i) {
    char value[32];
    std::snprintf(value, sizeof(value), "%.6g", e[i]);
    text.append(i ? ", " : "").append(value);
  }
  return text + ")";
}

std::vector<Chi2Term> Chi2Terms(const Problem2D& p) {
  std::vector<Chi2Term> terms;
  terms.reserve(p.edges.size() + p.observations.size());
  for (const PoseEdge& e : p.edges) {
    const Vector3 r = PoseEdgeError(p.poses[e.from].estimate, p.poses[e.to].estimate, e.measurement);
    terms.push_back({e.line, r.dot(e.information * r), terms.size()});
  }
  for (const Observation& o : p.observations) {
    const Vector2 r = ObservationError(p.poses[o.pose].estimate, p.points[o.point].estimate, o.measurement);
    terms.push_back({o.line, r.dot(o.information * r), terms.size()});
  }
  const auto by_line = [](const Chi2Term& a, const Chi2Term& b) { return a.line < b.line; };
  if (!std::is_sorted(terms.begin(), terms.end(), by_line))
    std::stable_sort(terms.begin(), terms.end(), by_line);
  return terms;
}

// "edge from pose 0 to pose 1: error (1e+300, 0, 0)"
std::string Describe(const Problem2D& p, size_t index) {
  if (index < p.edges.size()) {
    const PoseEdge& e = p.edges[index];
    const Vector3 r = PoseEdgeError(p.poses[e.from].estimate, p.poses[e.to].estimate, e.measurement);
    return "edge from pose " + std::to_string(p.poses[e.from].id) + " to pose " +
           std::to_string(p.poses[e.to].id) + ": error " + ErrorText<3>(r);
  }
  const Observation& o = p.observations[index - p.edges.size()];
  const Vector2 r = ObservationError(p.poses[o.pose].estimate, p.points[o.point].estimate, o.measurement);
  return "observation of point " + std::to_string(p.points[o.point].id) + " from pose " +
         std::to_string(p.poses[o.pose].id) + ": error " + ErrorText<2>(r);
}

}  // namespace

void ValidateChi2(const Problem2D& p) {
  double total = 0.0;
  for (const Chi2Term& t : Chi2Terms(p)) {
    if (!std::isfinite(t.chi2)) {
      throw InputError(p.source, t.line,
                       "chi2 at the file's estimate is not finite (" + Describe(p, t.index) +
                           "): values this large overflow double precision");
    }
    total += t.chi2;
    if (!std::isfinite(total)) {
      throw InputError(p.source, t.line,
                       "chi2 at the file's estimate overflows at this record (" + Describe(p, t.index) +
                           "): values this large overflow double precision");
    }
  }
}

void Validate(const Problem2D& p) {
  const std::string& src = p.source;
  if (p.poses.empty()) throw InputError(src, 0, "the problem has no poses");
  for (const PoseVertex& v : p.poses) {
    if (!AllFinite(Vector3(v.estimate.x(), v.estimate.y(), v.estimate.theta()))) {
      throw InputError(src, v.line, "pose " + std::to_string(v.id) + " estimate is not finite");
    }
  }
  for (const PointVertex& v : p.points) {
    if (!AllFinite(v.estimate))
      throw InputError(src, v.line, "point " + std::to_string(v.id) + " estimate is not finite");
  }
  const int np = static_cast<int>(p.poses.size()), nl = static_cast<int>(p.points.size());
  for (const PoseEdge& e : p.edges) {
    if (e.from < 0 || e.from >= np || e.to < 0 || e.to >= np)
      throw InputError(src, e.line, "edge refers to a missing pose");
    if (e.from == e.to)
      throw InputError(src, e.line,
                       "edge connects pose " + std::to_string(p.poses[e.from].id) + " to itself");
    const SE2& z = e.measurement;
    if (!AllFinite(Vector3(z.x(), z.y(), z.theta())))
      throw InputError(src, e.line, "edge measurement is not finite");
    if (std::string fault = InformationFault<3>(e.information); !fault.empty())
      throw InputError(src, e.line, fault);
  }
  for (const Observation& o : p.observations) {
    if (o.pose < 0 || o.pose >= np || o.point < 0 || o.point >= nl) {
      throw InputError(src, o.line, "observation refers to a missing vertex");
    }
    if (!AllFinite(o.measurement)) throw InputError(src, o.line, "observation measurement is not finite");
    if (std::string fault = InformationFault<2>(o.information); !fault.empty())
      throw InputError(src, o.line, fault);
  }
  for (int i : p.fixed_poses) {
    if (i < 0 || i >= np) throw InputError(src, 0, "a fixed pose index is out of range");
  }
  for (int i : p.fixed_points) {
    if (i < 0 || i >= nl) throw InputError(src, 0, "a fixed point index is out of range");
  }

  // Connectivity: breadth-first from the gauge over edges and observations. Vertices 0..np-1 are poses,
  // np.. are points. The neighbours of v are neighbours[start[v] .. start[v + 1]) (one array, not a vector
  // per vertex: this runs on every file read).
  const int nv = np + nl;
  std::vector<std::pair<int, int>> links;
  links.reserve(p.edges.size() + p.observations.size());
  for (const PoseEdge& e : p.edges) links.emplace_back(e.from, e.to);
  for (const Observation& o : p.observations) links.emplace_back(o.pose, np + o.point);
  std::vector<int> start(nv + 1, 0), neighbours(2 * links.size());
  for (const auto& [a, b] : links) ++start[a + 1], ++start[b + 1];
  for (int v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (const auto& [a, b] : links) neighbours[fill[a]++] = b, neighbours[fill[b]++] = a;
  std::vector<char> seen(nv, 0);
  std::vector<int> queue;  // visited in order from `next`
  queue.reserve(nv);
  for (int g : p.GaugePoses()) queue.push_back(g);
  for (int g : p.fixed_points) queue.push_back(np + g);
  for (int g : queue) seen[g] = 1;
  for (std::size_t next = 0; next < queue.size(); ++next) {
    const int v = queue[next];
    for (int k = start[v]; k < start[v + 1]; ++k) {
      if (const int w = neighbours[k]; !seen[w]) {
        seen[w] = 1;
        queue.push_back(w);
      }
    }
  }
  const std::vector<int> gauge = p.GaugePoses();
  const std::string anchor = gauge.empty()
                                 ? std::string("the fixed points")
                                 : "the anchor (pose " + std::to_string(p.poses[gauge.front()].id) + ")";
  for (int v = 0; v < np + nl; ++v) {
    if (seen[v]) continue;
    const bool is_pose = v < np;
    const VertexId id = is_pose ? p.poses[v].id : p.points[v - np].id;
    const int line = is_pose ? p.poses[v].line : p.points[v - np].line;
    throw InputError(
        src, line,
        std::string(is_pose ? "pose " : "point ") + std::to_string(id) + " is not connected to " + anchor);
  }
}

}  // namespace loopbench
