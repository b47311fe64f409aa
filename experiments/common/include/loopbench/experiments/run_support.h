#pragma once

// What every experiment program needs around the engines: clocks, memory readings, progress lines and
// writing results.

#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>

namespace loopbench::experiments {

// CPU time of the calling thread (preemption by other processes is not charged to it).
double ThreadCpuSeconds();
// Seconds of the steady clock since its epoch.
double WallSeconds();
// Peak resident set size of this process so far, and the current one, in MiB (Linux).
double PeakRssMegabytes();
double CurrentRssMegabytes();
// "program: line" on stderr, only when stderr is a terminal and CI is not set.
void Progress(const std::string& program, const std::string& line);
// `dir` as a path, created with its parents when missing (std::filesystem::create_directories).
std::filesystem::path OutputDirectory(const std::string& dir);
// The JSON (indented by `indent`, -1: on one line) and a newline; throws InputError naming the path when it
// cannot be written.
void WriteJson(const std::filesystem::path& path, const nlohmann::json& j, int indent = 1);
// The value at a JSON pointer ("/a/b"), or null when there is none (summary tables of results).
const nlohmann::json& JsonAt(const nlohmann::json& j, const char* pointer);

}  // namespace loopbench::experiments
