// Counts the global operator new calls of the test binary, so a test can show
// that a code path allocates nothing.
#pragma once

#include <cstdint>

namespace omega::test {

std::uint64_t allocation_count() noexcept;

}  // namespace omega::test
