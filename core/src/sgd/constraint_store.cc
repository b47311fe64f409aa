#include "loopbench/sgd/constraint_store.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

#include "loopbench/model/residuals.h"

namespace loopbench {
namespace {

template <typename T>
std::size_t CapacityBytes(const std::vector<T>& v) {
  return v.capacity() * sizeof(T);
}

std::string ConstraintName(std::int64_t index, int from, int to) {
  return "SgdConstraintStore: constraint " + std::to_string(index) + " (" + std::to_string(from) + " -> " +
         std::to_string(to) + ")";
}

}  // namespace

void SgdConstraintStore::Reserve(int poses, std::int64_t constraints) {
  if (poses < 0 || constraints < 0) throw std::invalid_argument("SgdConstraintStore: negative capacity");
  poses_.reserve(static_cast<size_t>(poses));
  constraints_.reserve(static_cast<size_t>(constraints));
  reserved_constraints_ = constraints;
  if (!index_.empty()) index_.reserve(static_cast<size_t>(constraints));
}

int SgdConstraintStore::AddPose(const SE2& estimate) {
  if (!std::isfinite(estimate.x()) || !std::isfinite(estimate.y()) || !std::isfinite(estimate.theta())) {
    throw std::invalid_argument("SgdConstraintStore: pose " + std::to_string(poses_.size()) +
                                " estimate is not finite");
  }
  if (poses_.size() >= static_cast<size_t>(INT32_MAX))
    throw std::invalid_argument("SgdConstraintStore: too many poses");
  poses_.push_back({estimate.x(), estimate.y(), estimate.theta()});
  return static_cast<int>(poses_.size()) - 1;
}

void SgdConstraintStore::AddConstraint(int from, int to, const SE2& z, const Matrix3& information) {
  const std::int64_t k = num_constraints();
  const int n = num_poses();
  for (int id : {from, to}) {
    if (id < 0 || id >= n) {
      throw std::invalid_argument(ConstraintName(k, from, to) + ": pose " + std::to_string(id) +
                                  " is unknown (the store has " + std::to_string(n) + " poses, 0.." +
                                  std::to_string(n - 1) + ")");
    }
  }
  if (from == to) throw std::invalid_argument(ConstraintName(k, from, to) + ": joins a pose to itself");
  if (!std::isfinite(z.x()) || !std::isfinite(z.y()) || !std::isfinite(z.theta()))
    throw std::invalid_argument(ConstraintName(k, from, to) + ": measurement is not finite");
  if (!information.allFinite())
    throw std::invalid_argument(ConstraintName(k, from, to) + ": information is not finite");
  if (from < to) {
    constraints_.push_back({z.x(), z.y(), z.theta(), from, to});
    InformationIndex(information);
  } else {
    // Written the other way round: z' = z^-1 with information Ad(z')^T Omega Ad(z') (geometry/se2.h).
    const SE2 inverse = Inverse(z);
    constraints_.push_back({inverse.x(), inverse.y(), inverse.theta(), to, from});
    InformationIndex(Adjoint(inverse).transpose() * information * Adjoint(inverse));
    ++inverted_;
  }
}

// Records the matrix of the constraint just appended.
std::uint32_t SgdConstraintStore::InformationIndex(const Matrix3& information) {
  Key key;
  for (int i = 0; i < 9; ++i) std::memcpy(&key[i], information.data() + i, sizeof(double));
  std::uint32_t index = 0;
  if (const auto it = lookup_.find(key); it != lookup_.end()) {
    index = it->second;
  } else {
    if (table_.size() >= UINT32_MAX) throw std::invalid_argument("SgdConstraintStore: too many matrices");
    index = static_cast<std::uint32_t>(table_.size());
    table_.push_back(information);
    lookup_.emplace(key, index);
  }
  if (index_.empty() && table_.size() > 1) {  // the second matrix: every earlier constraint has the first
    index_.reserve(std::max<size_t>(static_cast<size_t>(reserved_constraints_), constraints_.size()));
    index_.assign(constraints_.size() - 1, 0);
  }
  if (!index_.empty() || table_.size() > 1) index_.push_back(index);
  return index;
}

SgdConstraintStore SgdConstraintStore::FromProblem(const Problem2D& problem, std::vector<int>* by_rank) {
  if (!problem.points.empty()) throw std::invalid_argument("SgdConstraintStore: pose graphs only");
  std::vector<int> order = problem.PosesById();
  std::vector<int> rank(order.size());
  for (int r = 0; r < static_cast<int>(order.size()); ++r) rank[order[r]] = r;
  SgdConstraintStore store;
  store.Reserve(static_cast<int>(order.size()), static_cast<std::int64_t>(problem.edges.size()));
  for (int index : order) store.AddPose(problem.poses[index].estimate);
  for (const PoseEdge& e : problem.edges)
    store.AddConstraint(rank[e.from], rank[e.to], e.measurement, e.information);
  if (by_rank) *by_rank = std::move(order);
  return store;
}

std::size_t SgdConstraintStore::Bytes() const {
  // A std::map node: the key and value plus three pointers and a colour, rounded up by the allocator.
  constexpr std::size_t kMapNode = sizeof(Key) + sizeof(std::uint32_t) + 4 * sizeof(void*);
  return CapacityBytes(poses_) + CapacityBytes(constraints_) + CapacityBytes(table_) + CapacityBytes(index_) +
         lookup_.size() * kMapNode;
}

bool SgdConstraintStore::operator==(const SgdConstraintStore& other) const {
  auto same_bytes = [](const auto& x, const auto& y) {
    return x.size() == y.size() &&
           (x.empty() || std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0);
  };
  return same_bytes(poses_, other.poses_) && same_bytes(constraints_, other.constraints_) &&
         same_bytes(table_, other.table_) && same_bytes(index_, other.index_) && inverted_ == other.inverted_;
}

double Chi2(const SgdConstraintStore& store) {
  double chi2 = 0.0;
  const std::vector<SgdConstraintStore::Vec>& p = store.poses();
  for (std::int64_t k = 0; k < store.num_constraints(); ++k) {
    const SgdConstraint& c = store.constraint(k);
    const Vector3 e = PoseEdgeError(SE2(p[c.a][0], p[c.a][1], p[c.a][2]),
                                    SE2(p[c.b][0], p[c.b][1], p[c.b][2]), SE2(c.x, c.y, c.theta));
    chi2 += e.dot(store.information(k) * e);
  }
  return chi2;
}

}  // namespace loopbench
