// The configuration's TOML reader: each key read against its type and
// range, every problem of a file collected with its line and column, and
// every key nobody asked for reported as unknown, with the known key it was
// probably meant to be. The section readers in config.cpp say what the
// schema is; the values themselves are read by omega/toml_schema.hpp, as the
// calibration record's are; this says how a problem is collected and worded.
#pragma once

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <toml++/toml.h>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "omega/names.hpp"
#include "omega/toml_schema.hpp"
#include "omega/types.hpp"
#include "omegad/config.hpp"

namespace omega::service {

using toml_schema::render;
using toml_schema::type_name;

/// Every problem found in one file, sorted by where it is.
class Errors {
 public:
  explicit Errors(std::string file) : file_(std::move(file)) {}

  void add(const toml::source_region& where, std::string key, std::string message);
  void add(std::string key, std::string message);
  [[nodiscard]] bool empty() const { return errors_.empty(); }
  std::vector<ConfigError> take();

 private:
  std::string file_;
  std::vector<ConfigError> errors_;
};

/// Reads the keys of one table, each checked against its type and range, and
/// reports every key it was not asked for as unknown.
class TableReader {
 public:
  TableReader(const toml::table* table, std::string name, Errors& errors)
      : table_(table), name_(std::move(name)), errors_(errors) {}
  TableReader(const TableReader&) = delete;
  TableReader& operator=(const TableReader&) = delete;
  ~TableReader() { report_unknown(); }

  void boolean(std::string_view key, bool& out);

  template <typename Int>
  void integer(std::string_view key, Int& out, std::int64_t min, std::int64_t max,
               std::string_view unit) {
    const toml::node* node = find(key);
    if (node == nullptr) return;
    toml_schema::Fault fault;
    const std::optional<std::int64_t> value = toml_schema::integer(*node, fault);
    if (!value || *value < min || *value > max) {
      wrong(*node, key, fmt::format("an integer {}..{}{}", min, max, unit));
      return;
    }
    out = static_cast<Int>(*value);
  }

  /// Accepts integers and floats. `min_open` excludes min itself.
  void number(std::string_view key, double& out, double min, double max, std::string_view unit,
              bool min_open = false);

  void string(std::string_view key, std::string& out, bool allow_empty = true);

  /// A value by its name, for the choices the configuration alone defines;
  /// an enum with a table of its own (omega/names.hpp) is read by named().
  template <typename E>
  void choice(std::string_view key, E& out,
              std::initializer_list<std::pair<std::string_view, E>> options) {
    std::vector<NamedValue<E>> table;
    for (const auto& [name, value] : options) table.push_back({value, name});
    named(key, out, table);
  }

  /// A value by its name in the enum's own table (omega/names.hpp);
  /// `aliases` are older spellings still read, never offered.
  template <typename E>
  void named(std::string_view key, E& out,
             std::type_identity_t<std::span<const NamedValue<E>>> table,
             std::initializer_list<NamedValue<E>> aliases = {}) {
    const toml::node* node = find(key);
    if (node == nullptr) return;
    if (const auto* text = node->as_string()) {
      std::optional<E> value = value_in(table, text->get());
      if (!value) value = value_in(std::span(aliases.begin(), aliases.size()), text->get());
      if (value) {
        out = *value;
        return;
      }
    }
    std::vector<std::string_view> names;
    for (const NamedValue<E>& entry : table) names.push_back(entry.name);
    wrong(*node, key, fmt::format("one of \"{}\"", fmt::join(names, "\", \"")));
  }

  void vec3(std::string_view key, Vec3& out, std::string_view unit);

  /// For keys with bespoke checks: the node, or null when absent.
  const toml::node* raw(std::string_view key) { return find(key); }

  [[nodiscard]] std::string dotted(std::string_view key) const;

  void wrong(const toml::node& node, std::string_view key, std::string_view allowed);

 private:
  const toml::node* find(std::string_view key);
  void report_unknown();

  const toml::table* table_;
  std::string name_;
  Errors& errors_;
  std::vector<std::string_view> known_;
};

}  // namespace omega::service
