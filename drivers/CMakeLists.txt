# Everything that touches hardware, each part behind a small interface with a
# Linux implementation and a fake that models the device.
# The owning file-descriptor type (posix/unique_fd.hpp), header-only, for the
# drivers and for the services that open files and sockets.
add_library(omega_posix INTERFACE)
target_include_directories(omega_posix INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

add_library(omega_drivers STATIC)
target_include_directories(omega_drivers PUBLIC ${PROJECT_SOURCE_DIR}/drivers)
target_link_libraries(omega_drivers
  PUBLIC omega_units omega_posix Threads::Threads
  PRIVATE omega_warnings omega::i2c PkgConfig::GPIODCXX)

add_subdirectory(clock)
add_subdirectory(i2c)
add_subdirectory(mpu9150)
add_subdirectory(gpio)
add_subdirectory(acquisition)
