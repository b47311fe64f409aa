#include "loopbench/experiments/run_support.h"

#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>

#include "loopbench/model/input_error.h"

namespace loopbench::experiments {

double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double WallSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double PeakRssMegabytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

double CurrentRssMegabytes() {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;  // "VmRSS:  1234 kB"
  }
  return std::numeric_limits<double>::quiet_NaN();
}

void Progress(const std::string& program, const std::string& line) {
  if (isatty(STDERR_FILENO) && std::getenv("CI") == nullptr) std::cerr << program << ": " << line << "\n";
}

std::filesystem::path OutputDirectory(const std::string& dir) {
  std::filesystem::path path(dir);
  std::filesystem::create_directories(path);
  return path;
}

void WriteJson(const std::filesystem::path& path, const nlohmann::json& j, int indent) {
  std::ofstream out(path);
  if (!out) throw InputError(path.string(), 0, "cannot open for writing");
  out << j.dump(indent) << "\n";
  if (!out) throw InputError(path.string(), 0, "write failed");
}

const nlohmann::json& JsonAt(const nlohmann::json& j, const char* pointer) {
  static const nlohmann::json null;
  const nlohmann::json::json_pointer p(pointer);
  return j.contains(p) ? j.at(p) : null;
}

}  // namespace loopbench::experiments
