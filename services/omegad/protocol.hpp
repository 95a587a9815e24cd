// The client protocol (docs/protocol.md): newline-delimited JSON over a Unix
// stream socket, one object per line, each with a "class".
//
// Requests are parsed with nlohmann-json (they are rare); OMEGA messages, the
// only frequent ones, are written by hand into a reused buffer, without
// building a JSON tree, so encoding a pair allocates nothing once the buffer
// has grown.
#pragma once

#include <fmt/format.h>

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "omegad/config.hpp"
#include "omegad/sample.hpp"
#include "protocol/messages.hpp"

namespace omega::service {

/// The protocol's version (services/protocol/messages.hpp says when it changes).
inline constexpr int kProtocolVersion = protocol::kProtocolVersion;
/// A request line longer than this (newline excluded) is refused unread.
inline constexpr std::size_t kMaxRequestBytes = 4096;

struct Request {
  enum class Kind : std::uint8_t { kVersion, kStatus, kGet, kWatch, kUnwatch, kReload };
  Kind kind = Kind::kVersion;
  std::optional<double> rate_hz;  ///< watch: absent means every pair
  bool raw = false;               ///< watch: add the raw pair to each OMEGA
};

struct RequestParse {
  std::optional<Request> request;
  std::string error;  ///< what was wrong and what is allowed, when request is empty
};

/// Parses one request line (without its newline). `max_rate_hz` bounds watch.
RequestParse parse_request(std::string_view line, double max_rate_hz);

/// Writes the flag names of `flags` as a JSON array, e.g. ["synced","converged"].
void append_flags(fmt::memory_buffer& out, std::uint32_t flags);

/// UTC ISO 8601 with milliseconds, e.g. 2024-05-01T12:34:56.789Z.
void append_utc_time(fmt::memory_buffer& out, std::int64_t realtime_ns);

/// Encodes one OMEGA message without its closing brace and newline, so the
/// server can encode a pair once and finish it per client (close_message).
/// `realtime_offset_ns` maps t_mono_ns to UTC (CLOCK_REALTIME - CLOCK_MONOTONIC).
void encode_omega_open(const PublishedSample& sample, std::int64_t realtime_offset_ns, bool raw,
                       fmt::memory_buffer& out);
/// Appends `,"dropped":N` when N > 0, then `}` and the newline.
void close_message(fmt::memory_buffer& out, std::uint64_t dropped);

/// The daemon's VERSION and ERROR lines, as the protocol library writes them.
inline std::string encode_version(std::string_view release) {
  return protocol::encode(protocol::Version{std::string(release), kProtocolVersion});
}
inline std::string encode_error(std::string_view message) {
  return protocol::encode(protocol::Error{std::string(message)});
}

/// STATUS's "simulation" settings (also kept in a simulated recording's header).
protocol::Status::Simulation simulation_status(const SimulationConfig& sim);

}  // namespace omega::service
