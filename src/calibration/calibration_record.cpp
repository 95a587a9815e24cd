// The calibration record's reader (see calibration_record.hpp for the
// layout), its configuration check and its digest. The validity rules it
// shares with the writer (calibration_record_writer.cpp) are in
// record_rules.hpp.
#include <toml++/toml.h>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <span>
#include <sstream>

#include "omega/calibration_record.hpp"
#include "omega/toml_schema.hpp"
#include "record_rules.hpp"

namespace omega {

namespace {

using namespace calibration_detail;

// The value as written in TOML, shortened, and what type it is.
std::string describe(const toml::node& n) {
  if (n.is_table()) return "a table";
  std::ostringstream os;
  n.visit([&os](const auto& v) { os << v; });
  std::string text = os.str();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text + " (" + std::string(toml_schema::type_name(n)) + ")";
}

class Reader {
 public:
  explicit Reader(std::string_view source) : source_(source) {}

  [[noreturn]] void fail(const toml::node& at, const std::string& path, std::string_view problem,
                         std::string_view allowed) const {
    throw CalibrationError(where(at) + path + ": " + std::string(problem) + "; got " +
                           describe(at) + ". Allowed: " + std::string(allowed) + ".");
  }

  [[noreturn]] void fail_missing(const toml::table& parent, const std::string& path,
                                 std::string_view allowed) const {
    throw CalibrationError(where(parent) + path + ": missing (in the table that starts here). " +
                           "Allowed: " + std::string(allowed) + ".");
  }

  const toml::node& require(const toml::table& t, std::string_view key, const std::string& path,
                            std::string_view allowed) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) fail_missing(t, path, allowed);
    return *n;
  }

  void only_keys(const toml::table& t, const std::string& path,
                 std::initializer_list<std::string_view> keys) const {
    const std::span<const std::string_view> known(keys.begin(), keys.size());
    for (const toml_schema::UnknownKey& unknown : toml_schema::unknown_keys(t, known)) {
      fail(*unknown.node, join(path, unknown.key), "unknown key (misspelt?)",
           "in " + (path.empty() ? std::string("the top level") : path) + " only " +
               toml_schema::join(known));
    }
  }

  const toml::table& table(const toml::node& n, const std::string& path,
                           std::string_view allowed) const {
    if (!n.is_table()) fail(n, path, "wrong type", allowed);
    return *n.as_table();
  }

  double number(const toml::node& n, const std::string& path, std::string_view allowed) const {
    return value(toml_schema::finite_number, n, path, allowed);
  }
  std::int64_t integer(const toml::node& n, const std::string& path,
                       std::string_view allowed) const {
    return value(toml_schema::integer, n, path, allowed);
  }
  std::string string(const toml::node& n, const std::string& path, std::string_view allowed) const {
    return value(toml_schema::string, n, path, allowed);
  }
  Vec3 vec3(const toml::node& n, const std::string& path, std::string_view allowed) const {
    return value(toml_schema::vec3, n, path, allowed);
  }
  Mat3 mat3(const toml::node& n, const std::string& path, std::string_view allowed) const {
    return value(toml_schema::mat3, n, path, allowed);
  }

  static std::string join(const std::string& path, std::string_view key) {
    return path.empty() ? std::string(key) : path + "." + std::string(key);
  }
  static std::string index(std::size_t i) { return "[" + std::to_string(i) + "]"; }

 private:
  /// The value read by toml_schema, or the first problem with it, thrown.
  template <typename T>
  T value(std::optional<T> (*read)(const toml::node&, toml_schema::Fault&), const toml::node& n,
          const std::string& path, std::string_view allowed) const {
    toml_schema::Fault fault;
    std::optional<T> v = read(n, fault);
    if (!v) fail(*fault.node, path + fault.index, fault.problem, allowed);
    return std::move(*v);
  }

  std::string where(const toml::node& n) const {
    return source_ + ":" + std::to_string(n.source().begin.line) + ": ";
  }
  std::string source_;
};

constexpr std::string_view kVersionAllowed =
    "an integer from 1 to the newest format this omegad reads, 1";
constexpr std::string_view kDateAllowed = "a UTC date-time such as 2024-05-01T12:00:00Z";
constexpr std::string_view kRateAllowed = "a finite number > 0 (Hz)";
constexpr std::string_view kBaselineAllowed = "an array of 3 finite numbers (metres)";
constexpr std::string_view kAddressAllowed =
    "an integer I2C address from 0x08 to 0x77, different for the two sensors (MPU-9150: 0x68 "
    "with AD0 low, 0x69 with AD0 high)";
