#include "protocol/messages.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <utility>

#include "protocol/message_fields.hpp"

namespace omega::protocol {

using namespace detail;

namespace {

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
  if (cls == "STATUS") return decode_status(f);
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
  ordered_json out = {{"class", "RELOAD"}};
  const ordered_json fields = reload_fields(message);  // named: items() must not outlive it
  for (const auto& [key, value] : fields.items()) out[key] = value;
  return out;
}

std::string encode(const Reload& message) {
  return dump(to_json(message));
}

std::string watch_request(std::optional<double> rate_hz, bool raw) {
  ordered_json request = {{"cmd", "watch"}};
  if (rate_hz) request["rate_hz"] = *rate_hz;
  if (raw) request["raw"] = true;
  return request.dump();
}

}  // namespace omega::protocol
