// The fused estimator: an extended Kalman filter in the baseline frame, with
// the measured alpha as its input and the centripetal component as its
// measurement. The model is described in include/omega/estimators.hpp.
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "consistency_monitor.hpp"
#include "omega/estimators.hpp"
#include "rate_ekf.hpp"

namespace omega {

class FusedEstimator::Impl {
 public:
  virtual ~Impl() = default;
  virtual Estimate update(const EstimatorInput& input) noexcept = 0;
  virtual void reset() noexcept = 0;
  /// Gt * [a1 / g; 0; 1] * |d| per frame channel, m/s^2 (NaN if not estimated).
  virtual Vec3 differential_error_frame(const Vec3& accel1) const noexcept = 0;
  virtual bool tracking() const noexcept = 0;
};

namespace {

using fused_detail::Innovation;
using fused_detail::kAlphaChannel;
using fused_detail::kAlphaSign;
using fused_detail::kRow;
using fused_detail::RateEkf;
using fused_detail::Row;

template <int R>
class FusedCore final : public FusedEstimator::Impl {
 public:
  using Ekf = RateEkf<R>;
  using Rates = typename Ekf::Rates;
  using RateCov = typename Ekf::RateCov;

  FusedCore(const EstimatorContext& context, const FusedConfig& config)
      : context_(context),
        config_(config),
        noise_(differential_noise(context)),
        // Updates come once per correlation span (advance()).
        monitor_(static_cast<int>(std::lround(kConsistencyWindowS * context.sample_rate_hz /
                                              noise_.correlation_samples))) {
    // Columns: a1 along (d_hat, e2, e3) in g (the differential scale and
    // misalignment E2 - E1 acting on the common specific force), y (sensor
    // 2's own scale and misalignment acting on the difference itself), the
    // bias. The frame is treated like the sensor axes: the entry of each row
    // in its own channel's column is a scale error, the others misalignments.
    const AccelErrorModel& e = context_.errors;
    const double drift_g = noise_.scale_drift_per_g_rts * noise_.scale_drift_per_g_rts;
    const double drift = e.scale_drift_rts * e.scale_drift_rts;
    for (int row = 0; row < Ekf::kErrorRows; ++row) {
      const int c = Ekf::channel_of_row(row);
      Row prior;
      Row walk;
      for (int k = 0; k < 3; ++k) {
        const double per_g = k == c ? noise_.scale_sigma_per_g : noise_.misalignment_sigma_per_g;
        const double own = k == c ? e.scale_sigma : e.misalignment_sigma_rad;
        prior(k) = per_g * per_g;
        prior(3 + k) = own * own;
        walk(k) = drift_g;
        walk(3 + k) = drift;
      }
      prior(6) = noise_.bias_sigma * noise_.bias_sigma;
      walk(6) = noise_.bias_drift_rts * noise_.bias_drift_rts;
      if (row != 0) {
        // An alpha row's scale on its own channel is not estimated: it and
        // the centripetal row's scale on -|w|^2 change the model together
        // (alpha scaled by 1 + s scales w by 1 + s, which -(1 - 2s)|w|^2
        // hides), so one of the pair is unobservable, and an EKF left to
        // estimate both walks along it and drifts over minutes. The scale of
        // -|w|^2 stays, pinned by the centripetal measurement itself; the
        // alpha channel's residual scale goes into sigma instead (output()).
        prior(3 + c) = 0.0;
        walk(3 + c) = 0.0;
      }
      ekf_.set_row_model(row, prior, walk);
    }
    reset();
  }

  void reset() noexcept override {
    restart_acquisition();
    has_previous_ = false;
    coast_s_ = 0.0;
    samples_to_update_ = 0;
  }

  bool tracking() const noexcept override { return phase_ == Phase::kTrack; }

  Vec3 differential_error_frame(const Vec3& accel1) const noexcept override {
    const Row u = regressor(context_.frame.to_frame(accel1), Vec3::Zero(), 0.0);
    Vec3 out;
    for (int c = 0; c < 3; ++c) {
      Row row;
      out(c) = ekf_.row(c, row) ? row.dot(u) * context_.frame.length_m
                                : std::numeric_limits<double>::quiet_NaN();
    }
    return out;
  }