constexpr std::string_view kSensorsAllowed =
    "an array of exactly 2 tables [[sensor]], sensor 1 (0x68) then sensor 2 (0x69)";
constexpr std::string_view kMatrixAllowed =
    "an array of 3 rows, each an array of 3 finite numbers, forming an invertible matrix (an "
    "in-plane accelerometer fit may drop one axis)";
constexpr std::string_view kConditionAllowed = "a finite number >= 1";

int read_version(const Reader& rd, const toml::table& root) {
  const toml::node& n = rd.require(root, "format_version", "format_version", kVersionAllowed);
  const std::int64_t v = rd.integer(n, "format_version", kVersionAllowed);
  if (v > kCalibrationFormatVersion) {
    rd.fail(n, "format_version",
            "the file is in a newer format than this omegad reads (up to " +
                std::to_string(kCalibrationFormatVersion) +
                "); use the omegad that wrote it, or calibrate again with this one",
            kVersionAllowed);
  }
  if (v < 1) rd.fail(n, "format_version", "no such format version", kVersionAllowed);
  return static_cast<int>(v);
}

std::chrono::sys_seconds read_date(const Reader& rd, const toml::node& n, const std::string& path) {
  const auto* dt = n.as_date_time();
  if (dt == nullptr) rd.fail(n, path, "wrong type", kDateAllowed);
  const toml::date_time& v = dt->get();
  if (!v.offset) rd.fail(n, path, "a local date-time has no time zone", kDateAllowed);
  if (v.offset->minutes != 0) rd.fail(n, path, "not in UTC", kDateAllowed);
  // Sub-second digits are dropped: the record keeps the date to the second.
  const std::chrono::year_month_day ymd{std::chrono::year{v.date.year},
                                        std::chrono::month{v.date.month},
                                        std::chrono::day{v.date.day}};
  return std::chrono::sys_days{ymd} + std::chrono::hours{v.time.hour} +
         std::chrono::minutes{v.time.minute} + std::chrono::seconds{v.time.second};
}

CalibrationConfig read_configuration(const Reader& rd, const toml::table& root) {
  constexpr std::string_view kAllowed = "a table [configuration] (its keys are optional)";
  const toml::table& t = rd.table(rd.require(root, "configuration", "configuration", kAllowed),
                                  "configuration", kAllowed);
  rd.only_keys(t, "configuration",
               {"identity", "accel_range", "gyro_range", "sample_rate_hz", "baseline_m"});
  CalibrationConfig cfg;
  if (const toml::node* n = t.get("identity")) {
    cfg.identity = rd.string(*n, "configuration.identity", "a string");
  }
  if (const toml::node* n = t.get("accel_range")) {
    const std::string allowed = one_of<AccelRange>(kAccelRangeNames);
    const std::string text = rd.string(*n, "configuration.accel_range", allowed);
    cfg.accel_range = parse_accel_range(text);
    if (!cfg.accel_range) {
      rd.fail(*n, "configuration.accel_range", "no such range", allowed);
    }
  }
  if (const toml::node* n = t.get("gyro_range")) {
    // An integer 250 is accepted as well as the string "250".
    const std::string allowed = one_of<GyroRange>(kGyroRangeNames) + " (degrees per second)";
    const std::string text = n->is_integer() ? std::to_string(n->as_integer()->get())
                                             : rd.string(*n, "configuration.gyro_range", allowed);
    cfg.gyro_range = parse_gyro_range(text);
    if (!cfg.gyro_range) rd.fail(*n, "configuration.gyro_range", "no such range", allowed);
  }
  if (const toml::node* n = t.get("sample_rate_hz")) {
    cfg.sample_rate_hz = rd.number(*n, "configuration.sample_rate_hz", kRateAllowed);
    if (!(*cfg.sample_rate_hz > 0.0)) {
      rd.fail(*n, "configuration.sample_rate_hz", "not > 0", kRateAllowed);
    }
  }
  if (const toml::node* n = t.get("baseline_m")) {
    cfg.baseline_m = rd.vec3(*n, "configuration.baseline_m", kBaselineAllowed);
  }
  return cfg;
}

