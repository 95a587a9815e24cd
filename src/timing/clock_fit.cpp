#include "omega/clock_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace omega {

namespace {

/// The offsets that slope `slope` leaves: (lowest, highest) = (max over k of
/// low_k - slope * index_k, min over k of high_k - slope * index_k, + slope).
struct OffsetRange {
  double lowest = 0.0;
  double highest = 0.0;
  [[nodiscard]] double width() const noexcept { return highest - lowest; }
};

OffsetRange offsets_at(std::span<const IntervalTag> tags, double slope) noexcept {
  double lowest = -std::numeric_limits<double>::infinity();
  double highest = std::numeric_limits<double>::infinity();
  for (const IntervalTag& tag : tags) {
    lowest = std::max(lowest, tag.low - slope * tag.index);
    highest = std::min(highest, tag.high - slope * tag.index);
  }
  return {lowest, highest + slope};
}

/// Where a concave f peaks on [a, b], by golden-section search. 90 steps
/// shrink the bracket by 0.618^90, past double precision.
template <typename F>
double argmax_concave(F f, double a, double b) noexcept {
  const double ratio = (std::sqrt(5.0) - 1.0) / 2.0;
  double c = b - ratio * (b - a);
  double d = a + ratio * (b - a);
  double fc = f(c);
  double fd = f(d);
  for (int step = 0; step < 90 && b - a > 0.0; ++step) {
    if (fc >= fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - ratio * (b - a);
      fc = f(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + ratio * (b - a);
      fd = f(d);
    }
  }
  return 0.5 * (a + b);
}

/// The end of the slopes every tag allows, from `inside` (allowed) towards
/// `outside`, by bisection.
double last_allowed_slope(std::span<const IntervalTag> tags, double inside,
                          double outside) noexcept {
  if (offsets_at(tags, outside).width() >= 0.0) return outside;
  for (int step = 0; step < 90; ++step) {
    const double mid = 0.5 * (inside + outside);
    (offsets_at(tags, mid).width() >= 0.0 ? inside : outside) = mid;
  }
  return inside;
}

/// The line of slope `slope` through the tags, its offset at the centre of
/// what every line with a slope in [from, to] that meets all tags allows.
IntervalLine line_at(std::span<const IntervalTag> tags, double slope, double from,
                     double to) noexcept {
  IntervalLine line;
  line.slope = slope;
  const OffsetRange range = offsets_at(tags, slope);
  line.offset = 0.5 * (range.lowest + range.highest);
  line.half_width = 0.5 * range.width();
  if (line.half_width < 0.0) return line;
  // Every line the tags allow: its slopes form one interval, and over it the
  // lowest offset (a maximum of lines, convex) and the highest (concave)
  // have one extreme each.
  from = std::max(from, last_allowed_slope(tags, slope, from));
  to = std::min(to, last_allowed_slope(tags, slope, to));
  const double lowest =
      offsets_at(tags,
                 argmax_concave([tags](double s) { return -offsets_at(tags, s).lowest; }, from, to))
          .lowest;
  const double highest =
      offsets_at(tags,
                 argmax_concave([tags](double s) { return offsets_at(tags, s).highest; }, from, to))
          .highest;
  // At index 0 (the tags' reference, the newest) the lines that meet every
  // tag span [lowest, highest]: its centre errs least in the worst case,
  // less than the widest slope's own centre, which the far tags' leverage
  // pulls about.
  line.offset = 0.5 * (lowest + highest);
  line.offset_bound = 0.5 * (highest - lowest);
  return line;
}

}  // namespace

IntervalLine fit_interval_line(std::span<const IntervalTag> tags, double slope_min,
                               double slope_max) noexcept {
  IntervalLine line;
  if (tags.empty() || !(slope_max >= slope_min)) {
    line.half_width = -std::numeric_limits<double>::infinity();
    return line;
  }
  // The width is the slope plus a minimum of lines minus a maximum of lines:
  // concave in the slope.
  line.slope = argmax_concave([tags](double slope) { return offsets_at(tags, slope).width(); },
                              slope_min, slope_max);
  return line_at(tags, line.slope, slope_min, slope_max);
}

SharedSlopeFit fit_shared_slope(std::span<const IntervalTag> first,
                                std::span<const IntervalTag> second, double slope_min,
                                double slope_max) noexcept {
  SharedSlopeFit fit;
  if (first.empty() || second.empty() || !(slope_max >= slope_min)) {
    fit.first.half_width = fit.second.half_width = -std::numeric_limits<double>::infinity();
    return fit;
  }
  // Each width is concave in the slope, and so is the smaller of the two:
  // the slope that leaves both clocks the most room.
  const double slope = argmax_concave(
      [first, second](double s) {
        return std::min(offsets_at(first, s).width(), offsets_at(second, s).width());
      },
      slope_min, slope_max);
  // The slopes both sets allow bound each offset: a line of one clock is
  // only possible with a slope the other clock allows too.
  double from = slope_min;
  double to = slope_max;
  if (offsets_at(first, slope).width() >= 0.0 && offsets_at(second, slope).width() >= 0.0) {
    from = std::max(last_allowed_slope(first, slope, slope_min),
                    last_allowed_slope(second, slope, slope_min));
    to = std::min(last_allowed_slope(first, slope, slope_max),
                  last_allowed_slope(second, slope, slope_max));
  }
  fit.first = line_at(first, slope, from, to);
  fit.second = line_at(second, slope, from, to);
  return fit;
}

ChipClock::ChipClock(const Config& config) : config_(config) {
  config_.window_tags = std::clamp<std::size_t>(config_.window_tags, 2, kMaxTags);
}

void ChipClock::add_strobe(double low_ns, double high_ns) noexcept {
  strobes_[strobe_next_] = {low_ns, high_ns};
  strobe_next_ = (strobe_next_ + 1) % kStrobes;
  strobe_count_ = std::min(strobe_count_ + 1, kStrobes);
}

bool ChipClock::add_tag(std::int64_t index, double rough_ns) noexcept {
  // The edge fell within the period before the tagged sample: expect it half
  // a period before the sample's time, which the fitted clock knows far
  // better than the frame's rough time once it is established. Matched to
  // the rough time itself, a tag one period after its edge lies as near the
  // next strobe when strobes are two periods apart.
  const bool fitted = established();
  const double period = fitted ? fit_.slope : config_.nominal_period_ns;
  const double expected_ns = (fitted ? time_ns(index) : rough_ns) - 0.5 * period;
  const std::array<double, 2>* best = nullptr;
  double best_distance = config_.match_window_ns;
  for (std::size_t i = 0; i < strobe_count_; ++i) {
    const std::array<double, 2>& edge = strobes_[i];
    const double distance = std::abs(0.5 * (edge[0] + edge[1]) - expected_ns);
    if (distance < best_distance) {
      best = &edge;
      best_distance = distance;
    }
  }
  if (best == nullptr) {
    ++unmatched_;
    return false;
  }
  tags_[next_] = Tag{index, (*best)[0], (*best)[1]};
  next_ = (next_ + 1) % kMaxTags;
  count_ = std::min(count_ + 1, config_.window_tags);
  ref_index_ = index;
  ref_ns_ = (*best)[0];
  refit();
  if (fit_.half_width < 0.0) {
    // No line meets every tag: a clock that drifted further over the window
    // than a line allows, or a tag matched to the wrong strobe. The newest
    // tag is kept and the window refills; waiting for the bad tag to leave
    // a full window would leave the clock unestablished for seconds.
    ++contradictions_;
    count_ = 1;
    fit_ = IntervalLine{};
  }
  return true;
}

void ChipClock::restart() noexcept {
  count_ = 0;
  next_ = 0;
  fit_ = IntervalLine{};
}

std::size_t ChipClock::window(std::array<IntervalTag, kMaxTags>& out) const noexcept {
  for (std::size_t i = 0; i < count_; ++i) {
    const Tag& tag = tags_[(next_ + kMaxTags - 1 - i) % kMaxTags];
    out[i] = IntervalTag{static_cast<double>(tag.index - ref_index_), tag.low_ns - ref_ns_,
                         tag.high_ns - ref_ns_};
  }
  return count_;
}

void ChipClock::refit() noexcept {
  if (count_ < 2) return;
  std::array<IntervalTag, kMaxTags> tags{};
  const std::size_t n = window(tags);
  const double period = config_.nominal_period_ns;
  fit_ = fit_interval_line(std::span<const IntervalTag>(tags.data(), n),
                           period * (1.0 - config_.max_clock_error),
                           period * (1.0 + config_.max_clock_error));
}

bool ChipClock::refit_shared(ChipClock& first, ChipClock& second) noexcept {
  if (first.count_ < 2 || second.count_ < 2) return true;
  std::array<IntervalTag, kMaxTags> a{};
  std::array<IntervalTag, kMaxTags> b{};
  const std::size_t na = first.window(a);
  const std::size_t nb = second.window(b);
  const double period = first.config_.nominal_period_ns;
  const SharedSlopeFit fit = fit_shared_slope(std::span<const IntervalTag>(a.data(), na),
                                              std::span<const IntervalTag>(b.data(), nb),
                                              period * (1.0 - first.config_.max_clock_error),
                                              period * (1.0 + first.config_.max_clock_error));
  if (fit.first.half_width < 0.0 || fit.second.half_width < 0.0) {
    first.refit();
    second.refit();
    return false;
  }
  first.fit_ = fit.first;
  second.fit_ = fit.second;
  return true;
}

bool ChipClock::established() const noexcept {
  return count_ >= config_.min_tags && fit_.half_width >= 0.0 &&
         fit_.offset_bound < 0.25 * config_.nominal_period_ns;
}

double ChipClock::period_ns() const noexcept {
  return count_ >= 2 ? fit_.slope : config_.nominal_period_ns;
}

double ChipClock::time_ns(std::int64_t index) const noexcept {
  if (count_ == 0) return 0.0;
  const auto from_ref = static_cast<double>(index - ref_index_);
  if (count_ < 2) {
    // One tag: the sample fell within a period after the edge.
    return ref_ns_ + 0.5 * config_.nominal_period_ns + config_.nominal_period_ns * from_ref;
  }
  return ref_ns_ + fit_.offset + fit_.slope * from_ref;
}

}  // namespace omega
