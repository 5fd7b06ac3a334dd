// Arena: the fixed block of memory the pipeline's stages take their buffers from at construction.
// Once the stages are built nothing is taken or returned; exhausting it is a start-up error. The
// capacity is a ceiling: reserved as address space, and trim() gives back what the stages did not take.
// A stage's scratch (what only one run() uses: nothing in it is read after run() returns, by a later
// stage or on the next frame) can be shared: the stages built between begin_scratch() and end_scratch()
// each take theirs from the start of one scratch region, which is as large as the largest stage's.
#pragma once

#include <opencv2/core.hpp>

#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>

namespace roomsense::algo {

// Thrown at start-up only, when a stage asks for more than the configured budget holds.
class ArenaExhausted : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

class Arena {
public:
    // capacity_bytes is the whole budget; budget_key names the config key that sets it, for messages.
    Arena(std::size_t capacity_bytes, std::string budget_key);

    ~Arena();
    Arena(const Arena&) = delete;
    Arena& operator=(const Arena&) = delete;

    // Returns `bytes` bytes aligned to `alignment` (a power of two); throws ArenaExhausted.
    void* allocate(std::size_t bytes, std::size_t alignment, const char* what);

    // A cv::Mat header over arena memory: OpenCV's create() on it is a no-op for the same size and type,
    // so functions that write into it take no heap memory. Rows are 64-byte aligned.
    cv::Mat mat(cv::Size size, int type, const char* what);
    // The same without row padding (isContinuous()): for code that walks an image by flat index.
    cv::Mat packed_mat(cv::Size size, int type, const char* what);

    template <typename T>
    T* array(std::size_t count, const char* what) {
        return static_cast<T*>(allocate(sizeof(T) * count, alignment_of<T>(), what));
    }

    // Scratch claims: the same as above, but from the shared scratch region while a stage is built
    // between begin_scratch() and end_scratch(); outside them (a stage built alone) an ordinary claim.
    void* allocate_scratch(std::size_t bytes, std::size_t alignment, const char* what);
    cv::Mat scratch_mat(cv::Size size, int type, const char* what);
    template <typename T>
    T* scratch_array(std::size_t count, const char* what) {
        return static_cast<T*>(allocate_scratch(sizeof(T) * count, alignment_of<T>(), what));
    }
    // One stage's scratch begins (its claims start at the region's start again) and ends.
    void begin_scratch();
    void end_scratch();
    // Overwrites the whole scratch region with `byte`: a check that no stage reads scratch it did not
    // write in the same run (memory.scratch_fill).
    void fill_scratch(std::uint8_t byte);

    // Returns the pages past what the stages took to the system (the capacity becomes the used size,
    // rounded up to a page): call once, after the stages are built. Nothing may be taken after it.
    void trim();

    // Writes every page of what the stages took (keeping its contents), so that the first frame does not
    // pay the page faults of first use. Call once, after the stages are built.
    void touch_used();

    // Used: the stages' own claims plus the shared scratch region (the largest stage's scratch).
    std::size_t used_bytes() const { return used_ + scratch_used_; }
    std::size_t capacity_bytes() const { return capacity_; }
    std::size_t scratch_bytes() const { return scratch_used_; }

    // What the stages took, summed by the name they gave (the `what` of each claim), in the order the
    // names first came; names past kMaxClaimNames are summed under "other".
    struct Claim {
        const char* what = "";
        std::size_t bytes = 0;
        int count = 0;
        bool scratch = false;  // in the shared scratch region (its bytes are this name's, not the region's)
    };
    static constexpr int kMaxClaimNames = 160;
    const Claim* claims() const { return claims_; }
    int claim_names() const { return claim_names_; }

private:
    template <typename T>
    static constexpr std::size_t alignment_of() {
        return alignof(T) < 16 ? 16 : alignof(T);
    }
    void* take(std::byte* base, std::size_t& used, std::size_t bytes, std::size_t alignment, const char* what,
               bool scratch);
    void count_claim(const char* what, std::size_t bytes, bool scratch);

    std::byte* storage_ = nullptr;  // mmap()ed: reserved address space, backed only where touched
    std::size_t mapped_ = 0;
    std::size_t capacity_ = 0;
    std::size_t used_ = 0;
    std::byte* scratch_ = nullptr;  // the shared scratch region: a second reservation of the capacity
    std::size_t scratch_mapped_ = 0;
    std::size_t scratch_used_ = 0;   // the largest stage's scratch so far
    std::size_t scratch_stage_ = 0;  // the scratch of the stage being built
    bool in_scratch_ = false;
    bool trimmed_ = false;
    std::string budget_key_;
    Claim claims_[kMaxClaimNames];
    int claim_names_ = 0;
};

}  // namespace roomsense::algo