  Estimate update(const EstimatorInput& input) noexcept override {
    const BaselineFrame& frame = context_.frame;
    const Vec3 y = normalized_difference(input.accel2_mps2 - input.accel1_mps2, frame);
    const Vec3 a1_frame = frame.to_frame(input.accel1_mps2);
    const double dt = has_previous_ ? input.dt_s : 0.0;
    const double omega_parallel =
        (R == 2 && config_.remove_cross_terms_with_gyro && input.omega_parallel_radps)
            ? *input.omega_parallel_radps
            : 0.0;
    noise_scale2_ = std::max(1.0, input.accel_noise_scale * input.accel_noise_scale);
    const double y1_sigma_total =
        std::sqrt(noise_variance() + systematic_variance(input.accel1_mps2));

    bool inconsistent = false;
    if (input.saturated) {
      if (phase_ == Phase::kTrack) coast(ekf_, dt, omega_parallel);
      for (int b = 0; b < branch_count_; ++b) coast(branches_[b].ekf, dt, omega_parallel);
      if (phase_ == Phase::kTrack || branch_count_ > 0) coast_s_ += dt;
    } else {
      coast_s_ = 0.0;
      // Stillness is a property of the data, not of a filter: one test.
      const Verdict verdict = observe_stillness(y, regressor(a1_frame, y, 0.0), input.accel1_mps2);
      const bool update_due = --samples_to_update_ <= 0;
      if (update_due) samples_to_update_ = noise_.correlation_samples;
      if constexpr (R == 2) {
        if (phase_ == Phase::kStart || phase_ == Phase::kAcquire) {
          if (acq_fresh_) {
            acq_ = Acquisition{};
            acq_.m0 = -y(0);
            acq_.alpha_previous = raw_alpha(y);
            acq_fresh_ = false;
          } else {
            accumulate_acquisition(y, dt);
          }
        }
      }
      switch (phase_) {
        case Phase::kStart: start_up(verdict, y, y1_sigma_total); break;
        case Phase::kAcquire:
          start_up(verdict, y, y1_sigma_total);
          if (phase_ == Phase::kAcquire) try_resolve(-y(0), y1_sigma_total);
          break;
        case Phase::kBranches:
          follow_branches(y, a1_frame, dt, omega_parallel, verdict, update_due);
          break;
        case Phase::kTrack: {
          const Step step =
              advance(ekf_, y, a1_frame, dt, omega_parallel, verdict == Verdict::kRest, update_due);
          if (step.updated) inconsistent = monitor_.add(step.innovation.nis);
          break;
        }
      }
    }
    if (!input.saturated) {
      y_previous_ = y;
      a1_previous_ = a1_frame;
      has_previous_ = true;
    }
    Estimate est = output(input, y, a1_frame, omega_parallel, y1_sigma_total);
    if (inconsistent) {
      est.flags |= kEstInconsistent | kEstNotConverged;
      restart_acquisition();
    }
    return est;
  }

 private:
  /// kStart: deciding between rest and motion (the stillness test).
  /// kBranches: moving, the sign (kGeneral: the direction) of the rate not
  ///   yet known; one filter per hypothesis, weighed by how well each
  ///   predicts the centripetal signal.
  /// kTrack: one filter.
  /// kAcquire (kGeneral): moving, the direction of the rate found by a fit
  ///   (solve_initial_rate) before one filter starts.
  enum class Phase : std::uint8_t { kStart, kBranches, kAcquire, kTrack };

  enum class Verdict : std::uint8_t {
    kNone,    ///< inside a block
    kMoving,  ///< a block ended that was not still
    kStill,   ///< a still block, not yet enough of them
    kRest,    ///< a run of still blocks that agree: at rest
  };

  /// [a1 / g; y; 1], except that the centripetal entry of y is the model's
  /// -|w|^2, not the measured y1: the measured one would carry the very noise
  /// it is then compared with (in the y1 update, and through the alpha
  /// channels' integration), and the filter would learn to explain that
  /// noise as a scale error, drifting over minutes. The alpha entries have
  /// no such twin: alpha is an input, its noise enters no measurement.
  static Row regressor(const Vec3& accel1_frame, const Vec3& y, double omega_perp_sq) {
    Row u;
    u << accel1_frame / kStandardGravity, -omega_perp_sq, y(1), y(2), 1.0;
    return u;
  }

  /// Per-sample variance of y1 after the low-pass, with the measured noise.
  double noise_variance() const { return noise_.filtered_variance * noise_scale2_; }

  double systematic_variance(const Vec3& accel1) const {
    const double a_g = accel1.norm() / kStandardGravity;
    const double per_g2 = noise_.scale_sigma_per_g * noise_.scale_sigma_per_g +
                          2.0 * noise_.misalignment_sigma_per_g * noise_.misalignment_sigma_per_g;
    return noise_.bias_sigma * noise_.bias_sigma + per_g2 * a_g * a_g;
  }

