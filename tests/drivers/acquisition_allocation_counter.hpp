// Heap allocations made by the acquisition test binary so far, to show that
// the per-pair path makes none.
#pragma once

#include <cstdint>

namespace omega::test {

std::uint64_t heap_allocations() noexcept;

}  // namespace omega::test
