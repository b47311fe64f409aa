#pragma once

// What the generate commands (generate_command.cc, generate_million_command.cc) share: the start and the
// end of writing a world.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "commands.h"
#include "common.h"

namespace loopbench::cli {

// The world's options checked (bad usage, exit 2, saying why) and the output directory created.
template <class WorldOptions>
void StartWorld(const WorldOptions& options, const std::string& dir) {
  if (std::string why; !options.IsValid(&why)) throw UsageError(why);
  MakeOutputDirectory(dir);
}

// The head of world.json that the manhattan, building and million worlds share: the world's name, its
// options and statistics, and those of the world it models (`reference`).
template <class WorldOptions, class WorldStats>
nlohmann::json WorldInfo(const char* world, const WorldOptions& options, const WorldStats& stats,
                         const nlohmann::json& reference) {
  return {
      {"world", world}, {"options", options.ToJson()}, {"stats", stats.ToJson()}, {"reference", reference}};
}

// `info` with the provenance of `seed` and `command_line` written as DIR/world.json, then the progress line
// "loopbench generate <info["world"]>: wrote DIR/world.g2o".
void FinishWorld(nlohmann::json info, const std::string& dir, std::uint64_t seed,
                 const std::string& command_line);

}  // namespace loopbench::cli
