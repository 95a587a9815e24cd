// What the calibration commands' files (calibrate*.cpp, stillness.cpp)
// share and nothing else needs.
#pragma once

#include <chrono>
#include <string_view>

#include "omega/units.hpp"

namespace omega::ctl {

/// Readings are shown and judged in g.
inline constexpr double kG = kStandardGravity;

/// A record's creation time: whole seconds, as the file writes it.
[[nodiscard]] inline std::chrono::sys_seconds now_seconds() {
  return std::chrono::floor<std::chrono::seconds>(std::chrono::system_clock::now());
}

/// `s` without leading blanks and tabs, nor trailing blanks, tabs and CR
/// (a table or an answer typed on Windows ends its lines with CR).
[[nodiscard]] inline std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

}  // namespace omega::ctl
