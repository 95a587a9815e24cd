// The fused estimator's acquisition fit (src/estimators/fused.cpp): started
// on a body already in motion, in kGeneral, the direction of the rate is a
// whole circle, which no set of branches covers; a least-squares fit over the
// first samples finds it. Pure: no I/O, no allocation. Private to the
// estimators.
//
// omega(t) = omega0 + I(t) - b t, I the integral of the measured alpha and b
// its (unknown, constant) error; |omega(t)|^2 = m(t) - k, k the unknown
// offset of the centripetal signal. To first order in b,
//   m(t) - m0 - |I|^2 = k' + 2 omega0 . I - 2 t (omega0 . b) - 2 t (I . b),
// linear in (k', omega0, omega0 . b, b): least squares. Estimating b and k'
// keeps the fit honest over windows long enough for alpha to excite every
// direction.
#pragma once

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace omega::fused_detail {

template <int R>
class RateAcquisition {
 public:
  using Rates = Eigen::Matrix<double, R, 1>;
  using RateCov = Eigen::Matrix<double, R, R>;

  /// A fit that has not decided in this long starts again from the current
  /// sample (its first-order treatment of b loses accuracy as b t grows).
  static constexpr double kRestartS = 10.0;

  /// The first sample of a fit: the centripetal signal m = |omega|^2 + k and
  /// the measured alpha (a copy: a restart passes the fit's own).
  void begin(double m, Rates alpha) {
    *this = RateAcquisition{};
    m0_ = m;
    alpha_previous_ = alpha;
  }

  /// One more sample, dt after the previous one.
  void add(double m, const Rates& alpha, double dt) {
    integral_ += 0.5 * (alpha + alpha_previous_) * dt;
    alpha_previous_ = alpha;
    elapsed_s_ += dt;
    const double t = elapsed_s_;
    Fit phi;
    phi(0) = 1.0;
    phi.template segment<R>(1) = 2.0 * integral_;
    phi(1 + R) = -2.0 * t;
    phi.template segment<R>(2 + R) = -2.0 * t * integral_;
    const double residual = m - m0_ - integral_.squaredNorm();
    normal_ += phi * phi.transpose();
    rhs_ += residual * phi;
  }

  /// The rate now and its covariance, once the fit has decided: true then.
  /// noise2: the centripetal noise variance per independent sample (the
  /// sums are correlated over a span, weighted accordingly); floor: the
  /// smallest rate sigma a start is given. A fit that has run kRestartS
  /// without deciding starts again at m.
  bool resolve(double m, double y1_sigma_total, double noise2, double floor, Rates& rate,
               RateCov& cov) {
    Rates omega0;
    Rates bias;
    if (solve(y1_sigma_total, noise2, omega0, cov, bias)) {
      const bool decisive = cov.trace() < R * std::max(0.04 * omega0.squaredNorm(), floor * floor);
      if (decisive) {
        rate = omega0 + integral_ - bias * elapsed_s_;
        cov += RateCov::Identity() * floor * floor;
        return true;
      }
    }
    // A steady spin never decides; restart so old sums do not pile up.
    if (elapsed_s_ > kRestartS) begin(m, alpha_previous_);
    return false;
  }

 private:
  static constexpr int kFit = 2 + 2 * R;  ///< k', omega0, omega0 . b, b
  using Fit = Eigen::Matrix<double, kFit, 1>;
  using FitCov = Eigen::Matrix<double, kFit, kFit>;

  /// omega0, its covariance (the rate now shares it, to first order) and the
  /// alpha error b. In kGeneral, a component of omega0 along a direction
  /// alpha has not excited stays undetermined; it is accepted as zero when
  /// |omega0|^2 = m0 leaves no room for it, and otherwise the fit waits.
  bool solve(double y1_sigma_total, double noise2, Rates& omega0, RateCov& cov, Rates& bias) const {
    // The sums are those of the linear form in theta = (k', omega0, c, b);
    // the fit itself keeps c = omega0 . b (a free c would be collinear with
    // omega0 for a body starting from rest under constant alpha, I ~ t).
    // Gauss-Newton on p = (k', omega0, b), from p = 0.
    constexpr int kP = 1 + 2 * R;
    using Param = Eigen::Matrix<double, kP, 1>;
    using ParamCov = Eigen::Matrix<double, kP, kP>;
    Param p = Param::Zero();
    ParamCov inverse = ParamCov::Zero();
    for (int iteration = 0; iteration < 4; ++iteration) {
      const Rates w0 = p.template segment<R>(1);
      const Rates b = p.template segment<R>(1 + R);
      Fit theta;
      theta(0) = p(0);
      theta.template segment<R>(1) = w0;
      theta(1 + R) = w0.dot(b);
      theta.template segment<R>(2 + R) = b;
      Eigen::Matrix<double, kFit, kP> G = Eigen::Matrix<double, kFit, kP>::Zero();
      G(0, 0) = 1.0;
      G.template block<R, R>(1, 1).setIdentity();
      G.template block<1, R>(1 + R, 1) = b.transpose();
      G.template block<1, R>(1 + R, 1 + R) = w0.transpose();
      G.template block<R, R>(2 + R, 1 + R).setIdentity();
      const ParamCov H = G.transpose() * normal_ * G;
      const Param gradient = G.transpose() * (rhs_ - normal_ * theta);
      const Eigen::SelfAdjointEigenSolver<ParamCov> eig(H);
      const auto& lambda = eig.eigenvalues();
      if (!(lambda(kP - 1) > 0.0)) return false;
      // Pseudo-inverse: directions the data do not constrain get a huge
      // variance instead of a division by (almost) zero.
      inverse.setZero();
      for (int i = 0; i < kP; ++i) {
        const double l = std::max(lambda(i), 1e-12 * lambda(kP - 1));
        inverse += eig.eigenvectors().col(i) * eig.eigenvectors().col(i).transpose() / l;
      }
      p += inverse * gradient;
    }
    omega0 = p.template segment<R>(1);
    bias = p.template segment<R>(1 + R);
    cov = noise2 * inverse.template block<R, R>(1, 1);
    if constexpr (R == 2) {
      const Eigen::SelfAdjointEigenSolver<RateCov> rate_eig(cov);
      const double worst = rate_eig.eigenvalues()(1);
      const Rates poor = rate_eig.eigenvectors().col(1);
      const double well_sq = omega0.squaredNorm() - std::pow(omega0.dot(poor), 2);
      if (worst > std::max(0.04 * omega0.squaredNorm(), 1e-4)) {
        const double room = m0_ - p(0) - well_sq;
        if (room > 3.0 * y1_sigma_total) return false;
        omega0 -= omega0.dot(poor) * poor;
        cov += (std::max(room, 0.0) + y1_sigma_total - worst) * poor * poor.transpose();
      }
    } else {
      (void)y1_sigma_total;
    }
    return true;
  }

  double m0_ = 0.0;
  double elapsed_s_ = 0.0;
  Rates integral_ = Rates::Zero();
  Rates alpha_previous_ = Rates::Zero();
  FitCov normal_ = FitCov::Zero();
  Fit rhs_ = Fit::Zero();
};

}  // namespace omega::fused_detail