  /// The rate below which the centripetal signal cannot be told from its own
  /// noise and calibration residuals.
  static double rest_rate(double y1_sigma_total) { return std::sqrt(3.0 * y1_sigma_total); }

  /// Before any filter runs: is the body at rest, or moving? Rest is what
  /// the stillness test says (three still blocks), not what a small
  /// centripetal signal suggests: a slow spin looks small too.
  void start_up(Verdict verdict, const Vec3& y, double y1_sigma_total) {
    if (verdict == Verdict::kRest) {
      // At rest: the rate is zero, as a gyro is started at rest, and the
      // alpha channels read only their own errors.
      const double s0 = config_.initial_rate_sigma_radps;
      ekf_.start(Rates::Zero(), RateCov::Identity() * s0 * s0);
      if (config_.zero_rate_at_rest) apply_rest(ekf_);
      begin_tracking();
    } else if (verdict == Verdict::kMoving && phase_ == Phase::kStart) {
      // kGeneral's direction is a whole circle: a fit finds it (below).
      if constexpr (R == 1) {
        spawn_branches(y, y1_sigma_total);
      } else {
        phase_ = Phase::kAcquire;
      }
    }
  }

  Rates raw_alpha(const Vec3& y) const {
    Rates a;
    for (int j = 0; j < R; ++j) a(j) = kAlphaSign[j] * y(kAlphaChannel[j]);
    return a;
  }

  /// Acquisition: omega(t) = omega0 + I(t) - b t, I the integral of the
  /// measured alpha and b its (unknown, constant) error; |omega(t)|^2 =
  /// m(t) - k, k the unknown offset of the centripetal signal. To first
  /// order in b,
  ///   m(t) - m0 - |I|^2 = k' + 2 omega0 . I - 2 t (omega0 . b) - 2 t (I . b),
  /// linear in (k', omega0, omega0 . b, b): least squares. Estimating b and
  /// k' keeps the fit honest over windows long enough for alpha to excite
  /// every direction.
  void accumulate_acquisition(const Vec3& y, double dt) {
    const Rates a = raw_alpha(y);
    acq_.integral += 0.5 * (a + acq_.alpha_previous) * dt;
    acq_.alpha_previous = a;
    acq_.elapsed_s += dt;
    const double t = acq_.elapsed_s;
    Fit phi;
    phi(0) = 1.0;
    phi.template segment<R>(1) = 2.0 * acq_.integral;
    phi(1 + R) = -2.0 * t;
    phi.template segment<R>(2 + R) = -2.0 * t * acq_.integral;
    const double residual = -y(0) - acq_.m0 - acq_.integral.squaredNorm();
    acq_.normal += phi * phi.transpose();
    acq_.rhs += residual * phi;
  }

  void try_resolve(double squared, double y1_sigma_total) {
    Rates omega0;
    RateCov cov;
    Rates bias;
    if (solve_initial_rate(y1_sigma_total, omega0, cov, bias)) {
      const double floor = config_.initial_rate_sigma_radps;
      const bool decisive = cov.trace() < R * std::max(0.04 * omega0.squaredNorm(), floor * floor);
      if (decisive) {
        const Rates now = omega0 + acq_.integral - bias * acq_.elapsed_s;
        ekf_.start(now, cov + RateCov::Identity() * floor * floor);
        begin_tracking();
        return;
      }
    }
    if (acq_.elapsed_s > kAcquireRestartS) {
      // A steady spin never decides; restart so old sums do not pile up.
      const Rates keep = acq_.alpha_previous;
      acq_ = Acquisition{};
      acq_.m0 = squared;
      acq_.alpha_previous = keep;
    }
  }

  /// omega0, its covariance (the rate now shares it, to first order) and the
  /// alpha error b. In kGeneral, a component of omega0 along a direction
  /// alpha has not excited stays undetermined; it is accepted as zero when
  /// |omega0|^2 = m0 leaves no room for it, and otherwise the fit waits.
  bool solve_initial_rate(double y1_sigma_total, Rates& omega0, RateCov& cov, Rates& bias) const {
    // Samples are correlated over correlation_samples: weight accordingly.
    const double noise2 =
        noise_.filtered_variance * static_cast<double>(noise_.correlation_samples);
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
      const ParamCov H = G.transpose() * acq_.normal * G;
      const Param gradient = G.transpose() * (acq_.rhs - acq_.normal * theta);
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
        const double room = acq_.m0 - p(0) - well_sq;
        if (room > 3.0 * y1_sigma_total) return false;
        omega0 -= omega0.dot(poor) * poor;
        cov += (std::max(room, 0.0) + y1_sigma_total - worst) * poor * poor.transpose();
      }
    } else {
      (void)y1_sigma_total;
    }
    return true;
  }

