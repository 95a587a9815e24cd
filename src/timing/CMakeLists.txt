# Sources of this module are added to omega_timing with target_sources().
target_sources(omega_timing PRIVATE clock_fit.cpp fifo_alignment.cpp fifo_pairing.cpp)
