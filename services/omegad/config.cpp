#include "omegad/config.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <span>
#include <sstream>
#include <type_traits>
#include <utility>

#include "omegad/toml_reader.hpp"

namespace omega::service {
namespace {

constexpr std::size_t kMaxSocketPath = 107;  // sizeof(sockaddr_un::sun_path) - 1

void read_socket_mode(TableReader& reader, std::uint32_t& out) {
  const toml::node* node = reader.raw("socket_mode");
  if (node == nullptr) return;
  std::optional<std::int64_t> mode;
  if (const auto* i = node->as_integer()) mode = i->get();
  if (const auto* s = node->as_string()) {
    const std::string& text = s->get();
    const bool octal =
        !text.empty() && text.size() <= 4 &&
        std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '7'; });
    if (octal) mode = std::stoll(text, nullptr, 8);
  }
  if (!mode || *mode < 0 || *mode > 0777 || (*mode & 0002) != 0) {
    reader.wrong(*node, "socket_mode",
                 "an octal permission string such as \"0660\" or an integer such as 0o660, "
                 "not world-writable (o+w would let any local user connect)");
    return;
  }
  out = static_cast<std::uint32_t>(*mode);
}

void read_address(TableReader& reader, std::string_view key, std::uint8_t& out) {
  const toml::node* node = reader.raw(key);
  if (node == nullptr) return;
  // 0x68 (AD0 low) and 0x69 (AD0 high) are the only addresses an MPU-9150 answers on.
  const auto* value = node->as_integer();
  if (value == nullptr || (value->get() != 0x68 && value->get() != 0x69)) {
    reader.wrong(*node, key, "0x68 (the chip's AD0 pin low) or 0x69 (AD0 high)");
    return;
  }
  out = static_cast<std::uint8_t>(value->get());
}

const toml::table* section(const toml::table& root, std::string_view name, Errors& errors) {
  const toml::node* node = root.get(name);
  if (node == nullptr) return nullptr;
  if (const auto* table = node->as_table()) return table;
  errors.add(
      node->source(), std::string(name),
      fmt::format("{} given ({}); allowed: a table [{}]", render(*node), type_name(*node), name));
  return nullptr;
}

void read_sensors(const toml::table* t, SensorsConfig& c, Errors& e) {
  TableReader r(t, "sensors", e);
  r.named("source", c.source, kSensorSourceNames);
  r.string("bus", c.bus, false);
  r.integer("bus_khz", c.bus_khz, 10, 1000, " kHz (the MPU-9150 supports up to 400)");
  read_address(r, "address_1", c.addresses[0]);
  read_address(r, "address_2", c.addresses[1]);
  r.named("accel_range", c.accel_range, kAccelRangeNames);
  r.named("gyro_range", c.gyro_range, kGyroRangeNames);
  r.integer("dlpf_cfg", c.dlpf_cfg, 0, 6, " (DLPF_CFG; 1 = 184 Hz accelerometer bandwidth)");
  r.integer("sample_rate_hz", c.sample_rate_hz, 4, 8000, " Hz");
  // "external-19m" is how the key spelt 19.2 MHz before it took the
  // driver's names; configurations that say it still mean it.
  r.named("clock_source", c.clock_source, kClockSourceNames,
          {{ClockSource::kPllExternal19MHz, "external-19m"}});
  r.boolean("magnetometer", c.magnetometer);
}

void read_trigger(const toml::table* t, TriggerConfig& c, Errors& e) {
  TableReader r(t, "trigger", e);
  r.named("mode", c.mode, kTriggerModeNames);
  r.string("chip", c.chip, false);
  r.string("line", c.line, false);
  // A trigger counts one edge per tick: the table's first two, never "both".
  r.named("edge", c.edge, std::span(kGpioEdgeNames).first<2>());
  r.string("pwm_chip", c.pwm_chip, false);
  r.integer("pwm_channel", c.pwm_channel, 0, 15, " (a channel of pwm_chip)");
  r.string("pwm_sysfs", c.pwm_sysfs, false);
}

void read_sampling(const toml::table* t, SamplingConfig& c, Errors& e) {
  TableReader r(t, "sampling", e);
  r.named("mode", c.mode, kAcquisitionModeNames);
  r.integer("rate_hz", c.rate_hz, 1, 1000, " pairs per second");
  r.number("read_period_ms", c.read_period_ms, 1.0, kMaxReadPeriodMs, " ms");
}

void read_output(const toml::table* t, OutputConfig& c, Errors& e) {
  TableReader r(t, "output", e);
  r.integer("max_rate_hz", c.max_rate_hz, 1, 1000, " Hz, at most sampling.rate_hz");
}

