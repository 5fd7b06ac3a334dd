// Heap counting is off in this build (sanitizers replace malloc themselves).
#include "app/heap_counter.hpp"

namespace roomsense::app {
bool heap_counting_enabled() { return false; }
std::uint64_t heap_allocation_count() { return 0; }
HeapCountPause::HeapCountPause() = default;
HeapCountPause::~HeapCountPause() = default;
}  // namespace roomsense::app
