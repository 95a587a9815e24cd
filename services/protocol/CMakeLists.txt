# What omegad and its clients both read and write on the socket
# (docs/protocol.md), so that neither keeps its own copy of a field's name
# or meaning: the start of the protocol library omegactl links instead of
# the daemon's.
add_library(omega_protocol STATIC pipeline_json.cpp)
target_include_directories(omega_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(omega_protocol PUBLIC omega_core nlohmann_json::nlohmann_json fmt::fmt
                      PRIVATE omega_warnings)
