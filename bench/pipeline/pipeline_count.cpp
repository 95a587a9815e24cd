// The pipeline's instruction count per pair, for callgrind, whose counts do
// not depend on how busy the machine is: this program always generates the
// same 20 s of pairs at 1 kHz, then runs the first N of them through the
// pipeline. Two runs with different N differ only by the pipeline's work on
// the extra pairs, so
//   (Ir(N = 20000) - Ir(N = 10000)) / 10000
// is its instructions per pair (docs/performance.md shows the commands).
// Usage: omega_pipeline_count N
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "swing_pairs.hpp"

int main(int argc, char** argv) {
  using namespace omega;
  constexpr std::size_t kGenerated = 20000;
  const long wanted = argc == 2 ? std::strtol(argv[1], nullptr, 10) : -1;
  if (wanted < 0 || static_cast<std::size_t>(wanted) > kGenerated) {
    std::fprintf(stderr, "usage: omega_pipeline_count N (0..%zu pairs through the pipeline)\n",
                 kGenerated);
    return 2;
  }
  const std::vector<SamplePair> pairs = bench::swing_pairs(1000.0, kGenerated);
  Pipeline pipeline(bench::swing_pipeline_config(1000.0));
  double checksum = 0.0;
  long estimated = 0;
  for (long k = 0; k < wanted; ++k) {
    const double omega = pipeline.process(pairs[static_cast<std::size_t>(k)]).fused.omega;
    if (std::isfinite(omega)) {
      checksum += omega;
      ++estimated;
    }
  }
  // Printed so that the work cannot be optimised away.
  std::printf("%ld pairs, %ld with a fused estimate, their sum %.6f rad/s\n", wanted, estimated,
              checksum);
  return 0;
}
