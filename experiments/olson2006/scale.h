#pragma once

// Part (3) of the olson2006 experiment, the seed's scale claim (Olson, Leonard & Teller: 1 M poses, 2 M
// constraints in 176 MB): a Manhattan world of Options::scale_poses streamed straight into SGD's constraint
// store (sim/manhattan.h, sgd/constraint_store.h), then Options::scale_iterations SGD passes timed. Writes
// out_dir/scale.json: seconds per iteration, the SGD state's bytes from its sizes and the whole process's
// peak RSS; appends one line to the summary.

#include <filesystem>
#include <sstream>

#include "olson2006.h"

namespace loopbench::olson2006 {

void ScalePart(const Options& options, const std::filesystem::path& dir, std::ostringstream& md);

}  // namespace loopbench::olson2006
