// Names of things. One table per enum gives both directions, name to value
// and value to name, so the spellings a configuration accepts, a log prints
// and a status reply carries cannot drift apart; and a near miss is matched
// to the name a typo was meant to be.
#pragma once

#include <algorithm>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace omega {

template <typename E>
struct NamedValue {
  E value;
  std::string_view name;
};

/// The table's name for `value`, or "?" for a value the table lacks.
template <typename E>
[[nodiscard]] constexpr std::string_view name_in(std::span<const NamedValue<E>> table,
                                                 E value) noexcept {
  for (const NamedValue<E>& entry : table) {
    if (entry.value == value) return entry.name;
  }
  return "?";
}

/// The value the table names `name`, if it names one.
template <typename E>
[[nodiscard]] constexpr std::optional<E> value_in(std::span<const NamedValue<E>> table,
                                                  std::string_view name) noexcept {
  for (const NamedValue<E>& entry : table) {
    if (entry.name == name) return entry.value;
  }
  return std::nullopt;
}

/// The table's names for a reader, e.g. `one of "2g", "4g", "8g" or "16g"`.
template <typename E>
[[nodiscard]] std::string one_of(std::span<const NamedValue<E>> table) {
  std::string text = "one of ";
  for (std::size_t i = 0; i < table.size(); ++i) {
    if (i > 0) text += i + 1 == table.size() ? " or " : ", ";
    text += '"';
    text += table[i].name;
    text += '"';
  }
  return text;
}

/// Levenshtein distance: insertions, deletions and substitutions.
[[nodiscard]] inline std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

/// The candidate `typo` was most likely meant to be: the nearest within
/// two edits, or empty when none is that near.
[[nodiscard]] inline std::string_view closest_name(std::string_view typo,
                                                   std::span<const std::string_view> candidates) {
  std::string_view closest;
  std::size_t best = 3;
  for (const std::string_view candidate : candidates) {
    const std::size_t d = edit_distance(typo, candidate);
    if (d < best) {
      best = d;
      closest = candidate;
    }
  }
  return closest;
}

}  // namespace omega