  /// kFixedAxis, moving, at a rate whose magnitude y1 gives, within the
  /// calibration residuals, and whose sign it cannot give at all: one filter
  /// per hypothesis, + and - times kMagnitudeNodes quantiles of |omega|^2 =
  /// m +- its sigma (a single Gaussian in |omega| would miss the small rates
  /// that a differential bias makes look large: near zero sqrt(m) is
  /// anything but linear). Only the motion tells them apart: alpha carries
  /// each hypothesis along its own path, and the wrong ones soon predict a
  /// centripetal signal that is not measured, each filter's own error states
  /// having had their chance to explain it. A constant spin never tells the
  /// signs apart, and none is chosen.
  void spawn_branches(const Vec3& y, double y1_sigma_total) {
    static_assert(R == 1, "kGeneral finds its direction with the acquisition fit");
    const double m = -y(0);
    const double floor = config_.initial_rate_sigma_radps;
    std::array<double, kMagnitudeNodes> radius{};
    for (int k = 0; k < kMagnitudeNodes; ++k) {
      const double z = kMagnitudeSpanSigmas * (2.0 * k / (kMagnitudeNodes - 1) - 1.0);
      radius[static_cast<std::size_t>(k)] = std::sqrt(std::max(m + z * y1_sigma_total, 0.0));
    }
    branch_count_ = 0;
    for (int k = 0; k < kMagnitudeNodes; ++k) {
      const auto at = [&](int i) {
        return radius[static_cast<std::size_t>(std::clamp(i, 0, kMagnitudeNodes - 1))];
      };
      // Half the spacing to the neighbouring nodes, so the set covers the band.
      const double radial_sd =
          0.25 * (at(k + 1) - at(k - 1)) * (k == 0 || k == kMagnitudeNodes - 1 ? 2.0 : 1.0);
      const double radial_var = radial_sd * radial_sd + floor * floor;
      for (const double sign : {1.0, -1.0}) {
        Branch& branch = branches_[static_cast<std::size_t>(branch_count_++)];
        branch.ekf = ekf_;  // the configured priors and walks
        branch.ekf.start(Rates::Constant(sign * at(k)), RateCov::Constant(radial_var));
        branch.log_weight = 0.0;
      }
    }
    phase_ = Phase::kBranches;
    merge_close_branches();
  }

  void follow_branches(const Vec3& y, const Vec3& a1_frame, double dt, double omega_parallel,
                       Verdict verdict, bool update_due) {
    for (int b = 0; b < branch_count_; ++b) {
      const Step step = advance(branches_[b].ekf, y, a1_frame, dt, omega_parallel,
                                verdict == Verdict::kRest, update_due);
      if (step.updated) branches_[b].log_weight += step.innovation.log_likelihood;
    }
    double best = -std::numeric_limits<double>::infinity();
    for (int b = 0; b < branch_count_; ++b) best = std::max(best, branches_[b].log_weight);
    // Normalised so that the best is 0; a branch whose evidence is this far
    // below the best is dropped: it is kBranchOdds times less likely.
    int kept = 0;
    for (int b = 0; b < branch_count_; ++b) {
      branches_[b].log_weight -= best;
      if (branches_[b].log_weight > -std::log(kBranchOdds)) {
        if (kept != b) branches_[kept] = branches_[b];
        ++kept;
      }
    }
    branch_count_ = kept;
    merge_close_branches();
  }

