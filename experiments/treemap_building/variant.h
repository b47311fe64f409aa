#pragma once

// experiments/treemap_building: one variant's runs and its record (the internals behind Run()).

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "loopbench/model/problem2d.h"
#include "loopbench/plots/floor_plan.h"
#include "loopbench/treemap/slam2d_driver.h"
#include "treemap_building.h"

namespace loopbench::treemap_building {

struct Input {
  std::string name;
  Problem2D problem;
  std::vector<SE2> true_poses;  // by index; empty without a truth
  std::vector<Vector2> true_landmarks;
  std::optional<std::uint64_t> seed;
  std::string path;
  nlohmann::json world_stats;     // BuildingStats when generated
  std::optional<FloorPlan> plan;  // drawn under the frames
  nlohmann::json provenance;      // also in the frames' text chunks
};

struct VariantSpec {
  const char* name;
  bool keep_poses;
  bool sparsify;
  bool filter_revisits;
  const char* description;
};

inline constexpr VariantSpec kVariants[] = {
    {"exact", true, false, false, "every pose kept (nothing marginalisable, so no joins), no sparsification"},
    {"default", false, false, false, "old poses marginalised by joins (the 2DL driver), no sparsification"},
    {"sparsified", false, true, false,
     "old poses marginalised by joins, pose sparsification (docs/treemap.md §1.10)"},
    {"revisits", false, true, true,
     "sparsified, and revisits filtered to keep the map's couplings (docs/treemap.md §1.9)"}};

// Ceres' nonlinear optimum of the same data, shared by the variants (the truth is in Input).
struct Reference {
  bool has_optimum = false;
  double chi2_star = 0;
  std::vector<SE2> optimum_poses;
  std::vector<Vector2> optimum_landmarks;
};

struct VariantResult {
  nlohmann::json record;
  bool keeps_poses = false;  // every pose estimated to the end (no pose dropped)
  std::vector<SE2> poses;    // dropped poses: their estimate when dropped
  std::vector<Vector2> landmarks;
  double chi2_given_landmarks = -1;
  // After the exact variant's Gauss-Newton passes (Options::exact_relinearizations); empty otherwise.
  std::vector<SE2> relinearized_poses;
  std::vector<Vector2> relinearized_landmarks;
};

// Progress on stderr, only when it is a terminal and CI is unset.

// The instrumented run (tree statistics per step), options.repetitions timed runs, then the accuracy
// comparisons on the last run's final map.
VariantResult RunVariant(const VariantSpec& v, const Input& in, const std::vector<Step>& steps,
                         const Reference& ref, const Options& o);

}  // namespace loopbench::treemap_building
