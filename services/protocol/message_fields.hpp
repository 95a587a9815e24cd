// How the protocol's messages are read and written, field by field: shared
// by messages.cpp (the small messages and OMEGA) and status_message.cpp
// (STATUS). Private to services/protocol.
#pragma once

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "protocol/messages.hpp"

namespace omega::protocol::detail {

using nlohmann::ordered_json;

inline std::string dump(const ordered_json& message) {
  return message.dump(-1, ' ', false, ordered_json::error_handler_t::replace) + "\n";
}

inline std::string shown(const ordered_json& value) {
  std::string text = value.dump(-1, ' ', false, ordered_json::error_handler_t::replace);
  if (text.size() > 40) text = text.substr(0, 36) + "...";
  return text;
}

/// [x, y, z]: three numbers.
inline bool is_triple(const ordered_json& value) {
  return value.is_array() && value.size() == 3 &&
         std::all_of(value.begin(), value.end(),
                     [](const ordered_json& v) { return v.is_number(); });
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
      if (!is_triple(value)) fail(key, fmt::format("is {}, not [x, y, z]", shown(value)));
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
inline std::array<std::array<double, 3>, 2> two_triples(const Fields& at, std::string_view key) {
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

inline Reload reload_from(const Fields& f) {
  Reload r;
  f.read("ok", r.ok);
  f.read("message", r.message);
  f.read("time", r.time);
  return r;
}

inline ordered_json reload_fields(const Reload& r) {
  return {{"ok", r.ok}, {"message", r.message}, {"time", r.time}};
}

/// STATUS from its fields (status_message.cpp).
[[nodiscard]] Status decode_status(const Fields& f);

}  // namespace omega::protocol::detail
