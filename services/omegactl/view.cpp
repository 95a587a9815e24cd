#include "omegactl/view.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "omega/types.hpp"
#include "published/published.hpp"

namespace omega::ctl {
namespace {

using nlohmann::json;

std::string number_or(const json& object, const char* key, const char* fallback = "-") {
  if (!object.contains(key)) return fallback;
  const json& v = object[key];
  if (v.is_number_integer() || v.is_number_unsigned()) return std::to_string(v.get<long long>());
  if (v.is_number()) return fmt::format("{:.1f}", v.get<double>());
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}

std::string us(const json& object, const char* key) {
  if (!object.contains(key) || !object[key].is_number()) return "-";
  return fmt::format("{:.0f} us", object[key].get<double>() / 1e3);
}

}  // namespace

std::string format_status(const json& s) {
  std::string out;
  auto line = [&out](std::string_view label, const std::string& text) {
    out += fmt::format("{:<12}{}\n", label, text);
  };
  line("omegad",
       fmt::format("{} (protocol {}), up {:.1f} s, {}, {} sensors", s.value("release", "?"),
                   s.value("proto", 0), s.value("uptime_s", 0.0),
                   s.value("ready", false) ? "ready" : "starting", s.value("source", "?")));
  if (const json& sm = s.value("sampling", json::object()); !sm.empty()) {
    line("sampling", fmt::format("{} pairs/s configured, {} measured (chips {} Hz, bus {} kHz, "
                                 "at most {} pairs/s)",
                                 number_or(sm, "rate_hz"), number_or(sm, "measured_rate_hz"),
                                 number_or(sm, "chip_rate_hz"), number_or(sm, "bus_khz"),
                                 number_or(sm, "max_pair_rate_hz")));
  }
  if (const json& t = s.value("trigger", json::object()); !t.empty()) {
    line("trigger",
         fmt::format("{}, {}", t.value("mode", "?"),
                     t.value("hardware_synchronous", false) ? "hardware synchronous"
                                                            : "not hardware synchronous"));
  }
  if (const json& a = s.value("acquisition", json::object()); !a.empty()) {
    line("pairs",
         fmt::format("{} (misaligned {}, read late {}, missed ticks {}, irregular ticks {}, "
                     "overruns {}, sensor faults {}, timeouts {})",
                     number_or(a, "pairs"), number_or(a, "misaligned_pairs"),
                     number_or(a, "late_pairs"), number_or(a, "missed_ticks"),
                     number_or(a, "irregular_ticks"), number_or(a, "overruns"),
                     number_or(a, "sensor_faults"), number_or(a, "timeouts")));
  }
  if (const json& j = s.value("tick_interval_error_ns", json::object()); !j.empty()) {
    line("ticks", fmt::format("spaced off the period by: median {}, p99 {}, max {}",
                              us(j, "median"), us(j, "p99"), us(j, "max")));
  }
  if (const json& k = s.value("skew_ns", json::object()); !k.empty()) {
    line("skew", fmt::format("sensor 2 read after sensor 1: median {}, p99 {}, max {}",
                             us(k, "median"), us(k, "p99"), us(k, "max")));
  }
  int index = 1;
  for (const json& n : s.value("sensors", json::array())) {
    std::string text =
        fmt::format("{} {}, reads {}, failed {}, bad registers {}, resets {}, recoveries {}",
                    n.value("address", "?"), n.value("state", "?"), number_or(n, "reads"),
                    number_or(n, "read_failures"), number_or(n, "bad_registers"),
                    number_or(n, "resets"), number_or(n, "recoveries"));
    if (n.contains("last_error"))
      text += fmt::format(" (last error: {})", n["last_error"].get<std::string>());
    line(fmt::format("sensor {}", index++), text);
  }
  if (const json& e = s.value("estimator", json::object()); !e.empty()) {
    line("estimator",
         fmt::format("{}{}", e.value("kind", "?"),
                     e.contains("converged")
                         ? (e["converged"].get<bool>() ? ", converged" : ", converging")
                         : ""));
  }
  if (const json& c = s.value("calibration", json::object()); !c.empty()) {
    std::string text;
    if (c.value("applied", false)) {
      text =
          fmt::format("{} ({}, created {}, digest {})", c.value("file", "?"),
                      c.value("method", "?"), c.value("created_utc", "?"), c.value("digest", "?"));
    } else if (c.value("file", "").empty()) {
      text = "none configured: estimates are not calibrated";
    } else {
      text = fmt::format("{} not loaded: estimates are not calibrated", c.value("file", "?"));
    }
    if (c.contains("last_reload")) {
      const json& r = c["last_reload"];
      text += fmt::format("; last reload {}: {}", r.value("ok", false) ? "ok" : "FAILED",
                          r.value("message", ""));
    }
    line("calibration", text);
  }
  if (const json& c = s.value("clients", json::object()); !c.empty()) {
    line("clients", fmt::format("{} connected (max {}), {} watching, {} refused, {} dropped as "
                                "stalled, {} messages lost to full queues",
                                number_or(c, "connected"), number_or(c, "max"),
                                number_or(c, "watching"), number_or(c, "refused"),
                                number_or(c, "dropped_stalled"), number_or(c, "messages_dropped")));
  }
  if (const json& r = s.value("realtime", json::object()); !r.empty()) {
    std::string text =
        fmt::format("SCHED_FIFO {}, pinned {}, memory locked {}", number_or(r, "sched_fifo"),
                    number_or(r, "pinned"), number_or(r, "memory_locked"));
    if (r.contains("problems")) text += fmt::format(" ({})", r["problems"].get<std::string>());
    line("realtime", text);
  }
  return out;
}

std::string fault_flags(const json& omega) {
  std::string out;
  for (const json& flag : omega.value("flags", json::array())) {
    const std::string name = flag.get<std::string>();
    const auto bit = published_flag_named(name);
    if (!bit || (*bit & kFaultFlags) == 0) continue;
    if (!out.empty()) out += ' ';
    out += name;
  }
  return out;
}

std::string format_omega(const json& m) {
  std::string out;
  if (m.contains("omega")) {
    const double w = m["omega"].get<double>();
    out = fmt::format("omega {:+8.2f} deg/s {:+7.4f} rad/s", w * kRadToDeg, w);
  } else {
    out = "omega     (none)";
  }
  if (m.contains("sigma")) out += fmt::format("  sigma {:.4f} rad/s", m["sigma"].get<double>());
  std::string flags;
  for (const json& flag : m.value("flags", json::array())) {
    flags += (flags.empty() ? "" : " ") + flag.get<std::string>();
  }
  out += fmt::format("  [{}]", flags);
  if (m.contains("dropped"))
    out += fmt::format("  {} messages lost", m["dropped"].get<long long>());
  return out;
}

std::string omega_bar(double omega_degps, double range_degps, int width) {
  const int half = std::max(1, width / 2);
  const double fraction = std::clamp(omega_degps / range_degps, -1.0, 1.0);
  const int cells = static_cast<int>(std::lround(std::abs(fraction) * half));
  std::string left(static_cast<std::size_t>(half), ' ');
  std::string right(static_cast<std::size_t>(half), ' ');
  for (int i = 0; i < cells; ++i) {
    if (fraction < 0) {
      left[static_cast<std::size_t>(half - 1 - i)] = '#';
    } else {
      right[static_cast<std::size_t>(i)] = '#';
    }
  }
  return left + "|" + right;
}

}  // namespace omega::ctl
