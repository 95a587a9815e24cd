// Shared by the end-to-end recording tests: a replayed pair's values against
// the OMEGA message the live daemon sent for the same pair, bit for bit.
#pragma once

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>

#include "recording/replay.hpp"

namespace omega::recording {

/// A field of an OMEGA message, NaN where the daemon left it out.
inline double published_field(const nlohmann::json& m, const char* name) {
  return m.contains(name) ? m[name].get<double>() : std::numeric_limits<double>::quiet_NaN();
}

inline bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

/// Every value replay computed for this pair equals what the daemon sent.
inline void expect_same_as_published(const nlohmann::json& m, const PublishedValues& v) {
  EXPECT_EQ(m["t_mono_ns"].get<MonoNs>(), v.t_mono_ns);
  EXPECT_TRUE(same_bits(published_field(m, "omega"), v.omega)) << "seq " << v.seq;
  EXPECT_TRUE(same_bits(published_field(m, "sigma"), v.sigma)) << "seq " << v.seq;
  EXPECT_TRUE(same_bits(published_field(m, "omega_c"), v.omega_c)) << "seq " << v.seq;
  EXPECT_TRUE(same_bits(published_field(m, "omega_t"), v.omega_t)) << "seq " << v.seq;
  EXPECT_TRUE(same_bits(published_field(m, "alpha"), v.alpha)) << "seq " << v.seq;
  if (m.contains("gyro")) {
    for (std::size_t i = 0; i < 2; ++i) {
      for (std::size_t j = 0; j < 3; ++j) {
        EXPECT_TRUE(same_bits(m["gyro"][i][j].get<double>(), v.gyro[i](static_cast<int>(j))))
            << "seq " << v.seq;
      }
    }
  }
  nlohmann::json flags = nlohmann::json::array();
  for (int bit = 0; bit < kPublishedFlagCount; ++bit) {
    if ((v.flags & (1u << bit)) != 0) flags.push_back(std::string(published_flag_name(bit)));
  }
  EXPECT_EQ(m["flags"], flags) << "seq " << v.seq;
}

}  // namespace omega::recording
