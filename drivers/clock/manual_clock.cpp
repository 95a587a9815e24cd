#include "clock/clock.hpp"

namespace omega {

void ManualClock::sleep_until(MonoNs deadline) noexcept {
  if (deadline > now_) now_ = deadline;
}

}  // namespace omega
