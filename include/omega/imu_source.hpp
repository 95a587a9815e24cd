// The analogue signal one sensor sees: what a fake chip samples and quantises.
#pragma once

#include "omega/types.hpp"

namespace omega {

/// One sensor's continuous-time output in SI units and its own axes, with
/// whatever errors the source models (scale, misalignment, bias, noise,
/// temperature), before quantisation. The fake MPU-9150 calls it at each of its
/// internal sample instants and quantises with its configured ranges.
class ImuSignalSource {
 public:
  virtual ~ImuSignalSource() = default;
  /// Called with non-decreasing t. Not thread-safe.
  virtual ImuSample sample(MonoNs t) = 0;
};

}  // namespace omega