  /// Branches that now describe nearly the same rate (means within
  /// kMergeSigmas of their combined sigma) become one, a Gaussian that
  /// covers both: at a turning point +|w| and -|w| are the same rate, and
  /// two magnitudes that both still fit are one uncertain magnitude. Rates
  /// of opposite sign are apart by 2 |w|, so they merge only near zero.
  /// When one branch is left, it is the filter.
  void merge_close_branches() {
    for (int i = 0; i < branch_count_; ++i) {
      for (int j = branch_count_ - 1; j > i; --j) {
        Ekf& a = branches_[i].ekf;
        const Ekf& b = branches_[j].ekf;
        const double gap = (a.rates() - b.rates()).squaredNorm();
        if (gap > kMergeSigmas * kMergeSigmas * (a.rate_cov().trace() + b.rate_cov().trace())) {
          continue;
        }
        const double wa = std::exp(branches_[i].log_weight);
        const double wb = std::exp(branches_[j].log_weight);
        a.merge(b, wa / (wa + wb));
        branches_[i].log_weight = std::log(wa + wb);
        for (int k = j; k + 1 < branch_count_; ++k) branches_[k] = branches_[k + 1];
        --branch_count_;
      }
    }
    if (branch_count_ == 1) {
      ekf_ = branches_[0].ekf;
      branch_count_ = 0;
      begin_tracking();
    }
  }

  void begin_tracking() {
    phase_ = Phase::kTrack;
    monitor_.reset();
  }

  /// Back to the stillness test, with the signal's history (previous
  /// sample, dt) kept: after the monitor found the filter inconsistent with
  /// the data, and (with the history cleared) at reset.
  void restart_acquisition() noexcept {
    phase_ = Phase::kStart;
    still_ = Stillness{};
    branch_count_ = 0;
    monitor_.reset();
    acq_fresh_ = true;
  }

  struct Step {
    bool updated = false;  ///< a centripetal update was made
    Innovation innovation;
  };

  /// One sample for one filter: the strapdown prediction over dt with the
  /// mid-point alpha, the zero-rate update at rest, and (every
  /// correlation_samples) the centripetal update. The low-passed noise is
  /// correlated over correlation_samples: updating once per that span, with
  /// the filtered variance, uses each independent piece of noise once
  /// (updating every sample with R = S / dt would be right for a linear
  /// filter, but not for the quadratic update near zero, which correlated
  /// excursions would push towards a spurious rate).
  Step advance(Ekf& ekf, const Vec3& y, const Vec3& a1_frame, double dt, double omega_parallel,
               bool at_rest, bool update_due) const {
    const double omega_sq = ekf.rates().squaredNorm();
    const Row u = regressor(a1_frame, y, omega_sq);
    const double nominal_dt = 1.0 / context_.sample_rate_hz;
    double extra = 0.0;
    if (dt > 1.5 * nominal_dt) {
      const double gap = dt - nominal_dt;  // alpha interpolated across missed ticks
      const double err = 0.5 * config_.coast_jerk_sigma_radps3 * gap * gap;
      extra = err * err;
    }
    if (dt > 0.0) {
      const Vec3 y_mid = 0.5 * (y + y_previous_);
      const Row u_mid = regressor(0.5 * (a1_frame + a1_previous_), y_mid, omega_sq);
      ekf.predict(dt, y_mid, u_mid, omega_parallel,
                  noise_.psd * noise_scale2_ + config_.rate_model_noise, extra);
    }
    if (at_rest && config_.zero_rate_at_rest) apply_rest(ekf);
    Step step;
    if (update_due) {
      const double lowpass_excess =
          context_.filter_time_variance_s2 * ekf.alpha(y, u, omega_parallel).squaredNorm();
      step.innovation = ekf.update_centripetal(y(0) + lowpass_excess, u, noise_variance());
      step.updated = true;
    }
    return step;
  }

  /// While alpha is not measured (saturated input) the last good one is
  /// held; its error grows like jerk * T^2 / 2.
  void coast(Ekf& ekf, double dt, double omega_parallel) const {
    const double jerk = config_.coast_jerk_sigma_radps3;
    const double before = 0.5 * jerk * coast_s_ * coast_s_;
    const double after = 0.5 * jerk * (coast_s_ + dt) * (coast_s_ + dt);
    const Row u = regressor(a1_previous_, y_previous_, ekf.rates().squaredNorm());
    ekf.predict(dt, y_previous_, u, omega_parallel, noise_.psd * noise_scale2_,
                after * after - before * before);
  }

  void apply_rest(Ekf& ekf) const {
    const double r_rate = config_.rest_rate_sigma_radps * config_.rest_rate_sigma_radps;
    ekf.update_at_rest(still_.reference_y, still_.reference_u, r_rate, noise_variance());
  }

