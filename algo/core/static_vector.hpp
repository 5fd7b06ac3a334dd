// StaticVector: a vector with a capacity fixed at compile time, for per-frame lists (walls, doors, ...).
// Pushing past the capacity is refused and counted, never an overflow (docs/design.md, "Memory").
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace roomsense::algo {

template <typename T, std::size_t N>
class StaticVector {
public:
    static constexpr std::size_t capacity() { return N; }

    // Returns false (and counts the refusal) when full.
    bool push_back(const T& value) {
        if (size_ == N) {
            ++overflow_count_;
            return false;
        }
        items_[size_++] = value;
        return true;
    }
    void clear() { size_ = 0; }
    std::size_t size() const { return size_; }
    bool empty() const { return size_ == 0; }
    bool full() const { return size_ == N; }
    // Pushes refused since construction (or the last reset_overflow_count()).
    std::uint64_t overflow_count() const { return overflow_count_; }
    void reset_overflow_count() { overflow_count_ = 0; }

    T& operator[](std::size_t i) { return items_[i]; }
    const T& operator[](std::size_t i) const { return items_[i]; }
    T* begin() { return items_.data(); }
    T* end() { return items_.data() + size_; }
    const T* begin() const { return items_.data(); }
    const T* end() const { return items_.data() + size_; }

private:
    std::array<T, N> items_{};
    std::size_t size_ = 0;
    std::uint64_t overflow_count_ = 0;
};

}  // namespace roomsense::algo