void read_filter(const toml::table* t, FilterConfig& c, Errors& e) {
  TableReader r(t, "filter", e);
  r.integer("order", c.order, 1, 8, " (Bessel order)");
  r.number("cutoff_hz", c.cutoff_hz, 0.0, 500.0, " Hz, below half of sampling.rate_hz", true);
}

void read_estimator(const toml::table* t, EstimatorConfig& c, Errors& e) {
  TableReader r(t, "estimator", e);
  r.named("kind", c.kind, kEstimatorKindNames);
  r.vec3("baseline_m", c.baseline_m, " metres, d = p2 - p1 in sensor 1's axes");
  r.vec3("sign_axis", c.sign_axis, ", a direction perpendicular to baseline_m");
  r.number("residual_bias_mg", c.residuals.bias_mg, 0.0, 200.0,
           " mg, each accelerometer's bias left after calibration (1 sigma per axis)", true);
  r.number("residual_scale_percent", c.residuals.scale_percent, 0.0, 20.0,
           " %, each accelerometer's scale error left after calibration", true);
  r.number("residual_misalignment_deg", c.residuals.misalignment_deg, 0.0, 20.0,
           " degrees, each accelerometer's axis error left after calibration", true);
  r.boolean("sign_from_gyro", c.sign_from_gyro);
  r.number("gyro_bias_bound_dps", c.gyro_bias_bound_dps, 0.0, 250.0,
           " deg/s, the largest bias the gyros' rate may carry", true);
}

void read_calibration(const toml::table* t, CalibrationFileConfig& c, Errors& e) {
  TableReader r(t, "calibration", e);
  r.string("file", c.file);
  r.boolean("required", c.required);
}

void read_record(const toml::table* t, RecordConfig& c, Errors& e) {
  TableReader r(t, "record", e);
  r.string("file", c.file);
  r.named("reference", c.reference, kRecordReferenceNames);
  r.boolean("streams", c.streams);
}

void read_realtime(const toml::table* t, RealtimeConfig& c, Errors& e) {
  TableReader r(t, "realtime", e);
  r.boolean("sched_fifo", c.sched_fifo);
  r.integer("priority", c.priority, 1, 99, " (SCHED_FIFO priority)");
  r.integer("cpu", c.cpu, -1, 1023, " (a CPU number, or -1 for no pinning)");
  r.boolean("lock_memory", c.lock_memory);
}

void read_server(const toml::table* t, ServerConfig& c, Errors& e) {
  TableReader r(t, "server", e);
  r.string("socket", c.socket, false);
  // Checked here, with the key's own errors, so it is reported with every
  // other problem of the file (cross-checks wait for a file without errors).
  if (c.socket.size() > kMaxSocketPath) {
    const toml::node* node = t != nullptr ? t->get("socket") : nullptr;
    e.add(node != nullptr ? node->source() : toml::source_region{}, "server.socket",
          fmt::format("a path of {} characters given; allowed: at most {} (the limit of a Unix "
                      "socket address); choose a shorter path",
                      c.socket.size(), kMaxSocketPath));
  }
  read_socket_mode(r, c.socket_mode);
  r.string("socket_group", c.socket_group);
  r.integer("max_clients", c.max_clients, 1, 1024, " connections");
  r.integer("queue_kib", c.queue_kib, 4, 16384, " KiB per client");
  r.number("stall_timeout_s", c.stall_timeout_s, 0.1, 3600.0, " seconds");
  r.number("status_interval_s", c.status_interval_s, 0.1, 3600.0, " seconds");
}

void read_log(const toml::table* t, LogConfig& c, Errors& e) {
  TableReader r(t, "log", e);
  r.choice("level", c.level,
           {{"trace", std::string("trace")},
            {"debug", std::string("debug")},
            {"info", std::string("info")},
            {"warn", std::string("warn")},
            {"error", std::string("error")}});
  r.number("repeat_interval_s", c.repeat_interval_s, 0.0, 3600.0, " seconds");
}

constexpr std::size_t kMaxSimFaults = 64;

