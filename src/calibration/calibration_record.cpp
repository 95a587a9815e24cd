// TOML form of the calibration record (see calibration_record.hpp for the
// layout). One set of validity rules serves both directions, so that nothing
// is ever written that could not be read back.
#include <toml++/toml.h>
#include <Eigen/SVD>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <span>
#include <sstream>

#include "omega/calibration_record.hpp"
#include "omega/toml_schema.hpp"
#include "pose_spread.hpp"

namespace omega {

namespace {

using namespace std::string_view_literals;

constexpr std::array<CalibrationMethod, 6> kAllMethods{
    CalibrationMethod::kGeneralSensorModel, CalibrationMethod::kGeneralCorrectionModel,
    CalibrationMethod::kSixPosition,        CalibrationMethod::kInPlane,
    CalibrationMethod::kRelative,           CalibrationMethod::kStillGyroBias};

// A matrix whose singular values differ by more than this is no calibration
// of a working sensor; it would amplify noise a million-fold in some direction.
constexpr double kMinMatrixRcond = 1e-6;
// Valid 7-bit I2C addresses outside the reserved ranges (I2C-bus spec, 3.1.12).
constexpr std::int64_t kMinI2cAddress = 0x08;
constexpr std::int64_t kMaxI2cAddress = 0x77;

// ---- Validity rules shared by writer and reader. Each returns the problem,
// or an empty string.

std::string matrix_problem(const Mat3& m, bool may_drop_one_axis) {
  if (!m.allFinite()) return "has a non-finite entry";
  const Vec3 s = calibration_detail::singular_values(m);
  if (s(0) > 0.0 && s(2) >= kMinMatrixRcond * s(0)) return {};
  if (may_drop_one_axis && s(0) > 0.0 && s(1) >= kMinMatrixRcond * s(0)) return {};
  char buf[160];
  std::snprintf(buf, sizeof buf, "is singular (singular values %g, %g, %g)", s(0), s(1), s(2));
  return std::string(buf) +
         (may_drop_one_axis ? ": even the in-plane method keeps two axes"
                            : ": a calibration matrix must be invertible (only an accelerometer "
                              "map fitted with the in-plane method may drop one axis)");
}

bool includes_in_plane(const std::vector<FitReport>& fits) {
  for (const FitReport& f : fits) {
    if (f.method == CalibrationMethod::kInPlane) return true;
  }
  return false;
}

std::string address_problem(std::int64_t address) {
  if (address >= kMinI2cAddress && address <= kMaxI2cAddress) return {};
  return "is not a usable 7-bit I2C address";
}

std::string fit_problem(const FitReport& fit) {
  if (!(std::isfinite(fit.rms_residual) && fit.rms_residual >= 0.0)) {
    return "rms residual must be a finite number >= 0";
  }
  if (!(std::isfinite(fit.condition_number) && fit.condition_number >= 1.0)) {
    return "condition number must be a finite number >= 1";
  }
  if (fit.pose_residuals.size() < kMinPoses) return "a fit has at least 4 pose residuals";
  for (const Vec3& r : fit.pose_residuals) {
    if (!r.allFinite()) return "pose residuals must be finite";
  }
  return {};
}

std::optional<CalibrationMethod> parse_method(std::string_view name) {
  for (CalibrationMethod m : kAllMethods) {
    if (to_string(m) == name) return m;
  }
  return std::nullopt;
}

std::string method_names() {
  std::string out = "one of ";
  for (std::size_t i = 0; i < kAllMethods.size(); ++i) {
    if (i > 0) out += i + 1 == kAllMethods.size() ? " or " : ", ";
    out += '"' + std::string(to_string(kAllMethods[i])) + '"';
  }
  return out;
}

std::string sensor_path(std::size_t i) {
  return "sensor[" + std::to_string(i) + "]";
}

struct Channel {
  std::string_view name;  // "accel" / "gyro"
  std::string_view unit;  // key suffix: "mps2" / "radps"
  std::string_view unit_text;
};
constexpr Channel kAccel{"accel", "mps2", "m/s^2"};
constexpr Channel kGyro{"gyro", "radps", "rad/s"};

// ---- Writer. The text is emitted directly rather than through toml++'s
// formatter, for a stable key order, comments, and floats in their shortest
// exact form (toml++ 3.3 prints 0.533 as 0.53300000000000003). The reader
// (toml++) is what checks it: every record written is parsed back in tests.

std::string toml_float(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  std::string out(buf, res.ptr);
  if (out.find_first_of(".e") == std::string::npos) out += ".0";  // TOML floats need one
  return out;
}

std::string toml_string(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
          char esc[8];
          std::snprintf(esc, sizeof esc, "\\u%04x", static_cast<unsigned>(c));
          out += esc;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string toml_vec3(const Vec3& v) {
  return "[" + toml_float(v.x()) + ", " + toml_float(v.y()) + ", " + toml_float(v.z()) + "]";
}

void write_channel(std::string& out, const Channel& ch, const AffineMap& map,
                   const std::vector<FitReport>& fits) {
  const std::string unit(ch.unit);
  out += "\n[sensor." + std::string(ch.name) + "]\nmatrix = [\n";
  for (int r = 0; r < 3; ++r) out += "  " + toml_vec3(map.matrix.row(r).transpose()) + ",\n";
  out += "]\noffset_" + unit + " = " + toml_vec3(map.offset) + "\n";
  for (const FitReport& f : fits) {
    out += "\n[[sensor." + std::string(ch.name) + ".fit]]\n";
    out += "method = " + toml_string(to_string(f.method)) + "\n";
    out += "rms_residual_" + unit + " = " + toml_float(f.rms_residual) + "\n";
    out += "condition_number = " + toml_float(f.condition_number) + "\n";
    out += "pose_residuals_" + unit + " = [\n";
    for (const Vec3& r : f.pose_residuals) out += "  " + toml_vec3(r) + ",\n";
    out += "]\n";
  }
}

std::string toml_date_time(std::chrono::sys_seconds t) {
  const auto day = std::chrono::floor<std::chrono::days>(t);
  const std::chrono::year_month_day ymd{day};
  const std::chrono::hh_mm_ss<std::chrono::seconds> hms{t - day};
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02u-%02uT%02d:%02d:%02dZ", static_cast<int>(ymd.year()),
                static_cast<unsigned>(ymd.month()), static_cast<unsigned>(ymd.day()),
                static_cast<int>(hms.hours().count()), static_cast<int>(hms.minutes().count()),
                static_cast<int>(hms.seconds().count()));
  return buf;
}

[[noreturn]] void refuse_write(const std::string& path, const std::string& problem) {
  throw CalibrationError("cannot write calibration record: " + path + " " + problem + ".");
}

void check_writable(const CalibrationRecord& rec) {
  const std::chrono::year year =
      std::chrono::year_month_day{std::chrono::floor<std::chrono::days>(rec.created_utc)}.year();
  if (year < std::chrono::year{1} || year > std::chrono::year{9999}) {
    refuse_write("created_utc", "must lie in the years 1 to 9999 (TOML dates have four digits)");
  }
  const CalibrationConfig& cfg = rec.configuration;
  if (cfg.sample_rate_hz && !(std::isfinite(*cfg.sample_rate_hz) && *cfg.sample_rate_hz > 0.0)) {
    refuse_write("configuration.sample_rate_hz", "must be a finite number > 0");
  }
  if (cfg.baseline_m && !cfg.baseline_m->allFinite()) {
    refuse_write("configuration.baseline_m", "must be finite");
  }
  if (rec.addresses[0] == rec.addresses[1]) {
    refuse_write("sensor[1].address",
                 "equals sensor 1's; the two sensors need different addresses");
  }
  for (std::size_t i = 0; i < 2; ++i) {
    const std::string at = sensor_path(i);
    if (const std::string p = address_problem(rec.addresses[i]); !p.empty()) {
      refuse_write(at + ".address", p);
    }
    for (const Channel* ch : {&kAccel, &kGyro}) {
      const bool accel = ch == &kAccel;
      const AffineMap& map = accel ? rec.set.accel[i] : rec.set.gyro[i];
      const std::vector<FitReport>& fits = accel ? rec.accel_fits[i] : rec.gyro_fits[i];
      const std::string path = at + "." + std::string(ch->name);
      if (const std::string p = matrix_problem(map.matrix, accel && includes_in_plane(fits));
          !p.empty()) {
        refuse_write(path + ".matrix", p);
      }
      if (!map.offset.allFinite()) refuse_write(path + ".offset", "must be finite");
      for (std::size_t k = 0; k < fits.size(); ++k) {
        if (const std::string p = fit_problem(fits[k]); !p.empty()) {
          refuse_write(path + ".fit[" + std::to_string(k) + "]", p);
        }
      }
    }
  }
}

// ---- Reader.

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

std::string write_calibration_toml(const CalibrationRecord& record) {
  check_writable(record);
  std::string out =
      "# omegad calibration record: corrected = matrix * reading + offset, per sensor and\n"
      "# channel, in SI units (m/s^2, rad/s). Layout: include/omega/calibration_record.hpp.\n";
  out += "format_version = " + std::to_string(kCalibrationFormatVersion) + "\n";
  out += "method = " + toml_string(to_string(record.method)) + "\n";
  out += "created_utc = " + toml_date_time(record.created_utc) + "\n";

  const CalibrationConfig& cfg = record.configuration;
  out += "\n[configuration]\n";
  if (!cfg.identity.empty()) out += "identity = " + toml_string(cfg.identity) + "\n";
  if (cfg.accel_range) out += "accel_range = " + toml_string(to_string(*cfg.accel_range)) + "\n";
  if (cfg.gyro_range) {
    out += "gyro_range = " + toml_string(to_string(*cfg.gyro_range)) + "  # degrees/s\n";
  }
  if (cfg.sample_rate_hz) out += "sample_rate_hz = " + toml_float(*cfg.sample_rate_hz) + "\n";
  if (cfg.baseline_m) out += "baseline_m = " + toml_vec3(*cfg.baseline_m) + "  # p2 - p1\n";

  for (std::size_t i = 0; i < 2; ++i) {
    char address[8];
    std::snprintf(address, sizeof address, "0x%02x", static_cast<unsigned>(record.addresses[i]));
    out += "\n# Sensor " + std::to_string(i + 1) + "\n[[sensor]]\naddress = " + address + "\n";
    write_channel(out, kAccel, record.set.accel[i], record.accel_fits[i]);
    write_channel(out, kGyro, record.set.gyro[i], record.gyro_fits[i]);
  }
  // The last guard of "never write what cannot be read back" (for example an
  // identity that is not valid UTF-8).
  try {
    (void)parse_calibration_toml(out, "the record being written");
  } catch (const CalibrationError& e) {
    throw CalibrationError(
        std::string("cannot write calibration record: it would not read back: ") + e.what());
  }
  return out;
}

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
