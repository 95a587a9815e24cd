#include "protocol/messages.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <type_traits>
#include <utility>

namespace omega::protocol {
namespace {

using nlohmann::ordered_json;

std::string dump(const ordered_json& message) {
  return message.dump(-1, ' ', false, ordered_json::error_handler_t::replace) + "\n";
}

std::string shown(const ordered_json& value) {
  std::string text = value.dump(-1, ' ', false, ordered_json::error_handler_t::replace);
  if (text.size() > 40) text = text.substr(0, 36) + "...";
  return text;
}

/// The fields of one object of a message, read by name. A field that is
/// absent reads as its default (a daemon older than the client lacks the
/// fields added since); one of the wrong type is an error that names it.
class Fields {
 public:
  Fields(const ordered_json& object, std::string path) : object_(object), path_(std::move(path)) {
    if (!object_.is_object()) fail("", fmt::format("is {}, not an object", shown(object_)));
  }

  template <typename T>
  void read(std::string_view key, T& out) const {
    const ordered_json* value = find(key);
    if (value != nullptr) out = as<T>(*value, key);
  }

  template <typename T>
  void read(std::string_view key, std::optional<T>& out) const {
    const ordered_json* value = find(key);
    if (value != nullptr) out = as<T>(*value, key);
  }

  /// The object at `key`, or nullopt when absent.
  [[nodiscard]] std::optional<Fields> object(std::string_view key) const {
    const ordered_json* value = find(key);
    if (value == nullptr) return std::nullopt;
    return Fields(*value, dotted(key));
  }

  /// The elements of the array at `key` (none when absent).
  [[nodiscard]] std::vector<Fields> objects(std::string_view key) const {
    std::vector<Fields> out;
    const ordered_json* value = find(key);
    if (value == nullptr) return out;
    if (!value->is_array()) fail(key, fmt::format("is {}, not an array", shown(*value)));
    for (std::size_t i = 0; i < value->size(); ++i) {
      out.emplace_back((*value)[i], fmt::format("{}[{}]", dotted(key), i));
    }
    return out;
  }

  [[nodiscard]] bool has(std::string_view key) const { return find(key) != nullptr; }
  /// The value at `key`, which must be there.
  [[nodiscard]] const ordered_json& required(std::string_view key) const {
    const ordered_json* value = find(key);
    if (value == nullptr) fail(key, "is missing");
    return *value;
  }
  [[nodiscard]] const ordered_json& raw() const { return object_; }

  [[noreturn]] void fail(std::string_view key, std::string_view problem) const {
    throw DecodeError(fmt::format("{} {}", key.empty() ? path_ : dotted(key), problem));
  }

 private:
  [[nodiscard]] const ordered_json* find(std::string_view key) const {
    const auto it = object_.find(std::string(key));
    return it == object_.end() ? nullptr : &*it;
  }
  [[nodiscard]] std::string dotted(std::string_view key) const {
    return fmt::format("{}.{}", path_, key);
  }

  template <typename T>
  T as(const ordered_json& value, std::string_view key) const {
    if constexpr (std::is_same_v<T, bool>) {
      if (value.is_boolean()) return value.get<bool>();
      fail(key, fmt::format("is {}, not true or false", shown(value)));
    } else if constexpr (std::is_same_v<T, std::string>) {
      if (value.is_string()) return value.get<std::string>();
      fail(key, fmt::format("is {}, not a string", shown(value)));
    } else if constexpr (std::is_floating_point_v<T>) {
      if (value.is_number()) return value.get<T>();
      fail(key, fmt::format("is {}, not a number", shown(value)));
    } else if constexpr (std::is_unsigned_v<T>) {
      if (value.is_number_unsigned()) return value.get<T>();
      fail(key, fmt::format("is {}, not a count (an integer >= 0)", shown(value)));
    } else if constexpr (std::is_integral_v<T>) {
      if (value.is_number_integer()) return value.get<T>();
      fail(key, fmt::format("is {}, not an integer", shown(value)));
    } else if constexpr (std::is_same_v<T, Vec3>) {
      const bool ok = value.is_array() && value.size() == 3 &&
                      std::all_of(value.begin(), value.end(),
                                  [](const ordered_json& v) { return v.is_number(); });
      if (!ok) fail(key, fmt::format("is {}, not [x, y, z]", shown(value)));
      return Vec3(value[0].get<double>(), value[1].get<double>(), value[2].get<double>());
    } else {
      static_assert(std::is_same_v<T, void>, "no reader for this type");
    }
  }

