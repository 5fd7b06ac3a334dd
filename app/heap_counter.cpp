// Replaces glibc's malloc family with counting wrappers around glibc's own allocator, as the glibc
// manual allows ("Replacing malloc"): every allocation still comes from glibc, so memory from either
// side may be freed by the other. Only compiled when ROOMSENSE_COUNT_HEAP is on.
#include "app/heap_counter.hpp"

#include <atomic>
#include <cerrno>
#include <cstddef>

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* ptr, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void* __libc_valloc(std::size_t size);
void* __libc_pvalloc(std::size_t size);
void __libc_free(void* ptr);
}

namespace {
std::atomic<std::uint64_t> g_allocations{0};
std::atomic<int> g_paused{0};
inline void count() {
    if (g_paused.load(std::memory_order_relaxed) == 0) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {

void* malloc(std::size_t size) {
    count();
    return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
    count();
    return __libc_calloc(n, size);
}
void* realloc(void* ptr, std::size_t size) {
    count();
    return __libc_realloc(ptr, size);
}
void free(void* ptr) { __libc_free(ptr); }
void* memalign(std::size_t alignment, std::size_t size) {
    count();
    return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
    count();
    return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
    if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
    count();
    void* p = __libc_memalign(alignment, size);
    if (p == nullptr && size != 0) return ENOMEM;
    *out = p;
    return 0;
}
void* valloc(std::size_t size) {
    count();
    return __libc_valloc(size);
}
void* pvalloc(std::size_t size) {
    count();
    return __libc_pvalloc(size);
}

}  // extern "C"

namespace roomsense::app {
bool heap_counting_enabled() { return true; }
std::uint64_t heap_allocation_count() { return g_allocations.load(std::memory_order_relaxed); }
HeapCountPause::HeapCountPause() { g_paused.fetch_add(1, std::memory_order_relaxed); }
HeapCountPause::~HeapCountPause() { g_paused.fetch_sub(1, std::memory_order_relaxed); }
}  // namespace roomsense::app
