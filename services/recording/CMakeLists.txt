# Recordings of raw pairs (docs/recording.md): the file format, its writer and
# reader, and the offline replay, simulation and accuracy summary that
# omegactl and the tests share. File I/O lives here, never in the core.
add_library(omega_recording STATIC format.cpp writer.cpp reader.cpp streams.cpp recorded_pair.cpp replay.cpp simulate.cpp smooth.cpp)
target_include_directories(omega_recording PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(omega_recording PUBLIC omega_core omega_published omega_posix fmt::fmt PRIVATE nlohmann_json::nlohmann_json omega_warnings)
