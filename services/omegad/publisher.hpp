// The hand-off from the sampling thread to everyone else: the latest pair's
// estimate and a short history, lock-free. The sampling thread is the only
// writer; the server drains the history with its own cursor, and a `get`
// reads the newest entry.
#pragma once

#include "omegad/sample.hpp"
#include "omegad/seqlock.hpp"

namespace omega::service {

/// 4096 pairs: 4 s at 1 kHz, far more than the server's drain period, so the
/// server only loses history if it is stalled for seconds (counted, logged).
using Publisher = SeqlockRing<PublishedSample, 4096>;

}  // namespace omega::service