/// [[simulation.faults]]: an array of tables, each with kind and at_s required.
void read_faults(TableReader& parent, std::vector<SimFault>& out, Errors& e) {
  const toml::node* node = parent.raw("faults");
  if (node == nullptr) return;
  const auto* array = node->as_array();
  if (array == nullptr || array->size() > kMaxSimFaults) {
    parent.wrong(*node, "faults",
                 fmt::format("at most {} [[simulation.faults]] tables, each with kind, sensor, "
                             "at_s and for_s",
                             kMaxSimFaults));
    return;
  }
  for (std::size_t i = 0; i < array->size(); ++i) {
    const toml::node& item = *array->get(i);
    const std::string name = fmt::format("simulation.faults[{}]", i);
    const auto* table = item.as_table();
    if (table == nullptr) {
      e.add(item.source(), name, "not a table; write each fault as a [[simulation.faults]] table");
      continue;
    }
    for (const char* required : {"kind", "at_s"}) {
      if (!table->contains(required)) {
        e.add(item.source(), fmt::format("{}.{}", name, required), "missing; it is required");
      }
    }
    SimFault fault;
    TableReader r(table, name, e);
    r.named("kind", fault.kind, kSimFaultKindNames);
    r.integer("sensor", fault.sensor, 1, 2, " (sensor 1 or 2)");
    r.number("at_s", fault.at_s, 0.0, 1e6, " seconds after start-up");
    r.number("for_s", fault.for_s, 0.0, 1e6, " seconds");
    r.number("jitter_us", fault.jitter_us, 0.0, 1e6, " microseconds");
    const bool jitter = fault.kind == SimFaultKind::kJitter;
    if (jitter && !(fault.jitter_us > 0.0)) {
      e.add(item.source(), name + ".jitter_us",
            "missing; kind = \"jitter\" needs the largest delay of a tick, in microseconds "
            "(for example jitter_us = 2000)");
    } else if (!jitter && table->contains("jitter_us")) {
      e.add(item.source(), name + ".jitter_us",
            fmt::format("applies only to kind = \"jitter\", not \"{}\"; remove it",
                        to_string(fault.kind)));
    }
    out.push_back(fault);
  }
}

void read_simulation(const toml::table* t, SimulationConfig& c, Errors& e) {
  TableReader r(t, "simulation", e);
  r.choice("profile", c.profile,
           {{"pendulum", std::string("pendulum")}, {"poses", std::string("poses")}});
  r.number("pose_hold_s", c.pose_hold_s, 0.1, 3600.0, " seconds");
  r.number("pose_move_s", c.pose_move_s, 0.05, 3600.0, " seconds");
  r.choice("pose_set", c.pose_set,
           {{"random", std::string("random")},
            {"six", std::string("six")},
            {"plane", std::string("plane")}});
  r.integer("pose_count", c.pose_count, 2, 1000, "");
  r.number("sensor1_radius_m", c.sensor1_radius_m, 0.0, 100.0, " metres from the pivot", true);
  r.number("release_deg", c.release_deg, 0.0, 90.0, " degrees from the vertical", true);
  r.number("release_after_s", c.release_after_s, 0.0, 3600.0, " seconds after start-up");
  r.choice("motion_clock", c.motion_clock,
           {{"start", std::string("start")}, {"wall", std::string("wall")}});
  r.number("damping_per_s", c.damping_per_s, 0.0, 10.0, " per second");
  r.number("rerelease_period_s", c.rerelease_period_s, 1.0, 86400.0, " seconds");
  r.integer("seed", c.seed, 0, std::numeric_limits<std::int64_t>::max(), "");
  r.named("sensor_errors", c.sensor_errors, kSimErrorsNames);
  r.number("clock_error_ppm", c.clock_error_ppm, -20000.0, 20000.0, " ppm");
  r.number("stall_trigger_at_s", c.stall_trigger_at_s, 0.0, 1e6,
           " seconds after start (0 = never)");
  r.number("stall_trigger_for_s", c.stall_trigger_for_s, 0.0, 1e6, " seconds");
  read_faults(r, c.faults, e);
}

const toml::node* node_at(const toml::table& root, std::string_view table, std::string_view key) {
  if (const auto* t = root.get_as<toml::table>(table)) return t->get(key);
  return nullptr;
}

