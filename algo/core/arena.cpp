#include "algo/core/arena.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace roomsense::algo {

namespace {
constexpr std::size_t kPage = 4096;
std::size_t whole_pages(std::size_t bytes) { return (bytes + kPage - 1) & ~(kPage - 1); }
// A cv::Mat header's row step: rows 64-byte aligned (padded), or one after the other.
std::size_t row_step(cv::Size size, int type, bool padded) {
    const std::size_t row_bytes = static_cast<std::size_t>(size.width) * CV_ELEM_SIZE(type);
    return padded ? (row_bytes + 63) & ~std::size_t{63} : row_bytes;
}
}  // namespace

Arena::Arena(std::size_t capacity_bytes, std::string budget_key)
    : capacity_(capacity_bytes), budget_key_(std::move(budget_key)) {
    if (capacity_ == 0) {
        throw ArenaExhausted("memory budget is 0 bytes (config key " + budget_key_ + ")");
    }
    // Address space only: a page costs memory when it is first written (the stages' claims), and the
    // rest goes back at trim().
    mapped_ = whole_pages(capacity_);
    void* p = mmap(nullptr, mapped_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
    if (p == MAP_FAILED) {
        throw ArenaExhausted("cannot reserve " + std::to_string(capacity_) + " bytes for the arena (config key " +
                             budget_key_ + ")");
    }
    storage_ = static_cast<std::byte*>(p);
}

Arena::~Arena() {
    if (storage_ != nullptr) munmap(storage_, mapped_);
    if (scratch_ != nullptr) munmap(scratch_, scratch_mapped_);
}

void Arena::trim() {
    const std::size_t keep = std::max(whole_pages(used_), kPage);
    if (keep < mapped_ && munmap(storage_ + keep, mapped_ - keep) == 0) mapped_ = keep;
    if (scratch_ != nullptr) {
        const std::size_t scratch_keep = whole_pages(scratch_used_);
        if (scratch_keep == 0) {
            munmap(scratch_, scratch_mapped_);
            scratch_ = nullptr, scratch_mapped_ = 0;
        } else if (scratch_keep < scratch_mapped_ &&
                   munmap(scratch_ + scratch_keep, scratch_mapped_ - scratch_keep) == 0) {
            scratch_mapped_ = scratch_keep;
        }
    }
    capacity_ = std::min(capacity_, mapped_ + scratch_mapped_);
    trimmed_ = true;
}

void Arena::touch_used() {
    volatile std::byte* bytes = storage_;
    for (std::size_t i = 0; i < used_; i += kPage) bytes[i] = bytes[i];
    volatile std::byte* scratch = scratch_;
    for (std::size_t i = 0; i < scratch_used_; i += kPage) scratch[i] = scratch[i];
}

void Arena::begin_scratch() {
    if (scratch_ == nullptr && !trimmed_) {
        // Address space only, like the stages' own region; trim() keeps the largest stage's scratch.
        scratch_mapped_ = whole_pages(capacity_);
        void* p = mmap(nullptr, scratch_mapped_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE,
                       -1, 0);
        if (p == MAP_FAILED) {
            scratch_mapped_ = 0;
            throw ArenaExhausted("cannot reserve " + std::to_string(capacity_) +
                                 " bytes for the stages' scratch (config key " + budget_key_ + ")");
        }
        scratch_ = static_cast<std::byte*>(p);
    }
    in_scratch_ = scratch_ != nullptr;
    scratch_stage_ = 0;
}

void Arena::end_scratch() {
    in_scratch_ = false;
    scratch_stage_ = 0;
}

void Arena::fill_scratch(std::uint8_t byte) {
    if (scratch_ != nullptr) std::memset(scratch_, byte, scratch_used_);
}

void* Arena::allocate(std::size_t bytes, std::size_t alignment, const char* what) {
    return take(storage_, used_, bytes, alignment, what, false);
}

void* Arena::allocate_scratch(std::size_t bytes, std::size_t alignment, const char* what) {
    if (!in_scratch_) return take(storage_, used_, bytes, alignment, what, false);
    void* p = take(scratch_, scratch_stage_, bytes, alignment, what, true);
    scratch_used_ = std::max(scratch_used_, scratch_stage_);
    return p;
}

void* Arena::take(std::byte* base, std::size_t& used, std::size_t bytes, std::size_t alignment, const char* what,
                  bool scratch) {
    // The budget holds the stages' own claims and the shared scratch together; after trim() each region
    // holds only what it kept.
    const std::size_t other = scratch ? used_ : std::max(scratch_used_, scratch_stage_);
    const std::size_t limit = trimmed_ ? (scratch ? scratch_mapped_ : mapped_) : capacity_ - std::min(capacity_, other);
    const std::size_t aligned_offset = (used + alignment - 1) & ~(alignment - 1);
    if (aligned_offset + bytes > limit) {
        char msg[320];
        std::snprintf(msg, sizeof msg,
                      "memory budget too small: %s needs %zu bytes, %zu of %zu already used "
                      "(raise config key %s to at least %zu MiB)",
                      what, bytes, used_ + std::max(scratch_used_, scratch_stage_), capacity_, budget_key_.c_str(),
                      (aligned_offset + bytes + other + (1u << 20) - 1) >> 20);
        throw ArenaExhausted(msg);
    }
    count_claim(what, aligned_offset + bytes - used, scratch);  // with the alignment's padding
    used = aligned_offset + bytes;
    return base + aligned_offset;
}

void Arena::count_claim(const char* what, std::size_t bytes, bool scratch) {
    int i = 0;
    while (i < claim_names_ && (claims_[i].scratch != scratch || std::strcmp(claims_[i].what, what) != 0)) ++i;
    if (i == claim_names_) {
        if (claim_names_ == kMaxClaimNames) i = kMaxClaimNames - 1, claims_[i].what = "other";
        else
            claims_[claim_names_++].what = what, claims_[i].scratch = scratch;
    }
    claims_[i].bytes += bytes;
    ++claims_[i].count;
}

cv::Mat Arena::mat(cv::Size size, int type, const char* what) {
    const std::size_t step = row_step(size, type, true);
    return cv::Mat(size, type, allocate(step * static_cast<std::size_t>(size.height), 64, what), step);
}

cv::Mat Arena::packed_mat(cv::Size size, int type, const char* what) {
    const std::size_t step = row_step(size, type, false);
    return cv::Mat(size, type, allocate(step * static_cast<std::size_t>(size.height), 64, what), step);
}

cv::Mat Arena::scratch_mat(cv::Size size, int type, const char* what) {
    const std::size_t step = row_step(size, type, true);
    return cv::Mat(size, type, allocate_scratch(step * static_cast<std::size_t>(size.height), 64, what), step);
}

}  // namespace roomsense::algo