FitReport read_fit(const Reader& rd, const toml::node& node, const std::string& path,
                   const Channel& ch) {
  const std::string unit(ch.unit);
  const std::string rms_key = "rms_residual_" + unit;
  const std::string poses_key = "pose_residuals_" + unit;
  const std::string rms_allowed = "a finite number >= 0 (" + std::string(ch.unit_text) + ")";
  const std::string poses_allowed =
      "an array of at least 4 entries, each an array of 3 finite "
      "numbers (" +
      std::string(ch.unit_text) + ")";
  const toml::table& t = rd.table(node, path, "a table [[...fit]]");
  rd.only_keys(t, path, {"method", rms_key, "condition_number", poses_key});

  FitReport fit;
  const std::string allowed_methods = method_names();
  const toml::node& m = rd.require(t, "method", path + ".method", allowed_methods);
  const auto method = parse_method(rd.string(m, path + ".method", allowed_methods));
  if (!method) rd.fail(m, path + ".method", "no such method", allowed_methods);
  fit.method = *method;

  const toml::node& rms = rd.require(t, rms_key, Reader::join(path, rms_key), rms_allowed);
  fit.rms_residual = rd.number(rms, Reader::join(path, rms_key), rms_allowed);
  if (fit.rms_residual < 0.0) rd.fail(rms, Reader::join(path, rms_key), "negative", rms_allowed);

  const toml::node& cond =
      rd.require(t, "condition_number", path + ".condition_number", kConditionAllowed);
  fit.condition_number = rd.number(cond, path + ".condition_number", kConditionAllowed);
  if (fit.condition_number < 1.0) {
    rd.fail(cond, path + ".condition_number", "less than 1", kConditionAllowed);
  }

  const std::string poses_path = Reader::join(path, poses_key);
  const toml::node& poses = rd.require(t, poses_key, poses_path, poses_allowed);
  const toml::array* a = poses.as_array();
  if (a == nullptr) rd.fail(poses, poses_path, "wrong type", poses_allowed);
  if (a->size() < kMinPoses) rd.fail(poses, poses_path, "too few poses", poses_allowed);
  for (std::size_t k = 0; k < a->size(); ++k) {
    fit.pose_residuals.push_back(rd.vec3(*a->get(k), poses_path + Reader::index(k), poses_allowed));
  }
  return fit;
}

void read_channel(const Reader& rd, const toml::table& sensor, const std::string& sensor_at,
                  const Channel& ch, AffineMap& map, std::vector<FitReport>& fits) {
  const std::string path = sensor_at + "." + std::string(ch.name);
  const std::string offset_key = "offset_" + std::string(ch.unit);
  const std::string table_allowed = "a table [sensor." + std::string(ch.name) + "] with matrix, " +
                                    offset_key + " and optional [[sensor." + std::string(ch.name) +
                                    ".fit]]";
  const toml::table& t =
      rd.table(rd.require(sensor, ch.name, path, table_allowed), path, table_allowed);
  rd.only_keys(t, path, {"matrix", offset_key, "fit"});

  const toml::node& matrix = rd.require(t, "matrix", path + ".matrix", kMatrixAllowed);
  map.matrix = rd.mat3(matrix, path + ".matrix", kMatrixAllowed);
  const std::string offset_allowed =
      "an array of 3 finite numbers (" + std::string(ch.unit_text) + ")";
  map.offset = rd.vec3(rd.require(t, offset_key, Reader::join(path, offset_key), offset_allowed),
                       Reader::join(path, offset_key), offset_allowed);

  if (const toml::node* f = t.get("fit")) {
    const toml::array* a = f->as_array();
    constexpr std::string_view kFitsAllowed = "an array of tables [[...fit]]";
    if (a == nullptr) rd.fail(*f, path + ".fit", "wrong type", kFitsAllowed);
    for (std::size_t k = 0; k < a->size(); ++k) {
      fits.push_back(read_fit(rd, *a->get(k), path + ".fit" + Reader::index(k), ch));
    }
  }
  // Checked last: whether a singular matrix is allowed depends on the fits.
  const bool may_drop = &ch == &kAccel && includes_in_plane(fits);
  if (const std::string p = matrix_problem(map.matrix, may_drop); !p.empty()) {
    rd.fail(matrix, path + ".matrix", p, kMatrixAllowed);
  }
}

}  // namespace

