#pragma once

#include <string>
#include <string_view>

namespace loopbench {

// The failing return of an Options::IsValid(std::string* error): `return Invalid(error, "why");` stores the
// reason where the caller asked for it (error may be null) and returns false.
inline bool Invalid(std::string* error, std::string_view why) {
  if (error != nullptr) *error = why;
  return false;
}

}  // namespace loopbench
