# Tests of the Linux backends against a real kernel: i2c-dev with i2c-stub,
# the GPIO character device with gpio-sim. They run only inside the virtual
# machine that run-kernel-test.sh boots (docs/testing.md), so they are built
# here but not registered with CTest; .ci/run runs that script.
add_executable(omega_stub_chip stub_chip.cpp)
# Only the register map: the helper must not share the bus code under test.
target_include_directories(omega_stub_chip PRIVATE ${PROJECT_SOURCE_DIR}/drivers)
target_link_libraries(omega_stub_chip PRIVATE omega_warnings omega_units omega::i2c)

add_executable(omega_kernel_test i2c_kernel_test.cpp gpio_kernel_test.cpp mpu9150_kernel_test.cpp
                                 omegad_kernel_test.cpp fifo_kernel_test.cpp)
target_include_directories(omega_kernel_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/services)
target_link_libraries(omega_kernel_test PRIVATE omega_warnings omega_drivers omega_core
                      tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json fmt::fmt
                      GTest::gtest GTest::gtest_main)
target_compile_definitions(omega_kernel_test PRIVATE
  OMEGA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  OMEGAD_BINARY="$<TARGET_FILE:omegad>"
  OMEGACTL_BINARY="$<TARGET_FILE:omegactl>"
  OMEGA_STUB_CHIP_BINARY="$<TARGET_FILE:omega_stub_chip>")
add_dependencies(omega_kernel_test omegad omegactl omega_stub_chip)