  /// Block-wise stillness test. A block (still_block_s) is still when
  ///  - every channel of y and of a1 stays within a band of kStillRange
  ///    per-sample noise sigmas (nothing moves fast inside it),
  ///  - its mean alpha (y2, y3) is within kStillShift sigmas of zero, the
  ///    sigma being the calibration residual plus the noise of a block mean
  ///    (a turning point is not rest: alpha is large there), and
  ///  - its mean centripetal signal is compatible with rest.
  /// The body is at rest once still_blocks consecutive blocks are, with
  /// block means of y and a1 that agree within kStillShift sigmas of a block
  /// mean's noise (a slow rotation about a non-vertical axis turns a1).
  Verdict observe_stillness(const Vec3& y, const Row& u, const Vec3& accel1) {
    Stillness& st = still_;
    if (st.count == 0) {
      st.y_min = st.y_max = y;
      st.a_min = st.a_max = accel1;
      st.y_sum.setZero();
      st.u_sum.setZero();
    }
    st.y_min = st.y_min.cwiseMin(y);
    st.y_max = st.y_max.cwiseMax(y);
    st.a_min = st.a_min.cwiseMin(accel1);
    st.a_max = st.a_max.cwiseMax(accel1);
    st.y_sum += y;
    st.u_sum += u;
    if (++st.count < block_samples()) return Verdict::kNone;

    const double block_s = st.count / context_.sample_rate_hz;
    const Vec3 y_mean = st.y_sum / st.count;
    const Row u_mean = st.u_sum / st.count;
    st.count = 0;
    const double sy = std::sqrt(noise_variance());
    const double sa = noise_.accel_filtered_sigma * std::sqrt(noise_scale2_);
    const double sy_mean = std::sqrt(noise_.psd * noise_scale2_ / block_s);
    const double sa_mean = std::sqrt(noise_.accel_psd * noise_scale2_ / block_s);
    const double s_alpha = std::sqrt(systematic_variance(accel1) + sy_mean * sy_mean);
    const double rest = rest_rate(std::sqrt(noise_variance() + systematic_variance(accel1)));
    const bool block_still = (st.y_max - st.y_min).maxCoeff() < kStillRange * sy &&
                             (st.a_max - st.a_min).maxCoeff() < kStillRange * sa &&
                             std::abs(y_mean(1)) < kStillShift * s_alpha &&
                             std::abs(y_mean(2)) < kStillShift * s_alpha &&
                             -y_mean(0) < rest * rest;
    if (!block_still) {
      st.blocks = 0;
      return Verdict::kMoving;
    }
    const double shift = kStillShift * std::sqrt(2.0);  // difference of two means
    const bool agrees =
        st.blocks > 0 && (y_mean - st.reference_y).cwiseAbs().maxCoeff() < shift * sy_mean &&
        ((u_mean - st.reference_u).template head<3>() * kStandardGravity).cwiseAbs().maxCoeff() <
            shift * sa_mean;
    if (!agrees) {
      // A still block that differs from the run before it: the body moved
      // between them. It starts a new run.
      const bool moved = st.blocks > 0;
      st.blocks = 1;
      st.reference_y = y_mean;
      st.reference_u = u_mean;
      if (moved) return Verdict::kMoving;
      return config_.still_blocks <= 1 ? Verdict::kRest : Verdict::kStill;
    }
    ++st.blocks;
    return st.blocks >= config_.still_blocks ? Verdict::kRest : Verdict::kStill;
  }

  int block_samples() const {
    return std::max(2,
                    static_cast<int>(std::lround(config_.still_block_s * context_.sample_rate_hz)));
  }

