// Fixed capacities of everything the pipeline keeps per frame, in one place (docs/design.md, "Memory").
// Later stages add theirs here; the static_asserts keep them within what the wire format can carry.
#pragma once

#include <cstddef>

namespace roomsense::algo {

// Lines of the stage table (stages and the loop's own phases) timed per frame; bounds the telemetry
// registry and the pipeline's stage array.
inline constexpr std::size_t kMaxStages = 24;

// Largest image the pipeline accepts (pixels per side); bounds row-pointer tables and index types.
inline constexpr int kMaxImageSide = 4096;

static_assert(kMaxStages >= 16, "the interface names 15 stages plus total");
static_assert(static_cast<long long>(kMaxImageSide) * kMaxImageSide < (1LL << 31), "pixel indices must fit in int");

}  // namespace roomsense::algo
