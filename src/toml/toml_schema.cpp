#include "omega/toml_schema.hpp"

#include <cmath>
#include <sstream>

#include "omega/names.hpp"

namespace omega::toml_schema {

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
    case toml::node_type::none: break;
  }
  return "nothing";
}

namespace {

template <typename T>
std::optional<T> refuse(const toml::node& node, Fault& fault, std::string_view problem) {
  fault = Fault{&node, {}, problem};
  return std::nullopt;
}

}  // namespace

std::optional<double> finite_number(const toml::node& node, Fault& fault) {
  double value = 0.0;
  if (const auto* f = node.as_floating_point()) {
    value = f->get();
  } else if (const auto* i = node.as_integer()) {
    value = static_cast<double>(i->get());
  } else {
    return refuse<double>(node, fault, "wrong type");
  }
  if (!std::isfinite(value)) return refuse<double>(node, fault, "not a finite number");
  return value;
}

std::optional<std::int64_t> integer(const toml::node& node, Fault& fault) {
  if (const auto* i = node.as_integer()) return i->get();
  return refuse<std::int64_t>(node, fault, "wrong type");
}

std::optional<std::string> string(const toml::node& node, Fault& fault) {
  if (const auto* s = node.as_string()) return s->get();
  return refuse<std::string>(node, fault, "wrong type");
}

std::optional<bool> boolean(const toml::node& node, Fault& fault) {
  if (const auto* b = node.as_boolean()) return b->get();
  return refuse<bool>(node, fault, "wrong type");
}

namespace {

/// An array of exactly three elements, each read by `element` into out(k);
/// a refused element's index is prepended to the fault's.
template <typename Out, typename Element>
std::optional<Out> three(const toml::node& node, Fault& fault, std::string_view length_problem,
                         Element element) {
  const toml::array* array = node.as_array();
  if (array == nullptr) return refuse<Out>(node, fault, "wrong type");
  if (array->size() != 3) return refuse<Out>(node, fault, length_problem);
  Out out;
  for (std::size_t k = 0; k < 3; ++k) {
    if (!element(*array->get(k), out, static_cast<Eigen::Index>(k))) {
      fault.index = "[" + std::to_string(k) + "]" + fault.index;
      return std::nullopt;
    }
  }
  return out;
}

}  // namespace

std::optional<Vec3> vec3(const toml::node& node, Fault& fault) {
  return three<Vec3>(node, fault, "wrong length",
                     [&fault](const toml::node& item, Vec3& out, Eigen::Index k) {
                       const std::optional<double> x = finite_number(item, fault);
                       if (x) out(k) = *x;
                       return x.has_value();
                     });
}

std::optional<Mat3> mat3(const toml::node& node, Fault& fault) {
  return three<Mat3>(node, fault, "wrong number of rows",
                     [&fault](const toml::node& item, Mat3& out, Eigen::Index r) {
                       const std::optional<Vec3> row = vec3(item, fault);
                       if (row) out.row(r) = row->transpose();
                       return row.has_value();
                     });
}

std::vector<UnknownKey> unknown_keys(const toml::table& table,
                                     std::span<const std::string_view> known) {
  std::vector<UnknownKey> out;
  for (const auto& [key, node] : table) {
    const std::string_view name = key.str();
    bool is_known = false;
    for (const std::string_view k : known) is_known = is_known || k == name;
    if (is_known) continue;
    out.push_back(UnknownKey{name, &node, key.source(), closest_name(name, known)});
  }
  return out;
}

std::string join(std::span<const std::string_view> names) {
  std::string out;
  for (const std::string_view name : names) {
    if (!out.empty()) out += ", ";
    out += name;
  }
  return out;
}

}  // namespace omega::toml_schema
