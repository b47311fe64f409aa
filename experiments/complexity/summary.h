#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>

namespace loopbench::complexity {

// summary.md from complexity.json's content: the worlds, the fitted exponents, and the table beside the
// seed's theoretical complexities.
std::string SummaryMarkdown(const nlohmann::json& result);

}  // namespace loopbench::complexity
