// Fixed capacities of everything the pipeline keeps per frame, in one place (docs/design.md, "Memory").
// Later stages add theirs here; the static_asserts keep them within what the wire format can carry.
#pragma once

#include <cstddef>

namespace roomsense::algo {

// Pipeline stages timed per frame; bounds the telemetry counter registry.
inline constexpr std::size_t kMaxStages = 16;

// Largest image the pipeline accepts (pixels per side); bounds row-pointer tables and index types.
inline constexpr int kMaxImageSide = 4096;

static_assert(kMaxStages >= 16, "the contract names 15 stages plus total");
static_assert(static_cast<long long>(kMaxImageSide) * kMaxImageSide < (1LL << 31),
              "pixel indices must fit in int");

}  // namespace roomsense::algo
