# What a published value is (published.hpp): the daemon, the recordings'
# replay and omegactl link this one rule instead of keeping copies.
add_library(omega_published STATIC published.cpp)
target_include_directories(omega_published PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(omega_published PUBLIC omega_core PRIVATE omega_warnings)
