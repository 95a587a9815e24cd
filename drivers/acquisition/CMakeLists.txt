# Synchronous acquisition: ticks in, tagged and flagged sample pairs out.
target_sources(omega_acquisition PRIVATE
  duration_histogram.cpp
  sync_timing.cpp
  sync_acquisition.cpp)

# FIFO acquisition: both chips drained in bursts, pairs aligned by the core.
target_sources(omega_fifo_acquisition PRIVATE fifo_acquisition.cpp)