  const ordered_json& object_;
  std::string path_;
};

std::array<double, 3> triple(const Fields& at, const ordered_json& value, std::string_view what) {
  const bool ok =
      value.is_array() && value.size() == 3 &&
      std::all_of(value.begin(), value.end(), [](const ordered_json& v) { return v.is_number(); });
  if (!ok) at.fail(what, fmt::format("has {}, not [x, y, z]", shown(value)));
  return {value[0].get<double>(), value[1].get<double>(), value[2].get<double>()};
}

/// [[x, y, z], [x, y, z]]: one triple per sensor.
std::array<std::array<double, 3>, 2> two_triples(const Fields& at, std::string_view key) {
  const ordered_json& value = at.required(key);
  if (!value.is_array() || value.size() != 2) {
    at.fail(key, fmt::format("is {}, not [[x, y, z], [x, y, z]]", shown(value)));
  }
  return {triple(at, value[0], key), triple(at, value[1], key)};
}

template <typename T, std::size_t N>
std::array<T, N> numbers(const Fields& at, const ordered_json& value, std::string_view key) {
  std::array<T, N> out{};
  if (!value.is_array() || value.size() != N) {
    at.fail(key, fmt::format("is {}, not an array of {}", shown(value), N));
  }
  for (std::size_t i = 0; i < N; ++i) {
    const ordered_json& v = value[i];
    if constexpr (std::is_same_v<T, bool>) {
      if (!v.is_boolean()) at.fail(key, fmt::format("has {}, not true or false", shown(v)));
      out[i] = v.get<bool>();
    } else if constexpr (std::is_integral_v<T>) {
      // An integer field holds an integer: a float there is no count, and
      // one out of range would not convert.
      if (!v.is_number_integer()) at.fail(key, fmt::format("has {}, not an integer", shown(v)));
      out[i] = v.get<T>();
    } else {
      if (!v.is_number()) at.fail(key, fmt::format("has {}, not a number", shown(v)));
      out[i] = v.get<T>();
    }
  }
  return out;
}

Durations durations(const std::optional<Fields>& f) {
  Durations d;
  if (!f) return d;
  f->read("count", d.count);
  f->read("min", d.min);
  f->read("median", d.median);
  f->read("p99", d.p99);
  f->read("max", d.max);
  return d;
}

ordered_json durations_json(const Durations& d) {
  return {{"count", d.count}, {"min", d.min}, {"median", d.median}, {"p99", d.p99}, {"max", d.max}};
}

Reload reload_from(const Fields& f) {
  Reload r;
  f.read("ok", r.ok);
  f.read("message", r.message);
  f.read("time", r.time);
  return r;
}

ordered_json reload_fields(const Reload& r) {
  return {{"ok", r.ok}, {"message", r.message}, {"time", r.time}};
}

Status::Sensor sensor_from(const Fields& f) {
  Status::Sensor s;
  f.read("address", s.address);
  f.read("read_failures", s.read_failures);
  f.read("not_ready", s.not_ready);
  f.read("stale_reads", s.stale_reads);
  if (f.has("state") || f.has("healthy")) {
    Status::Driver d;
    f.read("healthy", d.healthy);
    f.read("state", d.state);
    f.read("reads", d.reads);
    f.read("bad_transfers", d.bad_transfers);
    f.read("register_checks", d.register_checks);
    f.read("bad_registers", d.bad_registers);
    f.read("resets", d.resets);
    f.read("recoveries", d.recoveries);
    f.read("data_ready_misses", d.data_ready_misses);
    f.read("last_error", d.last_error);
    s.driver = std::move(d);
  }
  return s;
}

ordered_json sensor_json(const Status::Sensor& s) {
  ordered_json out = {{"address", s.address},
                      {"read_failures", s.read_failures},
                      {"not_ready", s.not_ready},
                      {"stale_reads", s.stale_reads}};
  if (s.driver) {
    const Status::Driver& d = *s.driver;
    out["healthy"] = d.healthy;
    out["state"] = d.state;
    out["reads"] = d.reads;
    out["bad_transfers"] = d.bad_transfers;
    out["register_checks"] = d.register_checks;
    out["bad_registers"] = d.bad_registers;
    out["resets"] = d.resets;
    out["recoveries"] = d.recoveries;
    out["data_ready_misses"] = d.data_ready_misses;
    if (d.last_error) out["last_error"] = *d.last_error;
  }
  return out;
}

Status::Simulation simulation_from(const Fields& f) {
  Status::Simulation s;
  f.read("profile", s.profile);
  f.read("release_deg", s.release_deg);
  f.read("rerelease_period_s", s.rerelease_period_s);
  f.read("motion_clock", s.motion_clock);
  f.read("sensor1_radius_m", s.sensor1_radius_m);
  f.read("sensor_errors", s.sensor_errors);
  f.read("seed", s.seed);
  if (f.has("faults")) {
    std::vector<Status::Fault> faults;
    for (const Fields& g : f.objects("faults")) {
      Status::Fault fault;
      g.read("kind", fault.kind);
      g.read("sensor", fault.sensor);
      g.read("at_s", fault.at_s);
      g.read("for_s", fault.for_s);
      g.read("phase", fault.phase);
      g.read("ticks", fault.ticks);
      g.read("applied_mono_ns", fault.applied_mono_ns);
      g.read("cleared_mono_ns", fault.cleared_mono_ns);
      faults.push_back(std::move(fault));
    }
    s.faults = std::move(faults);
  }
  return s;
}

}  // namespace

ordered_json to_json(const Status::Clients& c) {
  return {{"connected", c.connected},
          {"max", c.max},
          {"watching", c.watching},
          {"accepted", c.accepted},
          {"refused", c.refused},
          {"dropped_stalled", c.dropped_stalled},
          {"dropped_flooding", c.dropped_flooding},
          {"bad_requests", c.bad_requests},
          {"messages_sent", c.messages_sent},
          {"messages_dropped", c.messages_dropped},
          {"history_lost", c.history_lost}};
}

ordered_json to_json(const Status::Simulation& s) {
  ordered_json out = {{"profile", s.profile},
                      {"release_deg", s.release_deg},
                      {"rerelease_period_s", s.rerelease_period_s},
                      {"motion_clock", s.motion_clock},
                      {"sensor1_radius_m", s.sensor1_radius_m},
                      {"sensor_errors", s.sensor_errors},
                      {"seed", s.seed}};
  if (s.faults) {
    ordered_json list = ordered_json::array();
    for (const Status::Fault& f : *s.faults) {
      ordered_json fault = {{"kind", f.kind},   {"sensor", f.sensor}, {"at_s", f.at_s},
                            {"for_s", f.for_s}, {"phase", f.phase},   {"ticks", f.ticks}};
      if (f.applied_mono_ns) fault["applied_mono_ns"] = *f.applied_mono_ns;
      if (f.cleared_mono_ns) fault["cleared_mono_ns"] = *f.cleared_mono_ns;
      list.push_back(std::move(fault));
    }
    out["faults"] = std::move(list);
  }
  return out;
}

namespace {

Status status_from(const Fields& f) {
  Status s;
  f.read("release", s.release);
  f.read("proto", s.proto);
  f.read("uptime_s", s.uptime_s);
  f.read("ready", s.ready);
  f.read("source", s.source);
  f.read("pid", s.pid);
  if (const auto c = f.object("configuration")) {
    c->read("accel_range", s.configuration.accel_range);
    c->read("gyro_range", s.configuration.gyro_range);
    c->read("baseline_m", s.configuration.baseline_m);
  }
  if (const auto p = f.object("pipeline")) s.pipeline = p->raw();
  if (const auto m = f.object("sampling")) {
    Status::Sampling& x = s.sampling;
    m->read("rate_hz", x.rate_hz);
    m->read("measured_rate_hz", x.measured_rate_hz);
    m->read("chip_rate_hz", x.chip_rate_hz);
    m->read("bus_khz", x.bus_khz);
    m->read("max_pair_rate_hz", x.max_pair_rate_hz);
    m->read("read_delay_us", x.read_delay_us);
    m->read("strobe_width_us", x.strobe_width_us);
    m->read("filter_delay_s", x.filter_delay_s);
    m->read("pairs_estimated", x.pairs_estimated);
    m->read("valid_pairs", x.valid_pairs);
  }
  if (const auto o = f.object("output")) {
    o->read("max_rate_hz", s.output.max_rate_hz);
    o->read("messages_per_s", s.output.messages_per_s);
  }
  if (const auto t = f.object("trigger")) {
    t->read("mode", s.trigger.mode);
    t->read("hardware_synchronous", s.trigger.hardware_synchronous);
  }
  if (const auto a = f.object("acquisition")) {
    Status::Acquisition& x = s.acquisition;
    a->read("ticks", x.ticks);
    a->read("pairs", x.pairs);
    a->read("misaligned_pairs", x.misaligned_pairs);
    a->read("late_pairs", x.late_pairs);
    a->read("missed_ticks", x.missed_ticks);
    a->read("overruns", x.overruns);
    a->read("sensor_faults", x.sensor_faults);
    a->read("recoveries", x.recoveries);
    a->read("timeouts", x.timeouts);
    a->read("trigger_errors", x.trigger_errors);
    a->read("irregular_ticks", x.irregular_ticks);
  }
  s.tick_interval_error_ns = durations(f.object("tick_interval_error_ns"));
  s.skew_ns = durations(f.object("skew_ns"));
  for (const Fields& n : f.objects("sensors")) s.sensors.push_back(sensor_from(n));
  if (const auto e = f.object("estimator")) {
    e->read("kind", s.estimator.kind);
    e->read("converged", s.estimator.converged);
    e->read("sign_unknown", s.estimator.sign_unknown);
    e->read("inconsistencies", s.estimator.inconsistencies);
    if (const auto r = e->object("residuals")) {
      r->read("bias_mg", s.estimator.residual_bias_mg);
      r->read("scale_percent", s.estimator.residual_scale_percent);
      r->read("misalignment_deg", s.estimator.residual_misalignment_deg);
    }
  }
  if (const auto c = f.object("calibration")) {
    Status::Calibration& x = s.calibration;
    c->read("file", x.file);
    c->read("applied", x.applied);
    c->read("method", x.method);
    c->read("created_utc", x.created_utc);
    c->read("identity", x.identity);
    c->read("digest", x.digest);
    c->read("loaded_utc", x.loaded_utc);
    if (const auto r = c->object("last_reload")) x.last_reload = reload_from(*r);
  }
  if (const auto r = f.object("record")) {
    Status::Record x;
    r->read("active", x.active);
    r->read("file", x.file);
    r->read("files", x.files);
    r->read("rows", x.rows);
    r->read("lost", x.lost);
    r->read("error", x.error);
    s.record = std::move(x);
  }
  if (const auto r = f.object("realtime")) {
    r->read("sched_fifo", s.realtime.sched_fifo);
    r->read("pinned", s.realtime.pinned);
    r->read("memory_locked", s.realtime.memory_locked);
    r->read("problems", s.realtime.problems);
  }
  if (const auto m = f.object("simulation")) s.simulation = simulation_from(*m);
  if (const auto c = f.object("clients")) {
    Status::Clients x;
    c->read("connected", x.connected);
    c->read("max", x.max);
    c->read("watching", x.watching);
    c->read("accepted", x.accepted);
    c->read("refused", x.refused);
    c->read("dropped_stalled", x.dropped_stalled);
    c->read("dropped_flooding", x.dropped_flooding);
    c->read("bad_requests", x.bad_requests);
    c->read("messages_sent", x.messages_sent);
    c->read("messages_dropped", x.messages_dropped);
    c->read("history_lost", x.history_lost);
    s.clients = x;
  }
  return s;
}

Omega omega_from(const Fields& f) {
  Omega m;
  if (!f.has("seq") || !f.has("t_mono_ns")) f.fail("", "lacks \"seq\" or \"t_mono_ns\"");
  f.read("seq", m.seq);
  f.read("t_mono_ns", m.t_mono_ns);
  f.read("time", m.time);
  f.read("omega", m.omega);
  f.read("sigma", m.sigma);
  f.read("omega_c", m.omega_c);
  f.read("omega_t", m.omega_t);
  f.read("alpha", m.alpha);
  if (f.has("gyro")) m.gyro = two_triples(f, "gyro");
  if (f.has("flags")) {
    const ordered_json& flags = f.required("flags");
    if (!flags.is_array()) f.fail("flags", fmt::format("is {}, not an array", shown(flags)));
    for (const ordered_json& flag : flags) {
      if (!flag.is_string()) f.fail("flags", fmt::format("has {}, not a name", shown(flag)));
      m.flags.push_back(flag.get<std::string>());
    }
  }
  if (const auto t = f.object("truth")) {
    t->read("omega", m.truth_omega);
    t->read("alpha", m.truth_alpha);
  }
  if (const auto r = f.object("raw")) {
    RawPair raw;
    raw.accel = two_triples(*r, "accel");
    raw.gyro = two_triples(*r, "gyro");
    raw.temperature_c = numbers<double, 2>(*r, r->required("temperature_c"), "temperature_c");
    const ordered_json& counts = r->required("counts");
    if (!counts.is_array() || counts.size() != 2) {
      r->fail("counts", fmt::format("is {}, not two arrays of 7", shown(counts)));
    }
    raw.counts = {numbers<std::int64_t, 7>(*r, counts[0], "counts"),
                  numbers<std::int64_t, 7>(*r, counts[1], "counts")};
    raw.fsync = numbers<int, 2>(*r, r->required("fsync"), "fsync");
    raw.read_done_ns = numbers<std::int64_t, 2>(*r, r->required("read_done_ns"), "read_done_ns");
    m.raw = raw;
  }
  f.read("dropped", m.dropped);
  return m;
}

}  // namespace

bool Omega::has_flag(std::string_view name) const {
  return std::find(flags.begin(), flags.end(), name) != flags.end();
}

Message decode(std::string_view line) {
  const ordered_json message = ordered_json::parse(line.begin(), line.end(), nullptr, false);
  if (message.is_discarded()) throw DecodeError("not JSON");
  if (!message.is_object()) throw DecodeError(fmt::format("{} is not an object", shown(message)));
  const auto cls_it = message.find("class");
  if (cls_it == message.end() || !cls_it->is_string()) {
    throw DecodeError("a message without a \"class\" string");
  }
  const std::string cls = cls_it->get<std::string>();
  const Fields f(message, cls);
  if (cls == "VERSION") {
    Version v;
    f.read("release", v.release);
    f.read("proto", v.proto);
    return v;
  }
  if (cls == "ERROR") {
    Error e;
    f.read("message", e.message);
    return e;
  }
  if (cls == "WATCH") {
    Watch w;
    f.read("enable", w.enable);
    f.read("rate_hz", w.rate_hz);
    f.read("raw", w.raw);
    return w;
  }
  if (cls == "RELOAD") return reload_from(f);
  if (cls == "OMEGA") return omega_from(f);
  if (cls == "STATUS") return status_from(f);
  return Unknown{cls};
}

std::string_view class_of(const Message& message) {
  struct Name {
    std::string_view operator()(const Version&) const { return "VERSION"; }
    std::string_view operator()(const Status&) const { return "STATUS"; }
    std::string_view operator()(const Omega&) const { return "OMEGA"; }
    std::string_view operator()(const Watch&) const { return "WATCH"; }
    std::string_view operator()(const Reload&) const { return "RELOAD"; }
    std::string_view operator()(const Error&) const { return "ERROR"; }
    std::string_view operator()(const Unknown& u) const { return u.cls; }
  };
  return std::visit(Name{}, message);
}

std::string encode(const Version& message) {
  return dump({{"class", "VERSION"}, {"release", message.release}, {"proto", message.proto}});
}

std::string encode(const Error& message) {
  return dump({{"class", "ERROR"}, {"message", message.message}});
}

std::string encode(const Watch& message) {
  // fmt, not the JSON library, writes the rate: 20, not 20.0, as ever.
  if (!message.enable) return "{\"class\":\"WATCH\",\"enable\":false}\n";
  return fmt::format("{{\"class\":\"WATCH\",\"enable\":true,\"rate_hz\":{},\"raw\":{}}}\n",
                     message.rate_hz, message.raw);
}

ordered_json to_json(const Reload& message) {
  return {{"class", "RELOAD"},
          {"ok", message.ok},
          {"message", message.message},
          {"time", message.time}};
}

std::string encode(const Reload& message) {
  return dump(to_json(message));
}

ordered_json to_json(const Status& s) {
  ordered_json out;
  out["class"] = "STATUS";
  out["release"] = s.release;
  out["proto"] = s.proto;
  out["uptime_s"] = s.uptime_s;
  out["ready"] = s.ready;
  out["source"] = s.source;
  out["pid"] = s.pid;
  const Vec3& b = s.configuration.baseline_m;
  out["configuration"] = {{"accel_range", s.configuration.accel_range},
                          {"gyro_range", s.configuration.gyro_range},
                          {"baseline_m", {b.x(), b.y(), b.z()}}};
  out["pipeline"] = s.pipeline;
  const Status::Sampling& m = s.sampling;
  out["sampling"] = {{"rate_hz", m.rate_hz},
                     {"measured_rate_hz", m.measured_rate_hz},
                     {"chip_rate_hz", m.chip_rate_hz},
                     {"bus_khz", m.bus_khz},
                     {"max_pair_rate_hz", m.max_pair_rate_hz},
                     {"read_delay_us", m.read_delay_us},
                     {"strobe_width_us", m.strobe_width_us},
                     {"filter_delay_s", m.filter_delay_s},
                     {"pairs_estimated", m.pairs_estimated},
                     {"valid_pairs", m.valid_pairs}};
  out["output"] = {{"max_rate_hz", s.output.max_rate_hz},
                   {"messages_per_s", s.output.messages_per_s}};
  out["trigger"] = {{"mode", s.trigger.mode},
                    {"hardware_synchronous", s.trigger.hardware_synchronous}};
  const Status::Acquisition& a = s.acquisition;
  out["acquisition"] = {{"ticks", a.ticks},
                        {"pairs", a.pairs},
                        {"misaligned_pairs", a.misaligned_pairs},
                        {"late_pairs", a.late_pairs},
                        {"missed_ticks", a.missed_ticks},
                        {"overruns", a.overruns},
                        {"sensor_faults", a.sensor_faults},
                        {"recoveries", a.recoveries},
                        {"timeouts", a.timeouts},
                        {"trigger_errors", a.trigger_errors},
                        {"irregular_ticks", a.irregular_ticks}};
  out["tick_interval_error_ns"] = durations_json(s.tick_interval_error_ns);
  out["skew_ns"] = durations_json(s.skew_ns);
  ordered_json sensors = ordered_json::array();
  for (const Status::Sensor& n : s.sensors) sensors.push_back(sensor_json(n));
  out["sensors"] = std::move(sensors);
  ordered_json estimator = {{"kind", s.estimator.kind}};
  if (s.estimator.converged) estimator["converged"] = *s.estimator.converged;
  if (s.estimator.sign_unknown) estimator["sign_unknown"] = *s.estimator.sign_unknown;
  estimator["inconsistencies"] = s.estimator.inconsistencies;
  estimator["residuals"] = {{"bias_mg", s.estimator.residual_bias_mg},
                            {"scale_percent", s.estimator.residual_scale_percent},
                            {"misalignment_deg", s.estimator.residual_misalignment_deg}};
  out["estimator"] = std::move(estimator);
  const Status::Calibration& c = s.calibration;
  ordered_json calibration = {{"file", c.file}, {"applied", c.applied}};
  if (c.applied) {
    calibration["method"] = c.method;
    calibration["created_utc"] = c.created_utc;
    if (c.identity) calibration["identity"] = *c.identity;
    calibration["digest"] = c.digest;
    calibration["loaded_utc"] = c.loaded_utc;
  }
  if (c.last_reload) calibration["last_reload"] = reload_fields(*c.last_reload);
  out["calibration"] = std::move(calibration);
  if (s.clients) out["clients"] = to_json(*s.clients);
  if (s.record) {
    const Status::Record& r = *s.record;
    out["record"] = {{"active", r.active},
                     {"file", r.file},
                     {"files", r.files},
                     {"rows", r.rows},
                     {"lost", r.lost}};
    if (r.error) out["record"]["error"] = *r.error;
  }
  out["realtime"] = {{"sched_fifo", s.realtime.sched_fifo},
                     {"pinned", s.realtime.pinned},
                     {"memory_locked", s.realtime.memory_locked}};
  if (s.realtime.problems) out["realtime"]["problems"] = *s.realtime.problems;
  if (s.simulation) out["simulation"] = to_json(*s.simulation);
  return out;
}

std::string encode(const Status& message) {
  return dump(to_json(message));
}

std::string watch_request(std::optional<double> rate_hz, bool raw) {
  ordered_json request = {{"cmd", "watch"}};
  if (rate_hz) request["rate_hz"] = *rate_hz;
  if (raw) request["raw"] = true;
  return request.dump();
}

}  // namespace omega::protocol
