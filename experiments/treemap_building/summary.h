#pragma once

// experiments/treemap_building: summary.md from the written JSON (building.json and one per variant).

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace loopbench::treemap_building {

std::string SummaryMarkdown(const nlohmann::json& building, const std::vector<nlohmann::json>& variants);

}  // namespace loopbench::treemap_building