CalibrationRecord parse_calibration_toml(std::string_view text, std::string_view source_name) {
  toml::table root;
  try {
    root = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    throw CalibrationError(std::string(source_name) + ":" + std::to_string(e.source().begin.line) +
                           ":" + std::to_string(e.source().begin.column) +
                           ": not valid TOML: " + std::string(e.description()) + ".");
  }
  const Reader rd(source_name);
  read_version(rd, root);  // first: a newer file may differ in anything else
  rd.only_keys(root, "", {"format_version", "method", "created_utc", "configuration", "sensor"});

  CalibrationRecord rec;
  const std::string allowed_methods = method_names();
  const toml::node& method = rd.require(root, "method", "method", allowed_methods);
  const auto m = parse_method(rd.string(method, "method", allowed_methods));
  if (!m) rd.fail(method, "method", "no such method", allowed_methods);
  rec.method = *m;
  rec.created_utc =
      read_date(rd, rd.require(root, "created_utc", "created_utc", kDateAllowed), "created_utc");
  rec.configuration = read_configuration(rd, root);

  const toml::node& sensors_node = rd.require(root, "sensor", "sensor", kSensorsAllowed);
  const toml::array* sensors = sensors_node.as_array();
  if (sensors == nullptr || !sensors->is_array_of_tables()) {
    rd.fail(sensors_node, "sensor", "wrong type", kSensorsAllowed);
  }
  if (sensors->size() != 2) {
    rd.fail(sensors_node, "sensor",
            "wrong number of sensors (" + std::to_string(sensors->size()) + ")", kSensorsAllowed);
  }
  for (std::size_t i = 0; i < 2; ++i) {
    const std::string at = sensor_path(i);
    const toml::table& s = *sensors->get(i)->as_table();
    rd.only_keys(s, at, {"address", "accel", "gyro"});
    const toml::node& a = rd.require(s, "address", at + ".address", kAddressAllowed);
    const std::int64_t address = rd.integer(a, at + ".address", kAddressAllowed);
    if (const std::string p = address_problem(address); !p.empty()) {
      rd.fail(a, at + ".address", p, kAddressAllowed);
    }
    rec.addresses[i] = static_cast<std::uint8_t>(address);
    if (i == 1 && rec.addresses[1] == rec.addresses[0]) {
      rd.fail(a, at + ".address", "the same as sensor 1's", kAddressAllowed);
    }
    read_channel(rd, s, at, kAccel, rec.set.accel[i], rec.accel_fits[i]);
    read_channel(rd, s, at, kGyro, rec.set.gyro[i], rec.gyro_fits[i]);
  }
  return rec;
}

std::optional<std::string> configuration_mismatch(const CalibrationConfig& recorded,
                                                  const CalibrationConfig& running) {
  std::string out;
  const auto add = [&out](std::string_view key, const std::string& was, const std::string& is) {
    out += (out.empty() ? "" : "; ") + std::string(key) + " was " + was + " at calibration, is " +
           is + " now";
  };
  const auto quoted = [](std::string_view s) { return '"' + std::string(s) + '"'; };
  const auto number = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return std::string(buf);
  };
  const auto vector = [&number](const Vec3& v) {
    return "[" + number(v.x()) + ", " + number(v.y()) + ", " + number(v.z()) + "]";
  };
  if (!recorded.identity.empty() && !running.identity.empty() &&
      recorded.identity != running.identity) {
    add("identity", quoted(recorded.identity), quoted(running.identity));
  }
  if (recorded.accel_range && running.accel_range &&
      *recorded.accel_range != *running.accel_range) {
    add("accel_range", quoted(to_string(*recorded.accel_range)),
        quoted(to_string(*running.accel_range)));
  }
  if (recorded.gyro_range && running.gyro_range && *recorded.gyro_range != *running.gyro_range) {
    add("gyro_range", quoted(to_string(*recorded.gyro_range)),
        quoted(to_string(*running.gyro_range)));
  }
  if (recorded.sample_rate_hz && running.sample_rate_hz &&
      std::abs(*recorded.sample_rate_hz - *running.sample_rate_hz) >
          1e-9 * std::abs(*recorded.sample_rate_hz)) {
    add("sample_rate_hz", number(*recorded.sample_rate_hz), number(*running.sample_rate_hz));
  }
  if (recorded.baseline_m && running.baseline_m &&
      (*recorded.baseline_m - *running.baseline_m).cwiseAbs().maxCoeff() > 1e-6) {
    add("baseline_m", vector(*recorded.baseline_m), vector(*running.baseline_m));
  }
  if (out.empty()) return std::nullopt;
  return out;
}

std::string fnv1a64_hex(std::string_view bytes) {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (const char c : bytes) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 0x100000001b3ULL;
  }
  std::array<char, 17> hex{};
  std::snprintf(hex.data(), hex.size(), "%016llx", static_cast<unsigned long long>(hash));
  return std::string(hex.data(), 16);
}

}  // namespace omega
