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

namespace {

// d q / dt = q (x) (0, w) / 2 for body-axis rate w (Hamilton product, q = x, y, z, w).
std::array<double, 4> quat_rate(const std::array<double, 4>& q, const std::array<double, 3>& w) {
  const double qx = q[0], qy = q[1], qz = q[2], qw = q[3];
  return {0.5 * (qw * w[0] + qy * w[2] - qz * w[1]), 0.5 * (qw * w[1] + qz * w[0] - qx * w[2]),
          0.5 * (qw * w[2] + qx * w[1] - qy * w[0]), -0.5 * (qx * w[0] + qy * w[1] + qz * w[2])};
}

std::array<double, 4> axpy(const std::array<double, 4>& q, double a,
                           const std::array<double, 4>& k) {
  return {q[0] + a * k[0], q[1] + a * k[1], q[2] + a * k[2], q[3] + a * k[3]};
}

}  // namespace

RandomTumble::RandomTumble(const RandomTumbleParams& params)
    : duration_(params.duration_s),
      mean_rate_{params.mean_rate.x(), params.mean_rate.y(), params.mean_rate.z()},
      projector_{1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0} {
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
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        projector_[static_cast<std::size_t>(3 * r + c)] = (r == c ? 1.0 : 0.0) - u[r] * u[c];
      }
    }
  }

  std::mt19937_64 engine(params.seed);
  const auto draw_terms = [&](double rms, std::vector<AxisSines>& terms) {
    const double amplitude = rms * std::sqrt(2.0 / params.components);
    const double span = params.max_frequency_hz - params.min_frequency_hz;
    for (int k = 0; k < params.components; ++k) {
      AxisSines s;
      for (Sine& axis : s) {
        axis.amplitude = amplitude;
        axis.angular_frequency =
            2.0 * kPi * (params.min_frequency_hz + span * detail::uniform01(engine));
        axis.phase = 2.0 * kPi * detail::uniform01(engine);
      }
      terms.push_back(s);
    }
  };
  draw_terms(params.rate_rms_radps, rate_terms_);
  draw_terms(params.origin_accel_rms_mps2, accel_terms_);

  const auto count = static_cast<std::size_t>(std::ceil(duration_ / detail::kCheckpointStep)) + 1;
  checkpoints_.reserve(count);
  const Quat q0 = params.initial_orientation.normalized();
  checkpoints_.push_back({q0.x(), q0.y(), q0.z(), q0.w()});
  for (std::size_t k = 1; k < count; ++k) {
    const double t0 = static_cast<double>(k - 1) * detail::kCheckpointStep;
    checkpoints_.push_back(integrate(checkpoints_.back(), t0, detail::kCheckpointStep));
  }
}

RandomTumble::Triple RandomTumble::project(const Triple& v) const noexcept {
  const auto& p = projector_;
  return {p[0] * v[0] + p[1] * v[1] + p[2] * v[2], p[3] * v[0] + p[4] * v[1] + p[5] * v[2],
          p[6] * v[0] + p[7] * v[1] + p[8] * v[2]};
}

RandomTumble::Triple RandomTumble::rate_at(double t) const noexcept {
  Triple w = mean_rate_;
  for (const AxisSines& term : rate_terms_) {
    for (std::size_t i = 0; i < 3; ++i) {
      w[i] += term[i].amplitude * std::sin(term[i].angular_frequency * t + term[i].phase);
    }
  }
  return project(w);
}

void RandomTumble::rate_and_accel(double t, Vec3& omega, Vec3& alpha) const noexcept {
  Triple a{0.0, 0.0, 0.0};
  for (const AxisSines& term : rate_terms_) {
    for (std::size_t i = 0; i < 3; ++i) {
      const Sine& s = term[i];
      a[i] += s.amplitude * s.angular_frequency * std::cos(s.angular_frequency * t + s.phase);
    }
  }
  const Triple w = rate_at(t);
  const Triple pa = project(a);
  omega = Vec3(w[0], w[1], w[2]);
  alpha = Vec3(pa[0], pa[1], pa[2]);
}

// RK4 on the quaternion, renormalised after each step (the drift off the unit
// sphere is O(h^5) per step; renormalising keeps it from accumulating). The
// rate at each step's end is reused as the next step's start.
RandomTumble::Coeffs RandomTumble::integrate(Coeffs q, double t0, double span) const noexcept {
  if (span <= 0.0) return q;
  const int n = detail::substeps(span);
  const double h = span / n;
  Triple w_start = rate_at(t0);
  for (int i = 0; i < n; ++i) {
    const Triple w_mid = rate_at(t0 + (i + 0.5) * h);
    const Triple w_end = rate_at(t0 + (i + 1) * h);
    const Coeffs k1 = quat_rate(q, w_start);
    const Coeffs k2 = quat_rate(axpy(q, 0.5 * h, k1), w_mid);
    const Coeffs k3 = quat_rate(axpy(q, 0.5 * h, k2), w_mid);
    const Coeffs k4 = quat_rate(axpy(q, h, k3), w_end);
    double norm_sq = 0.0;
    for (std::size_t j = 0; j < 4; ++j) {
      q[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
      norm_sq += q[j] * q[j];
    }
    const double inv = 1.0 / std::sqrt(norm_sq);
    for (double& c : q) c *= inv;
    w_start = w_end;
  }
  return q;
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
  const Coeffs q = integrate(checkpoints_[k], tk, t - tk);
  RigidState s;
  s.orientation = Quat(q[3], q[0], q[1], q[2]);
  rate_and_accel(t, s.omega, s.alpha);
  Vec3 accel = Vec3::Zero();
  for (const AxisSines& term : accel_terms_) {
    for (std::size_t i = 0; i < 3; ++i) {
      accel[static_cast<Eigen::Index>(i)] +=
          term[i].amplitude * std::sin(term[i].angular_frequency * t + term[i].phase);
    }
  }
  s.origin_accel = accel;
  return s;
}

}  // namespace omega::sim