  Estimate output(const EstimatorInput& input, const Vec3& y, const Vec3& a1_frame,
                  double omega_parallel, double y1_sigma_total) const {
    const BaselineFrame& frame = context_.frame;
    Estimate est;
    if (input.saturated) est.flags |= kEstSaturatedInput;
    if (phase_ != Phase::kTrack) {
      // No filter yet, or several: the magnitude is known, its sign (and in
      // kGeneral its direction) is not. Reported as +|omega| about e2, with
      // a sigma that covers every hypothesis still standing.
      // |omega - (-|omega|)| = 2 |omega|: the sign's share of sigma is the
      // magnitude itself, the magnitude's own uncertainty comes on top.
      double magnitude = std::sqrt(std::max(-y(0), 0.0));
      double sigma = magnitude + rest_rate(y1_sigma_total);
      if (branch_count_ > 0) {
        // The magnitude stays the measured one: each hypothesis integrates
        // alpha, and in a steady spin with calibration residuals that drifts
        // more than its own sigma says. The spread of the hypotheses comes on
        // top, should they disagree by more.
        double total = 0.0;
        Rates mean = Rates::Zero();
        for (int b = 0; b < branch_count_; ++b) {
          const double w = std::exp(branches_[b].log_weight);
          total += w;
          mean += w * branches_[b].ekf.rates();
        }
        mean /= total;
        double spread = 0.0;
        for (int b = 0; b < branch_count_; ++b) {
          const Ekf& ekf = branches_[b].ekf;
          spread += std::exp(branches_[b].log_weight) / total *
                    (ekf.rate_cov().trace() + (ekf.rates() - mean).squaredNorm());
        }
        sigma = std::max(sigma, std::sqrt(spread));
      }
      est.omega = magnitude;
      est.omega_perp = magnitude * frame.e2;
      est.sigma = sigma;
      const Vec3 alpha_frame(0.0, -y(2), y(1));
      est.alpha_perp = frame.to_body(alpha_frame);
      est.alpha = alpha_frame(1);
      est.flags |= kEstNotConverged;
      if (magnitude > rest_rate(y1_sigma_total) || branch_count_ > 0) est.flags |= kEstSignUnknown;
    } else {
      const Rates w = ekf_.rates();
      const RateCov P = ekf_.rate_cov();
      const Vec3& y_used = input.saturated ? y_previous_ : y;
      const Vec3& a1_used = input.saturated ? a1_previous_ : a1_frame;
      const Rates a =
          ekf_.alpha(y_used, regressor(a1_used, y_used, w.squaredNorm()), omega_parallel);
      Vec3 w_frame = Vec3::Zero();
      Vec3 a_frame = Vec3::Zero();
      w_frame.template segment<R>(1) = w;
      a_frame.template segment<R>(1) = a;
      est.omega_perp = frame.to_body(w_frame);
      est.omega = signed_rate_about_axis(est.omega_perp, frame);
      est.alpha_perp = frame.to_body(a_frame);
      est.alpha = a_frame(1);
      // The alpha channel's unestimated scale (the constructor) leaves an
      // error proportional to the rate; the centripetal measurement pulls
      // back only part of it.
      const double sys = kUnestimatedAlphaScaleShare * context_.errors.scale_sigma * w.norm();
      if constexpr (R == 1) {
        est.sigma = std::sqrt(P(0, 0) + sys * sys);
      } else {
        // sigma of the signed magnitude: along the rate's own direction.
        const Eigen::Vector2d n =
            w.norm() > 0.0 ? Eigen::Vector2d(w / w.norm()) : Eigen::Vector2d::UnitX();
        est.sigma = std::sqrt(n.dot(P * n) + sys * sys);
      }
      // Converged: a small sigma, and a whole consistency window behind it.
      if (est.sigma > config_.converged_sigma_radps || !monitor_.proven()) {
        est.flags |= kEstNotConverged;
      }
    }
    if (input.omega_parallel_radps &&
        std::abs(*input.omega_parallel_radps) * est.omega_perp.norm() >
            context_.cross_term_flag_radps2) {
      est.flags |= kEstParallelRateCrossTerms;
    }
    return est;
  }

  struct Stillness {
    int count = 0;   ///< samples in the current block
    int blocks = 0;  ///< consecutive still blocks that agree
    Vec3 y_min = Vec3::Zero(), y_max = Vec3::Zero(), y_sum = Vec3::Zero();
    Vec3 a_min = Vec3::Zero(), a_max = Vec3::Zero();
    Row u_sum = Row::Zero();
    Vec3 reference_y = Vec3::Zero();  ///< mean of the first block of the run
    Row reference_u = Row::Zero();
  };
  /// Range (max - min) of a still block, and the largest shift of a block
  /// mean from the first, in filtered-noise sigmas.
  static constexpr double kStillRange = 6.0;
  /// The part of the alpha channel's scale error that stays in the rate on
  /// simulated swings (90-99 % coverage from 0.7 to 0.9).
  static constexpr double kUnestimatedAlphaScaleShare = 0.8;
  static constexpr double kStillShift = 3.0;

  /// Hypotheses about a rate met in motion (kFixedAxis): its sign times
  /// its magnitude (the spread of y1 over +-kMagnitudeSpanSigmas). kGeneral
  /// has none (its acquisition fit finds the direction).
  static constexpr int kMagnitudeNodes = 7;
  static constexpr double kMagnitudeSpanSigmas = 3.0;
  static constexpr int kBranchCount = R == 1 ? 2 * kMagnitudeNodes : 1;
  static constexpr double kMergeSigmas = 1.0;
  /// A hypothesis this many times less likely than the best is dropped.
  static constexpr double kBranchOdds = 1e6;
  /// The consistency monitor's window (consistency_monitor.hpp).
  static constexpr double kConsistencyWindowS = 1.0;

