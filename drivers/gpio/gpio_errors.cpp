#include "gpio/gpio_errors.hpp"

#include "gpio/gpio_backend_support.hpp"

namespace omega {
namespace {

// "line 17 on gpiochip0" or "line 'GPIO17' on gpiochip0".
std::string line_on_chip(const GpioLineSpec& spec) {
  std::string s = "line ";
  s += is_line_offset(spec.line) ? spec.line : "'" + spec.line + "'";
  s += " on ";
  s += spec.chip;
  return s;
}

constexpr std::string_view kChooseLine = "choose another line in [trigger] line=";

}  // namespace

GpioLineError gpio_no_chip_error(const GpioLineSpec& spec, std::string_view errno_text,
                                 bool any_chip_present) {
  std::string m = "GPIO chip '" + spec.chip + "' not found (" + std::string(errno_text) +
                  "), wanted for " + line_on_chip(spec) + ": ";
  if (any_chip_present) {
    m += "list the chips with gpiodetect and set [trigger] chip= to one of them (on a Raspberry Pi "
         "5 "
         "with a kernel before 6.6.45 the header pins are on gpiochip4)";
  } else {
    m += "this machine has no /dev/gpiochip* device at all; a GPIO trigger needs a board with GPIO "
         "(e.g. a Raspberry Pi) and a kernel with the GPIO character device; without wiring use "
         "[trigger] mode = \"timer\"";
  }
  return {GpioErrorKind::kNoChip, spec, "", m};
}

GpioLineError gpio_not_a_chip_error(const GpioLineSpec& spec, std::string_view errno_text) {
  return {GpioErrorKind::kNotAChip, spec, "",
          "'" + spec.chip + "' is not a GPIO chip (" + std::string(errno_text) + "), wanted for " +
              line_on_chip(spec) +
              ": set [trigger] chip= to a GPIO character device such as gpiochip0 (gpiodetect "
              "lists them)"};
}

GpioLineError gpio_permission_error(const GpioLineSpec& spec, std::string_view what) {
  return {GpioErrorKind::kPermission, spec, "",
          "permission denied " + std::string(what) + " for " + line_on_chip(spec) +
              ": add the service user to group 'gpio' (the packaged udev rule gives that group "
              "/dev/gpiochip*), or run omegad as its packaged service"};
}

GpioLineError gpio_no_line_error(const GpioLineSpec& spec, std::string_view chip_label,
                                 unsigned num_lines) {
  std::string m;
  if (is_line_offset(spec.line)) {
    m = "line " + spec.line + " does not exist on " + spec.chip;
  } else {
    m = "no line named '" + spec.line + "' on " + spec.chip;
  }
  m += " ('" + std::string(chip_label) + "', " + std::to_string(num_lines) + " lines";
  if (num_lines > 0) m += ", offsets 0.." + std::to_string(num_lines - 1);
  m += "): " + std::string(kChooseLine) + " (gpioinfo " + spec.chip + " lists them)";
  return {GpioErrorKind::kNoLine, spec, "", m};
}

GpioLineError gpio_busy_error(const GpioLineSpec& spec, std::string_view holder) {
  std::string m = line_on_chip(spec) + " is in use by ";
  if (holder.empty()) {
    m += "an unnamed consumer (the kernel, a device-tree overlay, or an export in /sys/class/gpio)";
    m += ": free it or " + std::string(kChooseLine);
  } else {
    m += "'" + std::string(holder) + "'";
    m += ": stop it or " + std::string(kChooseLine);
  }
  return {GpioErrorKind::kBusy, spec, std::string(holder), m};
}

GpioLineError gpio_request_error(const GpioLineSpec& spec, std::string_view direction,
                                 std::string_view errno_text) {
  return {GpioErrorKind::kRequestFailed, spec, "",
          "requesting " + line_on_chip(spec) + " as " + std::string(direction) + " for '" +
              spec.consumer + "' failed (" + std::string(errno_text) +
              "): check the line with gpioinfo " + spec.chip + " or " + std::string(kChooseLine)};
}

}  // namespace omega
