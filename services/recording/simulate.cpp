#include "recording/simulate.hpp"

#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <stdexcept>

#include "omega/sim/imu_errors.hpp"
#include "omega/sim/pendulum.hpp"
#include "omega/sim/rig.hpp"

namespace omega::recording {
namespace {

/// The pendulum held at its release angle for `delay` s, then let go.
class HeldThenReleased final : public sim::MotionProfile {
 public:
  HeldThenReleased(std::shared_ptr<const sim::MotionProfile> inner, double delay)
      : inner_(std::move(inner)), delay_(delay) {}
  [[nodiscard]] sim::RigidState state(double t) const override { return inner_->state(t - delay_); }
  [[nodiscard]] double end_time() const noexcept override { return inner_->end_time() + delay_; }

 private:
  std::shared_ptr<const sim::MotionProfile> inner_;
  double delay_;
};

void check(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument(message);
}

}  // namespace

sim::PairGenerator make_simulation(const SimulateOptions& o) {
  check(std::isfinite(o.seconds) && o.seconds > 0.0 && o.seconds <= 86400.0,
        fmt::format("--seconds {} is not allowed; allowed: > 0 and <= 86400", o.seconds));
  check(std::isfinite(o.hold_s) && o.hold_s >= 0.0,
        fmt::format("the hold {} s is not allowed; allowed: >= 0", o.hold_s));
  check(std::isfinite(o.release_deg) && std::abs(o.release_deg) > 0.0 &&
            std::abs(o.release_deg) < 90.0,
        fmt::format("--release {} deg is not allowed; allowed: 0 < |release| < 90", o.release_deg));
  check(std::isfinite(o.baseline_m) && o.baseline_m >= 0.01 &&
            o.baseline_m < sim::kArticleOuterRadius,
        fmt::format("--baseline {} m is not allowed; allowed: 0.01 to {} m (sensor 2 between "
                    "sensor 1 and the pivot)",
                    o.baseline_m, sim::kArticleOuterRadius));
  sim::PendulumParams params = sim::article_pendulum(o.release_deg, o.damping_per_s);
  params.duration_s = o.seconds + 1.0;
  auto pendulum = std::make_shared<sim::PendulumMotion>(params);
  auto motion = std::make_shared<HeldThenReleased>(pendulum, o.hold_s);
  sim::ErrorSigmas sigmas = sim::ErrorSigmas::residual_after_calibration();
  if (!o.with_errors) {
    sigmas.accel = sim::TriadSigmas{};
    sigmas.gyro = sim::TriadSigmas{};
    sigmas.accel_noise_density = 0.0;
    sigmas.gyro_noise_density = 0.0;
  }
  sim::PairGeneratorConfig config;
  config.sample_rate_hz = o.rate_hz;
  config.noise_seed = o.seed;
  config.accel_range = o.accel_range;
  config.gyro_range = o.gyro_range;
  return sim::PairGenerator(motion, sim::article_rig(o.baseline_m),
                            sim::draw_rig_errors(sigmas, o.seed), config);
}

RecordingHeader simulation_header(const SimulateOptions& o, const sim::PairGenerator& generator) {
  RecordingHeader h;
  h.source = fmt::format(
      "omegactl simulate: article pendulum released from {} deg after {} s held, damping {} /s, "
      "sensor 1 at {} m, D = {} m, seed {}, {}",
      o.release_deg, o.hold_s, o.damping_per_s, sim::kArticleOuterRadius, o.baseline_m, o.seed,
      o.with_errors ? "residual calibration errors and noise" : "no errors, no noise");
  h.simulated = true;
  h.sample_rate_hz = generator.config().sample_rate_hz;
  h.accel_range = o.accel_range;
  h.gyro_range = o.gyro_range;
  h.baseline_m = generator.rig().baseline();
  h.sign_axis = Vec3::UnitY();
  h.reference = ReferenceSource::kTruth;
  return h;
}

std::uint64_t simulation_pairs(const SimulateOptions& o) {
  return static_cast<std::uint64_t>(std::llround((o.hold_s + o.seconds) * o.rate_hz));
}

RecordedPair simulated_row(const sim::PairGenerator& generator, std::uint64_t seq,
                           const Vec3& sign_axis) {
  const sim::SimPair sp = generator.at(seq);
  RecordedPair row;
  row.pair = sp.pair;
  row.ref_omega = sp.truth.state.omega.dot(sign_axis);
  return row;
}

}  // namespace omega::recording
