#include "omega/sim/motion.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <random>
#include <stdexcept>
#include <string>

#include "detail.hpp"

namespace omega::sim {

namespace {

Vec3 unit_axis(const Vec3& axis, const char* where) {
  const double norm = axis.norm();
  detail::require(std::isfinite(norm) && norm > 1e-12, where, "|axis|", norm,
                  "give a non-zero, finite rotation axis in body axes");
  return axis / norm;
}

void require_orientation(const Quat& q, const char* where) {
  const double norm = q.norm();
  detail::require(std::isfinite(norm) && std::abs(norm - 1.0) < 1e-6, where,
                  "|initial_orientation|", norm, "give a unit quaternion (normalize() it)");
}

// d q / dt for body-axis rate omega: q' = q (x) (0, omega) / 2.
Eigen::Vector4d quat_rate(const Eigen::Vector4d& q, const Vec3& omega) {
  const Quat product = Quat(q) * Quat(0.0, omega.x(), omega.y(), omega.z());
  return 0.5 * product.coeffs();
}

}  // namespace

// ---------------------------------------------------------------- ConstantSpin

ConstantSpin::ConstantSpin(const ConstantSpinParams& params) : params_(params) {
  params_.axis = unit_axis(params.axis, "ConstantSpin");
  detail::require(std::isfinite(params.rate_radps), "ConstantSpin", "rate_radps", params.rate_radps,
                  "give a finite rate in rad/s");
  detail::require(detail::finite(params.origin_accel), "ConstantSpin", "|origin_accel|",
                  params.origin_accel.norm(), "give a finite acceleration in m/s^2");
  require_orientation(params.initial_orientation, "ConstantSpin");
  params_.initial_orientation.normalize();
}

RigidState ConstantSpin::state(double t) const {
  RigidState s;
  s.orientation =
      params_.initial_orientation * Quat(Eigen::AngleAxisd(params_.rate_radps * t, params_.axis));
  s.omega = params_.rate_radps * params_.axis;
  s.alpha = Vec3::Zero();
  s.origin_accel = params_.origin_accel;
  return s;
}

// -------------------------------------------------------------------- SpinRamp

SpinRamp::SpinRamp(const SpinRampParams& params) : params_(params) {
  params_.axis = unit_axis(params.axis, "SpinRamp");
  detail::require(std::isfinite(params.rate_start_radps), "SpinRamp", "rate_start_radps",
                  params.rate_start_radps, "give a finite rate in rad/s");
  detail::require(std::isfinite(params.rate_end_radps), "SpinRamp", "rate_end_radps",
                  params.rate_end_radps, "give a finite rate in rad/s");
  detail::require(std::isfinite(params.ramp_start_s), "SpinRamp", "ramp_start_s",
                  params.ramp_start_s, "give a finite time in s");
  detail::require(std::isfinite(params.ramp_duration_s) && params.ramp_duration_s > 0.0, "SpinRamp",
                  "ramp_duration_s", params.ramp_duration_s,
                  "give a duration > 0 s (a step in rate would need infinite alpha)");
  detail::require(detail::finite(params.origin_accel), "SpinRamp", "|origin_accel|",
                  params.origin_accel.norm(), "give a finite acceleration in m/s^2");
  require_orientation(params.initial_orientation, "SpinRamp");
  params_.initial_orientation.normalize();
}

double SpinRamp::angle(double t) const noexcept {
  const double w0 = params_.rate_start_radps;
  const double w1 = params_.rate_end_radps;
  const double ts = params_.ramp_start_s;
  const double duration = params_.ramp_duration_s;
  // The angle swept during the ramp, relative to holding w0: (w1 - w0) F(s),
  // F(s) = s^2 / 2T (linear) or s/2 - T/(2 pi) sin(pi s / T) (smooth); F(T) = T/2.
  if (t <= ts) return w0 * t;
  const double s = std::min(t - ts, duration);
  const double ramp_part = params_.shape == RampShape::kLinear
                               ? s * s / (2.0 * duration)
                               : s / 2.0 - duration / (2.0 * kPi) * std::sin(kPi * s / duration);
  const double after = std::max(0.0, t - ts - duration);
  return w0 * (ts + s) + (w1 - w0) * ramp_part + w1 * after;
}

RigidState SpinRamp::state(double t) const {
  const double w0 = params_.rate_start_radps;
  const double w1 = params_.rate_end_radps;
  const double ts = params_.ramp_start_s;
  const double duration = params_.ramp_duration_s;
  double rate = w0;
  double accel = 0.0;
  if (t >= ts + duration) {
    rate = w1;
  } else if (t > ts) {
    const double s = t - ts;
    if (params_.shape == RampShape::kLinear) {
      rate = w0 + (w1 - w0) * s / duration;
      accel = (w1 - w0) / duration;
    } else {
      rate = w0 + (w1 - w0) * 0.5 * (1.0 - std::cos(kPi * s / duration));
      accel = (w1 - w0) * kPi / (2.0 * duration) * std::sin(kPi * s / duration);
    }
  }
  RigidState st;
  st.orientation = params_.initial_orientation * Quat(Eigen::AngleAxisd(angle(t), params_.axis));
  st.omega = rate * params_.axis;
  st.alpha = accel * params_.axis;
  st.origin_accel = params_.origin_accel;
  return st;
}

// ---------------------------------------------------------------- RandomTumble

RandomTumble::RandomTumble(const RandomTumbleParams& params)
    : duration_(params.duration_s), mean_rate_(params.mean_rate), projector_(Mat3::Identity()) {
  const char* where = "RandomTumble";
  detail::require(std::isfinite(params.duration_s) && params.duration_s > 0.0 &&
                      params.duration_s <= detail::kMaxIntegratedSpan,
                  where, "duration_s", params.duration_s,
                  "give 0 < duration_s <= 14400 s (the orientation is precomputed)");
  detail::require(std::isfinite(params.rate_rms_radps) && params.rate_rms_radps >= 0.0, where,
                  "rate_rms_radps", params.rate_rms_radps, "give a finite rate >= 0 rad/s");
  detail::require(detail::finite(params.mean_rate), where, "|mean_rate|", params.mean_rate.norm(),
                  "give a finite rate in rad/s");
  detail::require(params.min_frequency_hz > 0.0 && std::isfinite(params.min_frequency_hz), where,
                  "min_frequency_hz", params.min_frequency_hz, "give a frequency > 0 Hz");
  detail::require(
      params.max_frequency_hz >= params.min_frequency_hz && params.max_frequency_hz <= 20.0, where,
      "max_frequency_hz", params.max_frequency_hz,
      "give min_frequency_hz <= max_frequency_hz <= 20 Hz (1 ms RK4 steps)");
  detail::require(params.components >= 1 && params.components <= 64, where, "components",
                  params.components, "give 1 to 64 sinusoids per axis");
  detail::require(std::isfinite(params.origin_accel_rms_mps2) && params.origin_accel_rms_mps2 >= 0,
                  where, "origin_accel_rms_mps2", params.origin_accel_rms_mps2,
                  "give a finite acceleration >= 0 m/s^2");
  require_orientation(params.initial_orientation, where);
  if (params.zero_rate_about) {
    const Vec3 u = unit_axis(*params.zero_rate_about, where);
    projector_ = Mat3::Identity() - u * u.transpose();
  }

  std::mt19937_64 engine(params.seed);
  const auto draw_terms = [&](double rms, std::vector<Sines>& terms) {
    const double amplitude = rms * std::sqrt(2.0 / params.components);
    const double span = params.max_frequency_hz - params.min_frequency_hz;
    for (int k = 0; k < params.components; ++k) {
      Sines s;
      s.amplitude = Vec3::Constant(amplitude);
      for (int i = 0; i < 3; ++i) {
        s.angular_frequency[i] =
            2.0 * kPi * (params.min_frequency_hz + span * detail::uniform01(engine));
        s.phase[i] = 2.0 * kPi * detail::uniform01(engine);
      }
      terms.push_back(s);
    }
  };
  draw_terms(params.rate_rms_radps, rate_terms_);
  draw_terms(params.origin_accel_rms_mps2, accel_terms_);

  const auto count = static_cast<std::size_t>(std::ceil(duration_ / detail::kCheckpointStep)) + 1;
  checkpoints_.reserve(count);
  Quat q = params.initial_orientation.normalized();
  checkpoints_.push_back(q);
  const int n = detail::substeps(detail::kCheckpointStep);
  const double h = detail::kCheckpointStep / n;
  for (std::size_t k = 1; k < count; ++k) {
    const double t0 = static_cast<double>(k - 1) * detail::kCheckpointStep;
    Eigen::Vector4d x = q.coeffs();
    for (int i = 0; i < n; ++i) x = rk4_step(x, t0 + i * h, h);
    q = Quat(x);
    checkpoints_.push_back(q);
  }
}

void RandomTumble::rate_at(double t, Vec3& omega, Vec3& alpha) const noexcept {
  Vec3 w = mean_rate_;
  Vec3 a = Vec3::Zero();
  for (const Sines& s : rate_terms_) {
    for (int i = 0; i < 3; ++i) {
      const double arg = s.angular_frequency[i] * t + s.phase[i];
      w[i] += s.amplitude[i] * std::sin(arg);
      a[i] += s.amplitude[i] * s.angular_frequency[i] * std::cos(arg);
    }
  }
  omega = projector_ * w;
  alpha = projector_ * a;
}

// One RK4 step of the attitude, renormalised (the drift off the unit sphere
// is O(h^5) per step; renormalising keeps it from accumulating).
Eigen::Vector4d RandomTumble::rk4_step(const Eigen::Vector4d& q, double t,
                                       double h) const noexcept {
  const Vec3 w0 = rate_at(t);
  const Vec3 wm = rate_at(t + 0.5 * h);
  const Vec3 w1 = rate_at(t + h);
  const Eigen::Vector4d k1 = quat_rate(q, w0);
  const Eigen::Vector4d k2 = quat_rate(q + 0.5 * h * k1, wm);
  const Eigen::Vector4d k3 = quat_rate(q + 0.5 * h * k2, wm);
  const Eigen::Vector4d k4 = quat_rate(q + h * k3, w1);
  return (q + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)).normalized();
}

