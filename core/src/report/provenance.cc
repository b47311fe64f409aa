#include "loopbench/report/provenance.h"

#include <unistd.h>

#include <chrono>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "loopbench/report/build_info.h"
#include "loopbench/report/sha256.h"

namespace loopbench {

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(" \t", colon + 1));
    }
  }
  return "unknown";
}

namespace {
std::string UtcNow() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

std::string HostName() {
  char name[256] = {};
  return gethostname(name, sizeof name - 1) == 0 ? std::string(name) : std::string("unknown");
}
}  // namespace

nlohmann::json CollectProvenance(const RunInputs& inputs) {
  const BuildInfo& build = GetBuildInfo();
  nlohmann::json p;
  p["loopbench_version"] = build.version;
  p["git_sha"] = build.git_sha;
  const std::string dirty = "-dirty";
  p["clean_tree"] = !(build.git_sha.size() >= dirty.size() &&
                      build.git_sha.compare(build.git_sha.size() - dirty.size(), dirty.size(), dirty) == 0);
  p["build_type"] = build.build_type;
  p["compiler"] = build.compiler;
  p["flags"] = build.flags;
  p["cpu_model"] = CpuModel();
  p["num_cpus"] = std::thread::hardware_concurrency();
  p["host"] = HostName();
  p["date_utc"] = UtcNow();
  // 1-minute load average at the start of the run: timings on a busy 2-core machine are not comparable.
  double load = -1.0;
  std::ifstream("/proc/loadavg") >> load;
  p["load_average_1min"] = load;
  p["input"] = inputs.input_path;
  p["input_sha256"] =
      inputs.input_path.empty() ? nlohmann::json() : nlohmann::json(Sha256OfFile(inputs.input_path));
  p["seed"] = inputs.seed ? nlohmann::json(*inputs.seed) : nlohmann::json();
  p["command_line"] = inputs.command_line;
  return p;
}

}  // namespace loopbench
