# The GPIO trigger. Every libgpiod call sits in one backend source, picked here
# by the libgpiodcxx version pkg-config found (cmake/Dependencies.cmake).
target_sources(omega_gpio PRIVATE
  trigger.cpp
  gpio_errors.cpp
  periodic_ticker.cpp
  gpio_out_trigger.cpp
  gpio_in_trigger.cpp
  trigger_factory.cpp
  sysfs_pwm.cpp
  fake_gpio.cpp
  fake_trigger.cpp)

# libgpiod 1.x (Debian 12, Raspberry Pi OS bookworm) and 2.x (Debian 13, Pi OS
# trixie) have different C++ APIs; each has its backend, behind one interface
# (gpio_line.hpp). Any other major version has an API neither backend knows.
if(GPIODCXX_VERSION VERSION_GREATER_EQUAL 1.6 AND GPIODCXX_VERSION VERSION_LESS 2)
  set(omega_gpio_backend gpiod_v1_lines.cpp)
elseif(GPIODCXX_VERSION VERSION_GREATER_EQUAL 2 AND GPIODCXX_VERSION VERSION_LESS 3)
  set(omega_gpio_backend gpiod_v2_lines.cpp)
else()
  message(FATAL_ERROR
    "libgpiodcxx ${GPIODCXX_VERSION} found, but omegad supports libgpiod 1.6.x (Debian 12, "
    "Raspberry Pi OS bookworm: drivers/gpio/gpiod_v1_lines.cpp) and 2.x (Debian 13, Raspberry "
    "Pi OS trixie: drivers/gpio/gpiod_v2_lines.cpp). Install the libgpiod-dev of one of those "
    "releases, or point PKG_CONFIG_PATH at a libgpiod of a supported version.")
endif()
message(STATUS "GPIO backend: libgpiod ${GPIODCXX_VERSION} (drivers/gpio/${omega_gpio_backend})")
target_sources(omega_gpio PRIVATE gpio_backend_support.cpp ${omega_gpio_backend})
# On the target, not the source: a unity build drops a source's own definitions.
target_compile_definitions(omega_gpio PRIVATE OMEGA_GPIOD_VERSION="${GPIODCXX_VERSION}")