Vec3 RandomTumble::rate_at(double t) const noexcept {
  Vec3 w;
  Vec3 a;
  rate_at(t, w, a);
  return w;
}

RigidState RandomTumble::state(double t) const {
  if (!(t >= 0.0 && t <= duration_)) {
    throw std::out_of_range("RandomTumble: t = " + detail::num(t) +
                            " s is outside the simulated span [0, " + detail::num(duration_) +
                            "] s; raise RandomTumbleParams::duration_s");
  }
  auto k = static_cast<std::size_t>(std::floor(t / detail::kCheckpointStep));
  k = std::min(k, checkpoints_.size() - 1);
  const double tk = static_cast<double>(k) * detail::kCheckpointStep;
  const double span = t - tk;
  Eigen::Vector4d x = checkpoints_[k].coeffs();
  const int n = span > 0.0 ? detail::substeps(span) : 0;
  if (n > 0) {
    const double h = span / n;
    for (int i = 0; i < n; ++i) x = rk4_step(x, tk + i * h, h);
  }
  RigidState s;
  s.orientation = Quat(x);
  rate_at(t, s.omega, s.alpha);
  Vec3 accel = Vec3::Zero();
  for (const Sines& term : accel_terms_) {
    for (int i = 0; i < 3; ++i) {
      accel[i] += term.amplitude[i] * std::sin(term.angular_frequency[i] * t + term.phase[i]);
    }
  }
  s.origin_accel = accel;
  return s;
}

}  // namespace omega::sim
