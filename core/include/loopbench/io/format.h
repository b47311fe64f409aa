#pragma once

#include <iosfwd>
#include <string>
#include <string_view>

#include "loopbench/io/read_options.h"
#include "loopbench/model/problem2d.h"

namespace loopbench {

// g2o (VERTEX_SE2, EDGE_SE2, EDGE_SE2_XY; io/g2o.h), TORO 2-D (VERTEX2, EDGE2; poses only, information in
// TORO's own order) and iSAM 2-D (ODOMETRY, EDGE2, LANDMARK; square-root information, no vertex records).
enum class FileFormat { kG2o, kToro, kIsam };

std::string_view ToString(FileFormat format);
bool ParseFileFormat(std::string_view text, FileFormat* format);

// Guesses the format from the first record tag of the file (VERTEX_SE2/EDGE_SE2... -> g2o,
// VERTEX2/EDGE2/VERTEX/EDGE -> TORO, ODOMETRY/LANDMARK -> iSAM). Throws InputError when it cannot tell.
FileFormat DetectFileFormat(const std::string& path);

// Reads `in` in `format`; `name` is the file name the errors give. Throws InputError on malformed input.
Problem2D ReadProblem(std::istream& in, const std::string& name, FileFormat format,
                      const ReadOptions& options = {}, ReadSummary* summary = nullptr);
void WriteProblem(const Problem2D& problem, std::ostream& out, FileFormat format);
// The same through a file (InputError names the path when it cannot be opened or written).
Problem2D ReadProblemFile(const std::string& path, FileFormat format, const ReadOptions& options = {},
                          ReadSummary* summary = nullptr);
void WriteProblemFile(const Problem2D& problem, const std::string& path, FileFormat format);

}  // namespace loopbench