/// Checks that need more than one key.
void cross_check(const toml::table& root, const Config& c, Errors& e) {
  auto where = [&](std::string_view table, std::string_view key) -> toml::source_region {
    if (const auto* node = node_at(root, table, key)) return node->source();
    return {};
  };
  // A value the file left out is reported as the default it took, not as given.
  auto add = [&](std::string_view table, std::string_view key, std::string message) {
    if (node_at(root, table, key) == nullptr) {
      if (const auto pos = message.find(" given"); pos != std::string::npos) {
        message.replace(pos, 6, " (the default)");
      }
    }
    e.add(where(table, key), fmt::format("{}.{}", table, key), std::move(message));
  };

  if (c.output.max_rate_hz > c.sampling.rate_hz) {
    add("output", "max_rate_hz",
        fmt::format("{} given; allowed: at most sampling.rate_hz = {} (output is decimated from "
                    "the sample rate)",
                    c.output.max_rate_hz, c.sampling.rate_hz));
  }
  if (c.filter.cutoff_hz >= 0.5 * c.sampling.rate_hz) {
    add("filter", "cutoff_hz",
        fmt::format("{} given; allowed: below half of sampling.rate_hz ({} Hz)", c.filter.cutoff_hz,
                    0.5 * c.sampling.rate_hz));
  }
  const double d = c.estimator.baseline_m.norm();
  if (d < 0.01) {
    add("estimator", "baseline_m",
        fmt::format("[{}, {}, {}] given (|d| = {:.4f} m); allowed: |d| >= 0.01 m (errors grow as "
                    "1/|d|)",
                    c.estimator.baseline_m.x(), c.estimator.baseline_m.y(),
                    c.estimator.baseline_m.z(), d));
  }
  const double a = c.estimator.sign_axis.norm();
  if (a < 1e-9) {
    add("estimator", "sign_axis", "[0, 0, 0] given; allowed: a non-zero direction");
  } else if (d >= 0.01) {
    const double cosine = std::abs(c.estimator.sign_axis.dot(c.estimator.baseline_m)) / (a * d);
    if (cosine > 0.1) {
      add("estimator", "sign_axis",
          fmt::format("[{}, {}, {}] given, {:.1f} deg from the baseline; allowed: a direction "
                      "perpendicular to baseline_m (the rate about the baseline is not "
                      "observable from two sensors on it)",
                      c.estimator.sign_axis.x(), c.estimator.sign_axis.y(),
                      c.estimator.sign_axis.z(), std::acos(std::min(1.0, cosine)) * kRadToDeg));
    }
  }
  const auto dlpf_cfg = static_cast<std::uint8_t>(c.sensors.dlpf_cfg);
  if (!sample_rate_divider(dlpf_cfg, c.sensors.sample_rate_hz)) {
    const auto gyro_rate = static_cast<int>(gyro_output_rate_hz(dlpf_cfg));
    add("sensors", "sample_rate_hz",
        fmt::format("{} given; allowed with dlpf_cfg = {}: {} Hz / (1 + SMPLRT_DIV), SMPLRT_DIV "
                    "0..255, e.g. {}, {}, {}",
                    c.sensors.sample_rate_hz, c.sensors.dlpf_cfg, gyro_rate, gyro_rate,
                    gyro_rate / 2, gyro_rate / 4));
  }
  if (c.sampling.mode == AcquisitionMode::kFifo) {
    if (c.sampling.rate_hz != c.sensors.sample_rate_hz) {
      add("sampling", "rate_hz",
          fmt::format("{} given with mode = \"fifo\"; allowed: sensors.sample_rate_hz = {} "
                      "(in FIFO mode every sample of sensor 1 is a pair: set both to the rate "
                      "wanted)",
                      c.sampling.rate_hz, c.sensors.sample_rate_hz));
    }
    if (c.trigger.mode == TriggerMode::kTimer) {
      add("trigger", "mode",
          "\"timer\" given with sampling.mode = \"fifo\"; allowed: \"gpio-out\" or \"gpio-in\" "
          "wired to both FSYNC pins: the FIFO mode times each chip's samples from the strobes' "
          "tags, and a timer strobes nothing");
    }
  } else if (c.sampling.rate_hz > c.sensors.sample_rate_hz) {
    add("sampling", "rate_hz",
        fmt::format("{} given; allowed: at most sensors.sample_rate_hz = {} (each pair needs a "
                    "new sample from both chips)",
                    c.sampling.rate_hz, c.sensors.sample_rate_hz));
  }
  if (c.sensors.addresses[0] == c.sensors.addresses[1]) {
    add("sensors", "address_2",
        fmt::format("0x{:02x} given, the same as address_1; allowed: the other of 0x68 / 0x69 "
                    "(set by the AD0 pin)",
                    c.sensors.addresses[1]));
  }
  if (c.sensors.source == SensorSource::kSimulated && c.trigger.mode == TriggerMode::kGpioIn) {
    add("trigger", "mode",
        "\"gpio-in\" given with sensors.source = \"simulated\"; allowed: \"gpio-out\" (drives "
        "the simulated FSYNC line), \"pwm\" (a simulated PWM drives it and its looped-back "
        "input) or \"timer\": nothing else produces input edges in simulation");
  }
  if (c.trigger.mode == TriggerMode::kPwm && c.trigger.edge != GpioEdge::kRising) {
    add("trigger", "edge",
        "\"falling\" given with mode = \"pwm\"; allowed: \"rising\": the chips latch the PWM's "
        "rising edge, so that edge is the strobe's time");
  }
  if (c.record.reference == RecordReference::kTruth &&
      c.sensors.source != SensorSource::kSimulated) {
    add("record", "reference",
        "\"truth\" given with sensors.source = \"hardware\"; allowed: \"auto\", \"none\" or "
        "\"gyro1\": only simulated sensors have a truth");
  }
  if (c.calibration.required && c.calibration.file.empty()) {
    add("calibration", "required", "true given with no calibration.file; allowed: set file too");
  }
}

}  // namespace

