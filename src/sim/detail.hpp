// Internals shared by the simulator's sources (not a public header).
#pragma once

#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>

#include "omega/types.hpp"

namespace omega::sim::detail {

/// Integrated profiles keep a checkpoint every kCheckpointStep and finish a
/// query with RK4 steps no longer than kMaxSubstep from the checkpoint below.
inline constexpr double kCheckpointStep = 0.01;
inline constexpr double kMaxSubstep = 0.001;
/// Longest span an integrated profile precomputes (memory: 16-32 bytes per
/// checkpoint, so a few tens of MB at most).
inline constexpr double kMaxIntegratedSpan = 4.0 * 3600.0;

/// Number of equal RK4 steps that cover span with none longer than
/// kMaxSubstep; the guard keeps 0.01 / 0.001 from rounding up to 11.
inline int substeps(double span) {
  return static_cast<int>(std::ceil(span / kMaxSubstep - 1e-9));
}

/// Uniform in (0, 1) from one 64-bit draw; portable across standard libraries.
inline double uniform01(std::mt19937_64& engine) {
  return (static_cast<double>(engine() >> 11) + 0.5) * 0x1.0p-53;
}

/// N(0, 1) by Box-Muller (one of the pair; draws are cheap and this keeps the
/// sequence of draws easy to reason about).
inline double standard_normal(std::mt19937_64& engine) {
  const double u1 = uniform01(engine);
  const double u2 = uniform01(engine);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

inline std::string num(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.9g", value);
  return buffer;
}

/// Throws std::invalid_argument("<where>: <what> = <value>; <allowed>") unless ok.
inline void require(bool ok, const char* where, const char* what, double value,
                    const char* allowed) {
  if (!ok) {
    throw std::invalid_argument(std::string(where) + ": " + what + " = " + num(value) + "; " +
                                allowed);
  }
}

inline bool finite(const Vec3& v) {
  return v.allFinite();
}

}  // namespace omega::sim::detail
