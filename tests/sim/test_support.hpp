// Small numerical helpers shared by the simulator's tests.
#pragma once

#include <cmath>
#include <functional>

#include "omega/sim/motion.hpp"

namespace omega::sim::testing {

/// Root of f in [lo, hi], f(lo) and f(hi) of opposite signs, by bisection.
inline double bisect(const std::function<double(double)>& f, double lo, double hi) {
  double f_lo = f(lo);
  for (int i = 0; i < 200 && hi - lo > 1e-14; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double f_mid = f(mid);
    if ((f_mid > 0.0) == (f_lo > 0.0)) {
      lo = mid;
      f_lo = f_mid;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

/// R^T (R(t+h) - R(t-h)) / 2h, which is [omega]x for a consistent profile.
inline Mat3 numerical_rate_matrix(const MotionProfile& motion, double t, double h) {
  const Mat3 r = motion.state(t).orientation.toRotationMatrix();
  const Mat3 plus = motion.state(t + h).orientation.toRotationMatrix();
  const Mat3 minus = motion.state(t - h).orientation.toRotationMatrix();
  return r.transpose() * (plus - minus) / (2.0 * h);
}

inline Mat3 skew(const Vec3& v) {
  Mat3 m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

}  // namespace omega::sim::testing