  struct Branch {
    Ekf ekf;
    double log_weight = 0.0;  ///< log evidence, the best branch at 0
  };

  static constexpr int kFit = 2 + 2 * R;  ///< k', omega0, omega0 . b, b
  using Fit = Eigen::Matrix<double, kFit, 1>;
  using FitCov = Eigen::Matrix<double, kFit, kFit>;
  struct Acquisition {
    double m0 = 0.0;
    double elapsed_s = 0.0;
    Rates integral = Rates::Zero();
    Rates alpha_previous = Rates::Zero();
    FitCov normal = FitCov::Zero();
    Fit rhs = Fit::Zero();
  };
  /// A fit that has not decided in this long starts again from the current
  /// sample (its first-order treatment of b loses accuracy as b t grows).
  static constexpr double kAcquireRestartS = 10.0;

  EstimatorContext context_;
  FusedConfig config_;
  DifferentialNoise noise_;
  Ekf ekf_;
  Acquisition acq_;
  bool acq_fresh_ = true;
  Phase phase_ = Phase::kStart;
  std::array<Branch, kBranchCount> branches_{};
  int branch_count_ = 0;
  ConsistencyMonitor monitor_;
  double noise_scale2_ = 1.0;  ///< measured / modelled noise variance, >= 1
  Vec3 y_previous_ = Vec3::Zero();
  Vec3 a1_previous_ = Vec3::Zero();
  bool has_previous_ = false;
  double coast_s_ = 0.0;
  int samples_to_update_ = 0;
  Stillness still_;
};

void check_positive(double value, const char* name, const char* meaning) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string("fused estimator: ") + name + " = " +
                                std::to_string(value) + " must be positive and finite (" + meaning +
                                ")");
  }
}

}  // namespace

FusedEstimator::FusedEstimator(const EstimatorContext& context, const FusedConfig& config) {
  check_positive(config.converged_sigma_radps, "converged_sigma_radps",
                 "rad/s; the 1-sigma below which the rate counts as converged");
  check_positive(config.initial_rate_sigma_radps, "initial_rate_sigma_radps",
                 "rad/s; the 1-sigma of the rate when starting from rest");
  check_positive(config.rest_rate_sigma_radps, "rest_rate_sigma_radps",
                 "rad/s; the 1-sigma of the rate pinned to zero at rest");
  check_positive(config.still_block_s, "still_block_s",
                 "s; the block length of the stillness test, e.g. 0.1");
  if (config.still_blocks < 1) {
    throw std::invalid_argument(
        "fused estimator: still_blocks = " + std::to_string(config.still_blocks) +
        " must be at least 1 (blocks of stillness before zero-rate updates)");
  }
  check_positive(config.coast_jerk_sigma_radps3, "coast_jerk_sigma_radps3",
                 "rad/s^3; how fast alpha may change while it is not measured");
  if (!(config.rate_model_noise >= 0.0) || !std::isfinite(config.rate_model_noise)) {
    throw std::invalid_argument(
        "fused estimator: rate_model_noise = " + std::to_string(config.rate_model_noise) +
        " must be zero or positive, (rad/s)^2/s");
  }
  if (config.rate_model == RateModel::kFixedAxis) {
    impl_ = std::make_unique<FusedCore<1>>(context, config);
  } else {
    impl_ = std::make_unique<FusedCore<2>>(context, config);
  }
}

FusedEstimator::~FusedEstimator() = default;
FusedEstimator::FusedEstimator(FusedEstimator&&) noexcept = default;
FusedEstimator& FusedEstimator::operator=(FusedEstimator&&) noexcept = default;

Estimate FusedEstimator::update(const EstimatorInput& input) noexcept {
  return impl_->update(input);
}
void FusedEstimator::reset() noexcept {
  impl_->reset();
}
bool FusedEstimator::tracking() const noexcept {
  return impl_->tracking();
}

Vec3 FusedEstimator::differential_bias_frame_mps2() const noexcept {
  return impl_->differential_error_frame(Vec3::Zero());
}

Vec3 FusedEstimator::differential_error_frame_mps2(const Vec3& accel1_mps2) const noexcept {
  return impl_->differential_error_frame(accel1_mps2);
}

}  // namespace omega
