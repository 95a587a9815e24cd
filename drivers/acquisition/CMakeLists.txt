# Synchronous acquisition: ticks in, tagged and flagged sample pairs out.
target_sources(omega_acquisition PRIVATE
  duration_histogram.cpp
  sync_timing.cpp
  sync_acquisition.cpp)
