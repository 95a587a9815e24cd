# The GPIO trigger. Every libgpiod call sits in one backend source, picked here
# by the libgpiodcxx version pkg-config found (cmake/Dependencies.cmake).
target_sources(omega_drivers PRIVATE
  trigger.cpp
  gpio_errors.cpp
  periodic_ticker.cpp
  gpio_out_trigger.cpp
  gpio_in_trigger.cpp
  trigger_factory.cpp
  fake_gpio.cpp
  fake_trigger.cpp)

if(GPIODCXX_VERSION VERSION_LESS 2)
  set(omega_gpio_backend gpiod_v1_lines.cpp)
else()
  message(FATAL_ERROR
    "libgpiodcxx ${GPIODCXX_VERSION} found, but omegad supports only libgpiod 1.x (1.6 on Debian 12 "
    "and Raspberry Pi OS bookworm) so far: the 2.x API (Debian 13, Pi OS trixie) needs its own "
    "backend beside drivers/gpio/gpiod_v1_lines.cpp. Build against libgpiod-dev 1.6, or point "
    "PKG_CONFIG_PATH at a libgpiod 1.x installation.")
endif()
target_sources(omega_drivers PRIVATE ${omega_gpio_backend})
set_source_files_properties(${omega_gpio_backend} PROPERTIES
  COMPILE_DEFINITIONS "OMEGA_GPIOD_VERSION=\"${GPIODCXX_VERSION}\"")
