// A chip's sample clock from its FSYNC tags (FIFO acquisition).
//
// A strobe on FSYNC is latched into the first sample at or after its rising
// edge (RM-MPU-9150A-00 4.3), so a tag on sample n says only that the edge
// fell in (s(n-1), s(n)]: an interval one sample period wide, not a point.
// For a clock s(n) = offset + period * n each tag bounds the offset to an
// interval that moves with the period. The fit takes the period that leaves
// the widest interval common to all tags and the offset at its centre, and
// bounds its error by the offsets of every line that meets all tags. The
// error shrinks as 1/N with N tags at unrelated phases, where a
// least-squares line through the interval centres gains only 1/sqrt(N).
//
// A tag at n of an edge known to lie in [t_low, t_high] (a kernel edge
// timestamp and its uncertainty, or the clock read before and after the
// write that drove the line) puts s(n) in (t_low, t_high + period); the
// error then shrinks as 1/N down to the timestamps' own uncertainty. With
// exact edges at 1 kHz it is about 1.9 ms / N RMS at the newest tag: 8 us
// with 256 tags (tests/timing/clock_fit_test.cpp). Two chips fitted to the
// same strobes are paired through their fitted clocks. (Fitting chip 2
// against chip 1 from the tags alone, x(m) in (n - 1, n + slope), needs no
// timestamp, but each tag's slack is then the sum of two phases and the
// error shrinks far slower: 206 us with 16 tags, 105 us with 256.)
// Pure: no I/O, no allocation.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace omega {

/// One tag: at `index` the line must lie in (low, high + slope).
struct IntervalTag {
  double index = 0.0;
  double low = 0.0;
  double high = 0.0;
};

struct IntervalLine {
  double offset = 0.0;  ///< the line's value at index 0
  double slope = 0.0;
  /// Half the width of the offsets every tag allows at this slope. Negative:
  /// no line meets every tag (timestamps less certain than said, or a tag
  /// matched to the wrong strobe); the magnitude is then how far the worst
  /// tag misses.
  double half_width = 0.0;
  /// How far from `offset` the offset of any line that meets every tag
  /// (any slope in the range) can be: a bound on the offset's error when
  /// the tags are right. 0 when half_width is negative.
  double offset_bound = 0.0;
};

/// The line y(m) = offset + slope * m with low_k < y(index_k) < high_k +
/// slope for every tag, at the slope in [slope_min, slope_max] that leaves
/// the widest range of offsets, and the offset at the centre of that range.
/// Needs two tags or more at different indices; index the tags from a
/// reference near them (the newest, say) to keep the arithmetic exact.
[[nodiscard]] IntervalLine fit_interval_line(std::span<const IntervalTag> tags, double slope_min,
                                             double slope_max) noexcept;

/// Two clocks of one period (two chips on one CLKIN reference), each with its
/// own phase: the slope that leaves both sets of tags the most room, and
/// each offset bounded by the lines whose slope both sets allow. With twice
/// the tags on one slope, the period is known better than either chip's
/// tags alone tell it.
struct SharedSlopeFit {
  IntervalLine first;
  IntervalLine second;
};
[[nodiscard]] SharedSlopeFit fit_shared_slope(std::span<const IntervalTag> first,
                                              std::span<const IntervalTag> second, double slope_min,
                                              double slope_max) noexcept;

/// One chip's sample clock, kept from its FSYNC tags against the strobes:
/// the time of every sample of its FIFO stream. Each tag is matched to the
/// strobe nearest half a period before the sample's time: the fitted time
/// once the clock is established, before that the frame's rough time (when
/// it was drained, less the frames queued after it). Then the last
/// `window_tags` tags are fitted.
/// A restarted stream (a FIFO reset) forgets its tags.
class ChipClock {
 public:
  struct Config {
    double nominal_period_ns = 1e6;
    double max_clock_error = 0.02;  ///< the period is searched within +-this
    std::size_t window_tags = 256;
    /// Tags before the clock is established (and the fit's bound must be
    /// under a quarter period).
    std::size_t min_tags = 8;
    /// A tag farther than this from every strobe is no tag of ours.
    double match_window_ns = 10e6;
  };
  explicit ChipClock(const Config& config);

  /// A strobe's rising edge, known to lie in [low_ns, high_ns].
  void add_strobe(double low_ns, double high_ns) noexcept;
  /// A tagged frame: `index` counts the stream's samples from 0 at its
  /// start; `rough_ns` is its time within a few sample periods. Returns
  /// false when no strobe matched it (counted in unmatched_tags()).
  bool add_tag(std::int64_t index, double rough_ns) noexcept;
  /// The FIFO was reset: a new stream, with no tags yet.
  void restart() noexcept;
  /// Two chips on one reference clock: both fitted with one period
  /// (fit_shared_slope). Where no shared line meets both windows (the chips
  /// do not share a clock after all) each keeps its own fit, and false is
  /// returned. Needs two tags in each window; before, nothing changes.
  static bool refit_shared(ChipClock& first, ChipClock& second) noexcept;

  [[nodiscard]] bool established() const noexcept;
  /// The fitted time of sample `index` (the nominal period from the first
  /// tag before the clock is established; 0 with no tag at all).
  [[nodiscard]] double time_ns(std::int64_t index) const noexcept;
  [[nodiscard]] double period_ns() const noexcept;
  /// The fit's bound on a sample's time at the newest tag (ns).
  [[nodiscard]] double bound_ns() const noexcept { return fit_.offset_bound; }
  [[nodiscard]] double half_width_ns() const noexcept { return fit_.half_width; }
  [[nodiscard]] std::size_t tags() const noexcept { return count_; }
  [[nodiscard]] std::uint64_t unmatched_tags() const noexcept { return unmatched_; }
  /// Tags that no line through the window could meet: the window was then
  /// emptied down to the newest tag.
  [[nodiscard]] std::uint64_t contradictions() const noexcept { return contradictions_; }

 private:
  static constexpr std::size_t kMaxTags = 512;
  static constexpr std::size_t kStrobes = 16;
  struct Tag {
    std::int64_t index = 0;
    double low_ns = 0.0;
    double high_ns = 0.0;
  };
  void refit() noexcept;
  /// The window's tags, indexed and timed from the newest.
  std::size_t window(std::array<IntervalTag, kMaxTags>& out) const noexcept;

  Config config_;
  std::array<Tag, kMaxTags> tags_{};  ///< a ring of the newest count_
  std::size_t next_ = 0;
  std::size_t count_ = 0;
  std::array<std::array<double, 2>, kStrobes> strobes_{};  ///< a ring of edges [low, high]
  std::size_t strobe_next_ = 0;
  std::size_t strobe_count_ = 0;
  std::int64_t ref_index_ = 0;  ///< the newest tag's index: the fit's index 0
  double ref_ns_ = 0.0;         ///< the newest tag's strobe: the fit's time 0
  IntervalLine fit_;
  std::uint64_t unmatched_ = 0;
  std::uint64_t contradictions_ = 0;
};

}  // namespace omega
