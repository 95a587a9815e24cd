# Everything that touches hardware, each part behind a small interface with a
# Linux implementation and a fake that models the device.
#
# One static library per part, linked to what it uses, so that each part's
# dependencies (libi2c, libgpiod, the other parts) stand in the build as they
# stand in the code: clock; i2c (clock, libi2c); gpio (clock, libgpiod);
# acquisition (clock, gpio's Trigger); mpu9150 (i2c, acquisition's Sensor);
# fifo_acquisition (mpu9150's FIFO drain, the core's clock fit and alignment).
# omega_drivers is all of them, for the services and the tests.
function(omega_driver_part name)
  add_library(${name} STATIC)
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR}/drivers)
  target_link_libraries(${name} PUBLIC omega_units PRIVATE omega_warnings)
endfunction()

# The owning file-descriptor type (posix/unique_fd.hpp), header-only, for the
# drivers and for the services that open files and sockets.
add_library(omega_posix INTERFACE)
target_include_directories(omega_posix INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

omega_driver_part(omega_clock)
omega_driver_part(omega_i2c)
omega_driver_part(omega_gpio)
omega_driver_part(omega_acquisition)
omega_driver_part(omega_mpu9150)
omega_driver_part(omega_fifo_acquisition)
target_link_libraries(omega_i2c PUBLIC omega_clock omega_posix PRIVATE omega::i2c)
target_link_libraries(omega_gpio PUBLIC omega_clock omega_posix Threads::Threads
                                 PRIVATE PkgConfig::GPIODCXX)
target_link_libraries(omega_acquisition PUBLIC omega_clock omega_gpio)
target_link_libraries(omega_mpu9150 PUBLIC omega_i2c omega_acquisition)
target_link_libraries(omega_fifo_acquisition PUBLIC omega_mpu9150 omega_timing)

add_library(omega_drivers INTERFACE)
target_link_libraries(omega_drivers INTERFACE omega_clock omega_i2c omega_gpio omega_acquisition
                                              omega_mpu9150 omega_fifo_acquisition omega_posix)

add_subdirectory(clock)
add_subdirectory(i2c)
add_subdirectory(mpu9150)
add_subdirectory(gpio)
add_subdirectory(acquisition)
