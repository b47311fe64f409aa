#pragma once

#include <string>

#include "loopbench/io/format.h"

namespace loopbench::cli {

// Reads `path` in `format` ("auto" detects it from the first record).
Problem2D ReadInput(const std::string& path, const std::string& format, bool strict, ReadSummary* summary,
                    FileFormat* detected = nullptr);

// Writes `text` to `path`, or to stdout when path is empty; throws InputError when it cannot.
void WriteText(const std::string& path, const std::string& text);

}  // namespace loopbench::cli
