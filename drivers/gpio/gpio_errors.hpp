// Why a GPIO line could not be opened, worded once for every backend.
//
// Each message names the chip, the line and (for a busy line) the consumer
// holding it, and says what to change: the configuration keys it points at are
// the daemon's [trigger] chip= and line=.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include "gpio/gpio_line.hpp"

namespace omega {

enum class GpioErrorKind : std::uint8_t {
  kNoChip,         ///< no such chip (or no GPIO chip at all on this machine)
  kNotAChip,       ///< the path exists but is not a GPIO character device
  kPermission,     ///< the chip exists but we may not open it or request the line
  kNoLine,         ///< the chip has no line with that offset or name
  kBusy,           ///< another consumer holds the line (EBUSY)
  kRequestFailed,  ///< any other refusal of the request
};

class GpioLineError : public std::runtime_error {
 public:
  GpioLineError(GpioErrorKind kind, GpioLineSpec spec, std::string holder,
                const std::string& message)
      : std::runtime_error(message),
        kind_(kind),
        spec_(std::move(spec)),
        holder_(std::move(holder)) {}
  [[nodiscard]] GpioErrorKind kind() const noexcept { return kind_; }
  [[nodiscard]] const GpioLineSpec& spec() const noexcept { return spec_; }
  /// The consumer holding a busy line ("" when unnamed or not a kBusy error).
  [[nodiscard]] const std::string& holder() const noexcept { return holder_; }

 private:
  GpioErrorKind kind_;
  GpioLineSpec spec_;
  std::string holder_;
};

/// `errno_text` is strerror's wording of the failure; `any_chip_present` says
/// whether the machine has any /dev/gpiochip* at all.
GpioLineError gpio_no_chip_error(const GpioLineSpec& spec, std::string_view errno_text,
                                 bool any_chip_present);
GpioLineError gpio_not_a_chip_error(const GpioLineSpec& spec, std::string_view errno_text);
GpioLineError gpio_permission_error(const GpioLineSpec& spec, std::string_view what);
/// `chip_label` and `num_lines` describe the chip that was found.
GpioLineError gpio_no_line_error(const GpioLineSpec& spec, std::string_view chip_label,
                                 unsigned num_lines);
/// `holder` is the consumer label the kernel reports for the line ("" if unnamed).
GpioLineError gpio_busy_error(const GpioLineSpec& spec, std::string_view holder);
GpioLineError gpio_request_error(const GpioLineSpec& spec, std::string_view direction,
                                 std::string_view errno_text);

}  // namespace omega
