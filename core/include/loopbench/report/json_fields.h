#pragma once

// LOOPBENCH_JSON_FIELDS(Type, a, b, ...) writes `to_json` for nlohmann::json, with each named member under
// a key of the same name, so that a report struct (and a vector of them) becomes JSON by assignment. Use it
// in the .cc of the type's namespace; members with other keys, units or nulls are added by hand after it.
// Write-only: reports are not read back. The expansion is nlohmann's own (NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE
// without its from_json).

#include <nlohmann/json.hpp>

#define LOOPBENCH_JSON_FIELDS(Type, ...)                                             \
  inline void to_json(nlohmann::json& nlohmann_json_j, const Type& nlohmann_json_t) { \
    NLOHMANN_JSON_EXPAND(NLOHMANN_JSON_PASTE(NLOHMANN_JSON_TO, __VA_ARGS__))         \
  }
