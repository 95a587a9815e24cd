#include "omegad/toml_reader.hpp"

#include <algorithm>
#include <optional>

namespace omega::service {

void Errors::add(const toml::source_region& where, std::string key, std::string message) {
  errors_.push_back(
      ConfigError{file_, where.begin.line, where.begin.column, std::move(key), std::move(message)});
}

void Errors::add(std::string key, std::string message) {
  errors_.push_back(ConfigError{file_, 0, 0, std::move(key), std::move(message)});
}

std::vector<ConfigError> Errors::take() {
  std::stable_sort(errors_.begin(), errors_.end(), [](const auto& a, const auto& b) {
    return std::pair(a.line, a.column) < std::pair(b.line, b.column);
  });
  return std::move(errors_);
}

void TableReader::boolean(std::string_view key, bool& out) {
  const toml::node* node = find(key);
  if (node == nullptr) return;
  toml_schema::Fault fault;
  if (const std::optional<bool> value = toml_schema::boolean(*node, fault)) {
    out = *value;
  } else {
    wrong(*node, key, "true or false");
  }
}

void TableReader::number(std::string_view key, double& out, double min, double max,
                         std::string_view unit, bool min_open) {
  const toml::node* node = find(key);
  if (node == nullptr) return;
  toml_schema::Fault fault;
  const std::optional<double> value = toml_schema::finite_number(*node, fault);
  const std::string allowed =
      fmt::format("a number {} {} and <= {}{}", min_open ? ">" : ">=", min, max, unit);
  if (!value || *value > max || *value < min || (min_open && *value == min)) {
    wrong(*node, key, allowed);
    return;
  }
  out = *value;
}

void TableReader::string(std::string_view key, std::string& out, bool allow_empty) {
  const toml::node* node = find(key);
  if (node == nullptr) return;
  toml_schema::Fault fault;
  std::optional<std::string> value = toml_schema::string(*node, fault);
  if (!value || (!allow_empty && value->empty())) {
    wrong(*node, key, allow_empty ? "a string" : "a non-empty string");
    return;
  }
  out = std::move(*value);
}

void TableReader::vec3(std::string_view key, Vec3& out, std::string_view unit) {
  const toml::node* node = find(key);
  if (node == nullptr) return;
  toml_schema::Fault fault;
  const std::optional<Vec3> v = toml_schema::vec3(*node, fault);
  if (!v) {
    wrong(*node, key, fmt::format("an array of three numbers [x, y, z]{}", unit));
    return;
  }
  out = *v;
}

std::string TableReader::dotted(std::string_view key) const {
  return name_.empty() ? std::string(key) : fmt::format("{}.{}", name_, key);
}

void TableReader::wrong(const toml::node& node, std::string_view key, std::string_view allowed) {
  errors_.add(node.source(), dotted(key),
              fmt::format("{} given ({}); allowed: {}", render(node), type_name(node), allowed));
}

const toml::node* TableReader::find(std::string_view key) {
  known_.push_back(key);
  if (table_ == nullptr) return nullptr;
  return table_->get(key);
}

void TableReader::report_unknown() {
  if (table_ == nullptr) return;
  for (const toml_schema::UnknownKey& unknown : toml_schema::unknown_keys(*table_, known_)) {
    std::string message = fmt::format("unknown key (value {}); known keys here: {}",
                                      render(*unknown.node), toml_schema::join(known_));
    if (!unknown.closest.empty()) message += fmt::format("; did you mean \"{}\"?", unknown.closest);
    errors_.add(unknown.where, dotted(unknown.key), std::move(message));
  }
}

}  // namespace omega::service