std::string ConfigError::to_string() const {
  if (line == 0) return fmt::format("{}: {}: {}", file, key, message);
  return fmt::format("{}:{}:{}: {}: {}", file, line, column, key, message);
}

ConfigResult parse_config(std::string_view text, const std::string& name) {
  Errors errors(name);
  toml::table root;
  try {
    root = toml::parse(text, name);
  } catch (const toml::parse_error& error) {
    errors.add(
        error.source(), "(syntax)",
        fmt::format("{}; the file is not valid TOML (https://toml.io)", error.description()));
    return ConfigResult{std::nullopt, errors.take()};
  }

  Config config;
  config.source_file = name;
  {
    TableReader top(&root, "", errors);
    auto table = [&](std::string_view table_name) {
      return top.raw(table_name) != nullptr ? section(root, table_name, errors) : nullptr;
    };
    read_sensors(table("sensors"), config.sensors, errors);
    read_trigger(table("trigger"), config.trigger, errors);
    read_sampling(table("sampling"), config.sampling, errors);
    read_output(table("output"), config.output, errors);
    read_filter(table("filter"), config.filter, errors);
    read_estimator(table("estimator"), config.estimator, errors);
    read_calibration(table("calibration"), config.calibration, errors);
    read_record(table("record"), config.record, errors);
    read_realtime(table("realtime"), config.realtime, errors);
    read_server(table("server"), config.server, errors);
    read_log(table("log"), config.log, errors);
    read_simulation(table("simulation"), config.simulation, errors);
  }
  if (config.output.max_rate_hz == 0) config.output.max_rate_hz = config.sampling.rate_hz;
  if (errors.empty()) cross_check(root, config, errors);
  if (!errors.empty()) return ConfigResult{std::nullopt, errors.take()};
  config.estimator.sign_axis.normalize();
  return ConfigResult{std::move(config), {}};
}

ConfigResult load_config(const std::filesystem::path& file) {
  // An ifstream opens a directory without complaint and reads nothing from
  // it: an empty file, all defaults, which is not what was asked.
  std::error_code status_error;
  const auto status = std::filesystem::status(file, status_error);
  if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
    return ConfigResult{
        std::nullopt,
        {ConfigError{file.string(), 0, 0, "(file)",
                     fmt::format("is {}, not a configuration file; pass a TOML file with "
                                 "--config (e.g. /etc/omegad/omegad.toml)",
                                 std::filesystem::is_directory(status) ? "a directory"
                                                                       : "not a regular file")}}};
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    const int err = errno;
    return ConfigResult{
        std::nullopt,
        {ConfigError{file.string(), 0, 0, "(file)",
                     fmt::format("cannot open: {}; pass an existing file with --config",
                                 std::strerror(err))}}};
  }
  std::ostringstream text;
  text << in.rdbuf();
  ConfigResult result = parse_config(text.str(), file.string());
  if (result.config) result.config->source_file = file;
  return result;
}

std::string_view to_string(SensorSource source) noexcept {
  return name_in<SensorSource>(kSensorSourceNames, source);
}
std::string_view to_string(AcquisitionMode mode) noexcept {
  return name_in<AcquisitionMode>(kAcquisitionModeNames, mode);
}
std::string_view to_string(EstimatorKind kind) noexcept {
  return name_in<EstimatorKind>(kEstimatorKindNames, kind);
}
std::string_view to_string(SimErrors errors) noexcept {
  return name_in<SimErrors>(kSimErrorsNames, errors);
}
std::string_view to_string(SimFaultKind kind) noexcept {
  return name_in<SimFaultKind>(kSimFaultKindNames, kind);
}
std::string_view to_string(RecordReference reference) noexcept {
  return name_in<RecordReference>(kRecordReferenceNames, reference);
}

}  // namespace omega::service
