#include "omega/sim/pendulum.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "detail.hpp"

namespace omega::sim {

double PendulumParams::small_angle_period() const noexcept {
  return 2.0 * kPi / std::sqrt(natural_frequency_squared());
}

PendulumParams article_pendulum(double release_angle_deg, double damping_per_s) {
  // Bar: uniform, pivoted at one end. Head: a block whose own inertia about
  // its centre is m (a^2 + b^2) / 12, moved to CR by the parallel-axis theorem.
  constexpr double kBarMass = 8.0;
  constexpr double kBarLength = 1.85;
  constexpr double kHeadMass = 20.0;
  constexpr double kHeadRadius = 1.70;
  constexpr double kHeadRadial = 0.2;
  constexpr double kHeadTangential = 0.1;
  PendulumParams p;
  p.mass_kg = kBarMass + kHeadMass;
  p.pivot_to_com_m = (kBarMass * kBarLength / 2.0 + kHeadMass * kHeadRadius) / p.mass_kg;
  p.inertia_kgm2 =
      kBarMass * kBarLength * kBarLength / 3.0 + kHeadMass * kHeadRadius * kHeadRadius +
      kHeadMass * (kHeadRadial * kHeadRadial + kHeadTangential * kHeadTangential) / 12.0;
  p.damping_per_s = damping_per_s;
  p.release_angle_rad = release_angle_deg * kDegToRad;
  return p;
}

PendulumMotion::PendulumMotion(const PendulumParams& params)
    : params_(params), w2_(0.0), period_(0.0) {
  const char* where = "PendulumMotion";
  detail::require(std::isfinite(params.mass_kg) && params.mass_kg > 0.0, where, "mass_kg",
                  params.mass_kg, "give a mass > 0 kg");
  detail::require(std::isfinite(params.pivot_to_com_m) && params.pivot_to_com_m > 0.0, where,
                  "pivot_to_com_m", params.pivot_to_com_m,
                  "give the distance from the pivot to the centre of mass, > 0 m");
  const double min_inertia = params.mass_kg * params.pivot_to_com_m * params.pivot_to_com_m;
  detail::require(std::isfinite(params.inertia_kgm2) && params.inertia_kgm2 >= min_inertia, where,
                  "inertia_kgm2", params.inertia_kgm2,
                  ("the inertia about the pivot is at least m l^2 = " + detail::num(min_inertia) +
                   " kg m^2 (parallel-axis theorem)")
                      .c_str());
  detail::require(std::isfinite(params.damping_per_s) && params.damping_per_s >= 0.0, where,
                  "damping_per_s", params.damping_per_s, "give a damping rate >= 0 1/s");
  detail::require(
      std::isfinite(params.release_angle_rad) && std::abs(params.release_angle_rad) < kPi, where,
      "release_angle_rad", params.release_angle_rad,
      "give an angle strictly between -pi and pi rad (0 = hanging)");
  detail::require(std::isfinite(params.release_period_s) && params.release_period_s >= 0.0, where,
                  "release_period_s", params.release_period_s,
                  "give 0 (released once) or a period in s");
  w2_ = params.natural_frequency_squared();

  double span = params.duration_s;
  if (params.release_period_s > 0.0) {
    detail::require(params.release_angle_rad != 0.0, where, "release_angle_rad",
                    params.release_angle_rad,
                    "a periodic re-release needs a non-zero release angle");
    period_ = find_release_period(params.release_period_s);
    span = period_;
  } else {
    detail::require(std::isfinite(params.duration_s) && params.duration_s > 0.0 &&
                        params.duration_s <= detail::kMaxIntegratedSpan,
                    where, "duration_s", params.duration_s,
                    "give 0 < duration_s <= 14400 s, or set release_period_s for an endless run");
  }

  const auto count = static_cast<std::size_t>(std::ceil(span / detail::kCheckpointStep)) + 1;
  checkpoints_.reserve(count);
  checkpoints_.push_back({params.release_angle_rad, 0.0});
  for (std::size_t k = 1; k < count; ++k) {
    checkpoints_.push_back(advance(checkpoints_.back(), detail::kCheckpointStep));
  }
}

PendulumMotion::Phase PendulumMotion::derivative(const Phase& x) const noexcept {
  return {x[1], -w2_ * std::sin(x[0]) - params_.damping_per_s * x[1]};
}

PendulumMotion::Phase PendulumMotion::rk4(const Phase& x, double h) const noexcept {
  const auto at = [](const Phase& base, const Phase& slope, double step) {
    return Phase{base[0] + step * slope[0], base[1] + step * slope[1]};
  };
  const Phase k1 = derivative(x);
  const Phase k2 = derivative(at(x, k1, 0.5 * h));
  const Phase k3 = derivative(at(x, k2, 0.5 * h));
  const Phase k4 = derivative(at(x, k3, h));
  return {x[0] + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
          x[1] + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])};
}

