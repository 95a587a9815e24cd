# Everything that touches hardware, each part behind a small interface with a
# Linux implementation and a fake that models the device.
add_library(omega_drivers STATIC)
target_include_directories(omega_drivers PUBLIC ${PROJECT_SOURCE_DIR}/drivers)
target_link_libraries(omega_drivers
  PUBLIC omega_units Threads::Threads
  PRIVATE omega_warnings omega::i2c PkgConfig::GPIODCXX)

add_subdirectory(clock)
add_subdirectory(i2c)
add_subdirectory(mpu9150)
add_subdirectory(gpio)
add_subdirectory(acquisition)
