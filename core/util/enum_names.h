// EnumNames: the one table that spells an enum's values as text, read both ways (to text, from text),
// so a value and its spelling are written down once per enum. A constexpr value; thread-safe.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

namespace qprio::util {

template <typename Enum, std::size_t N>
struct EnumNames {
  std::array<std::pair<Enum, std::string_view>, N> entries;

  // The spelling of `value`; empty for a value the table does not list.
  constexpr std::string_view name(Enum value) const noexcept {
    for (const auto& [e, text] : entries) {
      if (e == value) return text;
    }
    return {};
  }

  constexpr std::optional<Enum> parse(std::string_view text) const noexcept {
    for (const auto& [e, spelling] : entries) {
      if (spelling == text) return e;
    }
    return std::nullopt;
  }

  // "a, b, c" (or with another separator): for messages that list what is accepted.
  std::string joined(std::string_view separator = ", ") const {
    std::string out;
    for (const auto& [e, text] : entries) {
      if (!out.empty()) out += separator;
      out += text;
    }
    return out;
  }
};

// Deduces N: make_enum_names<Verdict>({{{Verdict::passed, "passed"}, ...}}).
template <typename Enum, std::size_t N>
constexpr EnumNames<Enum, N> make_enum_names(const std::pair<Enum, std::string_view> (&entries)[N]) {
  EnumNames<Enum, N> names{};
  for (std::size_t i = 0; i < N; ++i) names.entries[i] = entries[i];
  return names;
}

}  // namespace qprio::util
