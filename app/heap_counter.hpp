// Heap allocation counter: how many times anything in the process asked the C heap for memory.
// Built with ROOMSENSE_COUNT_HEAP, malloc & co. are wrapped (heap_counter.cpp); without it the
// count is unavailable (sanitizer builds bring their own allocator).
#pragma once

#include <cstdint>

namespace roomsense::app {

bool heap_counting_enabled();
// Allocations (malloc, calloc, realloc, aligned forms; operator new goes through malloc) so far.
std::uint64_t heap_allocation_count();

// While one lives, allocations are not counted. Only for test doubles of the kernel: a fake V4L2
// driver's buffers and device state are kernel memory on a board, not the process's heap.
class HeapCountPause {
public:
    HeapCountPause();
    ~HeapCountPause();
    HeapCountPause(const HeapCountPause&) = delete;
    HeapCountPause& operator=(const HeapCountPause&) = delete;
};

}  // namespace roomsense::app
