#pragma once

// What the comparison (olson2006.cc) and the state-space study (state_space.cc) both report of a chi2
// trace: when it first reaches 10x, 2x and 1.1x chi2*, as JSON and as the summary tables' cells.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "loopbench/model/iterative.h"

namespace loopbench::olson2006 {

// {"10x": {"seconds", "iteration"} of the first trace point with chi2 <= 10 chi2_star (null when none),
// "2x": ..., "1.1x": ...}.
nlohmann::json TimesToLevels(const std::vector<TracePoint>& trace, double chi2_star);

// The three levels of TimesToLevels as Markdown cells, "<seconds> s (<iteration>) | ... | ...", seconds to
// three significant digits, "—" for a level not reached.
std::string LevelCells(const nlohmann::json& time_to_level);

}  // namespace loopbench::olson2006
