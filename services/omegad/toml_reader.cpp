#include "omegad/toml_reader.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

namespace omega::service {
namespace {

std::string join(const std::vector<std::string_view>& names) {
  std::string out;
  for (const auto& name : names) {
    if (!out.empty()) out += ", ";
    out += name;
  }
  return out;
}

}  // namespace

std::string render(const toml::node& node) {
  std::ostringstream out;
  if (const auto* s = node.as_string()) {
    out << '"' << s->get() << '"';
  } else if (node.is_table()) {
    out << "a table";
  } else {
    node.visit([&out](const auto& value) { out << value; });
  }
  return out.str();
}

std::string_view type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    default: return "nothing";
  }
}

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
  if (const auto* value = node->as_boolean()) {
    out = value->get();
  } else {
    wrong(*node, key, "true or false");
  }
}

void TableReader::number(std::string_view key, double& out, double min, double max,
                         std::string_view unit, bool min_open) {
  const toml::node* node = find(key);
  if (node == nullptr) return;
  std::optional<double> value;
  if (const auto* f = node->as_floating_point()) value = f->get();
  if (const auto* i = node->as_integer()) value = static_cast<double>(i->get());
  const std::string allowed =
      fmt::format("a number {} {} and <= {}{}", min_open ? ">" : ">=", min, max, unit);
  if (!value || !std::isfinite(*value) || *value > max || *value < min ||
      (min_open && *value == min)) {
    wrong(*node, key, allowed);
    return;
  }
  out = *value;
}

void TableReader::string(std::string_view key, std::string& out, bool allow_empty) {
  const toml::node* node = find(key);
  if (node == nullptr) return;
  const auto* value = node->as_string();
  if (value == nullptr || (!allow_empty && value->get().empty())) {
    wrong(*node, key, allow_empty ? "a string" : "a non-empty string");
    return;
  }
  out = value->get();
}

void TableReader::vec3(std::string_view key, Vec3& out, std::string_view unit) {
  const toml::node* node = find(key);
  if (node == nullptr) return;
  const auto* array = node->as_array();
  Vec3 v;
  bool ok = array != nullptr && array->size() == 3;
  for (std::size_t i = 0; ok && i < 3; ++i) {
    const toml::node& item = *array->get(i);
    if (const auto* f = item.as_floating_point()) {
      v[static_cast<Eigen::Index>(i)] = f->get();
    } else if (const auto* n = item.as_integer()) {
      v[static_cast<Eigen::Index>(i)] = static_cast<double>(n->get());
    } else {
      ok = false;
    }
    ok = ok && std::isfinite(v[static_cast<Eigen::Index>(i)]);
  }
  if (!ok) {
    wrong(*node, key, fmt::format("an array of three numbers [x, y, z]{}", unit));
    return;
  }
  out = v;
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
  for (const auto& [key, node] : *table_) {
    const std::string_view name = key.str();
    if (std::find(known_.begin(), known_.end(), name) != known_.end()) continue;
    const std::string_view closest = closest_name(name, known_);
    std::string message =
        fmt::format("unknown key (value {}); known keys here: {}", render(node), join(known_));
    if (!closest.empty()) message += fmt::format("; did you mean \"{}\"?", closest);
    errors_.add(key.source(), dotted(name), std::move(message));
  }
}

}  // namespace omega::service
