#include "algo/core/arena.hpp"

#include <cstdio>
#include <cstdlib>

namespace roomsense::algo {

void Arena::FreeDeleter::operator()(std::byte* p) const { std::free(p); }

Arena::Arena(std::size_t capacity_bytes, std::string budget_key)
    : capacity_(capacity_bytes), budget_key_(std::move(budget_key)) {
    if (capacity_ == 0) {
        throw ArenaExhausted("memory budget is 0 bytes (config key " + budget_key_ + ")");
    }
    void* p = nullptr;
    if (posix_memalign(&p, 64, capacity_) != 0 || p == nullptr) {
        throw ArenaExhausted("cannot reserve " + std::to_string(capacity_) + " bytes for the arena (config key " +
                             budget_key_ + ")");
    }
    storage_.reset(static_cast<std::byte*>(p));
}

void Arena::touch_used() {
    constexpr std::size_t kPage = 4096;
    volatile std::byte* bytes = storage_.get();
    for (std::size_t i = 0; i < used_; i += kPage) bytes[i] = bytes[i];
}

void* Arena::allocate(std::size_t bytes, std::size_t alignment, const char* what) {
    const std::size_t aligned_offset = (used_ + alignment - 1) & ~(alignment - 1);
    if (aligned_offset + bytes > capacity_) {
        char msg[320];
        std::snprintf(msg, sizeof msg,
                      "memory budget too small: %s needs %zu bytes, %zu of %zu already used "
                      "(raise config key %s to at least %zu MiB)",
                      what, bytes, used_, capacity_, budget_key_.c_str(),
                      (aligned_offset + bytes + (1u << 20) - 1) >> 20);
        throw ArenaExhausted(msg);
    }
    used_ = aligned_offset + bytes;
    return storage_.get() + aligned_offset;
}

cv::Mat Arena::mat(cv::Size size, int type, const char* what) {
    const std::size_t row_bytes = static_cast<std::size_t>(size.width) * CV_ELEM_SIZE(type);
    const std::size_t step = (row_bytes + 63) & ~std::size_t{63};
    void* data = allocate(step * static_cast<std::size_t>(size.height), 64, what);
    return cv::Mat(size, type, data, step);
}

cv::Mat Arena::packed_mat(cv::Size size, int type, const char* what) {
    const std::size_t row_bytes = static_cast<std::size_t>(size.width) * CV_ELEM_SIZE(type);
    void* data = allocate(row_bytes * static_cast<std::size_t>(size.height), 64, what);
    return cv::Mat(size, type, data, row_bytes);
}

}  // namespace roomsense::algo
