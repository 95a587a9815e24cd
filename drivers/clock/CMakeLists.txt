target_sources(omega_clock PRIVATE monotonic_clock.cpp manual_clock.cpp)