PendulumMotion::Phase PendulumMotion::advance(const Phase& x, double span) const noexcept {
  if (span <= 0.0) return x;
  const int n = detail::substeps(span);
  const double h = span / n;
  Phase y = x;
  for (int i = 0; i < n; ++i) y = rk4(y, h);
  return y;
}

// The re-release instant: the release-side turning point (theta' returns to
// zero with theta on the release side) nearest the requested period. Found by
// stepping, then bisecting the RK4 step that brackets it.
double PendulumMotion::find_release_period(double target) const {
  const double k = std::sin(std::abs(params_.release_angle_rad) / 2.0);
  const double swing = 4.0 / std::sqrt(w2_) * std::comp_ellint_1(k);  // undamped period
  detail::require(target >= 0.75 * swing, "PendulumMotion", "release_period_s", target,
                  ("give at least one swing period, " + detail::num(swing) + " s").c_str());
  const double limit = std::min(target + 1.5 * swing, detail::kMaxIntegratedSpan);
  const double sign = params_.release_angle_rad > 0.0 ? 1.0 : -1.0;
  const double h = detail::kMaxSubstep;
  Phase x{params_.release_angle_rad, 0.0};
  double best = -1.0;
  for (long i = 0; static_cast<double>(i) * h < limit; ++i) {
    const double t = static_cast<double>(i) * h;
    const Phase y = rk4(x, h);
    if (sign * x[1] > 0.0 && sign * y[1] <= 0.0) {
      double lo = 0.0;
      double hi = h;
      for (int iter = 0; iter < 60; ++iter) {
        const double mid = 0.5 * (lo + hi);
        (sign * rk4(x, mid)[1] > 0.0 ? lo : hi) = mid;
      }
      const double candidate = t + hi;
      if (best < 0.0 || std::abs(candidate - target) < std::abs(best - target)) best = candidate;
      if (candidate > target) break;
    }
    x = y;
  }
  if (best < 0.0) {
    throw std::invalid_argument(
        "PendulumMotion: damping_per_s = " + detail::num(params_.damping_per_s) +
        " leaves no turning point to re-release at within " + detail::num(limit) +
        " s; lower the damping or set release_period_s = 0");
  }
  return best;
}

double PendulumMotion::end_time() const noexcept {
  return period_ > 0.0 ? std::numeric_limits<double>::infinity() : params_.duration_s;
}

PendulumMotion::Phase PendulumMotion::phase_at(double t) const {
  if (std::isnan(t)) throw std::out_of_range("PendulumMotion: t is NaN");
  if (t < 0.0) return {params_.release_angle_rad, 0.0};
  double tau = t;
  if (period_ > 0.0) {
    tau = t - period_ * std::floor(t / period_);
    tau = std::clamp(tau, 0.0, period_);
  } else if (t > params_.duration_s) {
    throw std::out_of_range(
        "PendulumMotion: t = " + detail::num(t) +
        " s is past the simulated duration_s = " + detail::num(params_.duration_s) +
        " s; raise PendulumParams::duration_s or set release_period_s");
  }
  auto k = static_cast<std::size_t>(std::floor(tau / detail::kCheckpointStep));
  k = std::min(k, checkpoints_.size() - 1);
  return advance(checkpoints_[k], tau - static_cast<double>(k) * detail::kCheckpointStep);
}

PendulumMotion::Swing PendulumMotion::swing(double t) const {
  const Phase x = phase_at(t);
  const bool held = t < 0.0;
  return {x[0], x[1], held ? 0.0 : derivative(x)[1]};
}

double PendulumMotion::energy(double t) const {
  const Phase x = phase_at(t);
  return 0.5 * params_.inertia_kgm2 * x[1] * x[1] +
         params_.mass_kg * kStandardGravity * params_.pivot_to_com_m * (1.0 - std::cos(x[0]));
}

RigidState PendulumMotion::state(double t) const {
  const Swing s = swing(t);
  RigidState st;
  st.orientation = Quat(Eigen::AngleAxisd(s.theta - kPi / 2.0, Vec3::UnitY()));
  st.omega = Vec3(0.0, s.theta_dot, 0.0);
  st.alpha = Vec3(0.0, s.theta_ddot, 0.0);
  st.origin_accel = Vec3::Zero();
  return st;
}

}  // namespace omega::sim
