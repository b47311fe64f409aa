#pragma once

// experiments/treemap_building: the map-quality block of a run (loopbench/experiments/map_quality.h). Each
// variant's map, the exact map after its Gauss-Newton passes, Ceres' best batch solve and dead reckoning are
// judged against the converged optimum of the same data: the excess chi2 over it against the number of
// estimated scalars, and the RMS distance after a rigid alignment to the optimum and to the truth.

#include <nlohmann/json_fwd.hpp>
#include <vector>

#include "variant.h"

namespace loopbench::treemap_building {

// The shared quality table ({"optimum", "rows"}, one row per candidate: "landmarks_only" with every pose
// refitted to the map's landmarks, and "full" for the maps that estimate every pose). Also writes each
// variant's own rows beside dead reckoning's into its record as "quality".
nlohmann::json QualityBlock(const Input& in, const Reference& ref, std::vector<VariantResult>* results);

}  // namespace loopbench::treemap_building
