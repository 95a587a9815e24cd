target_sources(omega_drivers PRIVATE monotonic_clock.cpp manual_clock.cpp)
