# The pure core: no I/O, no globals. Live daemon, replay and tests share it.
add_library(omega_core STATIC)
target_include_directories(omega_core PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(omega_core PUBLIC Eigen3::Eigen PRIVATE omega_warnings tomlplusplus::tomlplusplus)
target_compile_definitions(omega_core PUBLIC EIGEN_MPL2_ONLY)

add_subdirectory(units)
add_subdirectory(calibration)
add_subdirectory(filter)
add_subdirectory(estimators)
add_subdirectory(sim)
add_subdirectory(pipeline)
