#pragma once

// An enum's names as one table of {value, "name"} pairs, and the two lookups that each ToString / Parse pair
// of the library is made of.

#include <array>
#include <cstddef>
#include <string_view>
#include <utility>

namespace loopbench::internal {

template <typename E, std::size_t N>
using EnumNames = std::array<std::pair<E, std::string_view>, N>;

// The name of `value`, or `otherwise` for a value the table does not hold.
template <typename E, std::size_t N>
constexpr std::string_view NameOf(const EnumNames<E, N>& names, E value, std::string_view otherwise) {
  for (const auto& [v, name] : names) {
    if (v == value) return name;
  }
  return otherwise;
}

// The value named `text` into *value; false, leaving *value as it was, when no entry has that name.
template <typename E, std::size_t N>
constexpr bool ValueNamed(const EnumNames<E, N>& names, std::string_view text, E* value) {
  for (const auto& [v, name] : names) {
    if (name == text) {
      *value = v;
      return true;
    }
  }
  return false;
}

}  // namespace loopbench::internal
