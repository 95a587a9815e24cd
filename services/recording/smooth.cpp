#include "recording/smooth.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace omega::recording {
namespace {

constexpr double kConsistencySigmas = 4.0;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

/// The same pair seen with time running backwards from the last tick.
SamplePair reversed(const SamplePair& pair, MonoNs last_tick, std::uint64_t seq) {
  SamplePair r = pair;
  r.seq = seq;
  r.tick_ns = last_tick - pair.tick_ns;
  for (ImuSample& s : r.imu) s.gyro_radps = -s.gyro_radps;
  // A gap is now after the pair, not before it; the pipeline finds gaps from ticks.
  r.flags &= ~static_cast<std::uint32_t>(kPairAfterMissedTick);
  return r;
}

}  // namespace

SmoothedSeries smooth_two_filter(const std::vector<SamplePair>& pairs, const PipelineConfig& config,
                                 const std::vector<double>& forward_omega,
                                 const std::vector<double>& forward_sigma) {
  const std::size_t n = pairs.size();
  if (forward_omega.size() != n || forward_sigma.size() != n) {
    throw std::invalid_argument("smooth_two_filter: pairs and forward estimates differ in length");
  }
  SmoothedSeries out;
  out.omega = forward_omega;
  out.sigma = forward_sigma;
  if (n == 0) return out;

  Pipeline backward(config);
  std::vector<double> b_omega(n, kNan);
  std::vector<double> b_sigma(n, kNan);
  const MonoNs last_tick = pairs.back().tick_ns;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = n - 1 - k;
    const PipelineOutput o = backward.process(reversed(pairs[i], last_tick, k));
    const bool trusted = (o.pipeline_flags & kPipelineHeld) == 0 &&
                         (o.fused.flags & (kEstNotConverged | kEstInvalidInput)) == 0 &&
                         std::isfinite(o.fused.omega) && o.fused.sigma > 0.0;
    if (trusted) {
      b_omega[i] = -o.fused.omega;
      b_sigma[i] = o.fused.sigma;
    }
  }

  const double shift = 2.0 * backward.filter_delay_s() * config.sample_rate_hz;  // in pairs
  const auto aligned = [&](std::size_t j, double& b, double& bs) {
    const double at = static_cast<double>(j) - shift;
    if (at < 0.0) return false;
    const auto lo = static_cast<std::size_t>(std::floor(at));
    const std::size_t hi = lo + 1 < n ? lo + 1 : lo;
    const double w = at - static_cast<double>(lo);
    b = (1.0 - w) * b_omega[lo] + w * b_omega[hi];
    bs = (1.0 - w) * b_sigma[lo] + w * b_sigma[hi];
    return std::isfinite(b) && bs > 0.0;
  };

  for (std::size_t j = 0; j < n; ++j) {
    const double f = forward_omega[j];
    const double fs = forward_sigma[j];
    if (!std::isfinite(f) || !(fs > 0.0)) continue;
    double b = 0.0;
    double bs = 0.0;
    if (!aligned(j, b, bs)) continue;
    if (std::abs(f - b) > kConsistencySigmas * std::sqrt(fs * fs + bs * bs)) {
      ++out.inconsistent;
      continue;
    }
    const double wf = 1.0 / (fs * fs);
    const double wb = 1.0 / (bs * bs);
    out.omega[j] = (wf * f + wb * b) / (wf + wb);
    out.sigma[j] = 1.0 / std::sqrt(wf + wb);
    ++out.combined;
  }
  return out;
}

}  // namespace omega::recording
