#include "sgd_common.h"

#include <algorithm>

namespace loopbench::sgd_internal {

Vec Gamma(const SgdConstraintStore& store, const std::vector<Vec>& poses) {
  Vec gamma;
  gamma.fill(std::numeric_limits<double>::infinity());
  for (std::int64_t k = 0; k < store.num_constraints(); ++k) {
    const SgdConstraint& c = store.constraint(k);
    const double theta = poses[c.a][2] + c.theta;
    const Vector3 w = WorldInformationDiagonal(store.information(k), std::cos(theta), std::sin(theta));
    for (int j = 0; j < 3; ++j) gamma[j] = std::min(gamma[j], w[j]);
  }
  return gamma;
}

StateBase::StateBase(const SgdOptions& options, SgdConstraintStore* store)
    : options_(options), store_(*store), poses_(store->poses()), engine_(options.seed) {}

}  // namespace loopbench::sgd_internal
