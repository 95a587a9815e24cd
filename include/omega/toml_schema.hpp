// One reader of TOML values for every file omegad reads: the daemon's
// configuration (services/omegad/toml_reader.hpp) and the calibration record
// (src/calibration/calibration_record.cpp). What a value must be to count as
// a number, a vector or a matrix, how a value is shown back to the user and
// which keys of a table nobody asked for are decided here, once; each file's
// reader keeps only its policy (the configuration reports every problem of a
// file at once, the record stops at the first) and its wording. Pure: it
// reads parsed tables, never files.
#pragma once

#include <toml++/toml.h>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "omega/types.hpp"

namespace omega::toml_schema {

/// The value as the user wrote it: strings in double quotes, a table as
/// "a table".
[[nodiscard]] std::string render(const toml::node& node);
/// "an integer", "a number", "a string", ...: what kind of value it is.
[[nodiscard]] std::string_view type_name(const toml::node& node);

/// Why a value was refused: the node at fault (the element, for an array
/// whose element is wrong), its index path below the value ("[1]", "[2][0]";
/// empty for the value itself) and what is wrong with it.
struct Fault {
  const toml::node* node = nullptr;
  std::string index;
  std::string_view problem;
};

/// An integer or a float, finite. Problems: "wrong type", "not a finite
/// number".
[[nodiscard]] std::optional<double> finite_number(const toml::node& node, Fault& fault);
[[nodiscard]] std::optional<std::int64_t> integer(const toml::node& node, Fault& fault);
[[nodiscard]] std::optional<std::string> string(const toml::node& node, Fault& fault);
[[nodiscard]] std::optional<bool> boolean(const toml::node& node, Fault& fault);
/// An array of three finite numbers. Problems: "wrong type", "wrong length"
/// and an element's own.
[[nodiscard]] std::optional<Vec3> vec3(const toml::node& node, Fault& fault);
/// An array of three rows, each a vec3. Problems: "wrong type", "wrong
/// number of rows" and a row's own.
[[nodiscard]] std::optional<Mat3> mat3(const toml::node& node, Fault& fault);

/// A key of a table that its reader does not know, with the known key it
/// was most probably meant to be (empty when none is close).
struct UnknownKey {
  std::string_view key;
  const toml::node* node = nullptr;
  toml::source_region where;
  std::string_view closest;
};
/// The keys of `table` that are not in `known`, in the table's order.
[[nodiscard]] std::vector<UnknownKey> unknown_keys(const toml::table& table,
                                                   std::span<const std::string_view> known);

/// "a, b, c": a list of names for a message.
[[nodiscard]] std::string join(std::span<const std::string_view> names);

}  // namespace omega::toml_schema
