#pragma once

// The Markdown summary of an olson2007 result (the JSON Run writes): one line per method, then each online
// method's checkpoints.

#include <nlohmann/json_fwd.hpp>
#include <string>

namespace loopbench::olson2007 {

std::string Summary(const nlohmann::json& result);

}  // namespace loopbench::olson2007
