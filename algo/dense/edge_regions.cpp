#include "algo/dense/edge_regions.hpp"

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <stdexcept>

namespace roomsense::algo {

EdgeRegions::EdgeRegions(const EdgeRegionsConfig& cfg, cv::Size size, Arena& arena)
    : cfg_(cfg), size_(size), labeller_(size, 65535, 1, arena) {
    check_keys(cfg, "regions");
    const auto n = static_cast<std::size_t>(size.area());
    border_ = arena.scratch_array<std::uint8_t>(n, "edge regions");
}

EdgeRegionsStats EdgeRegions::run(const cv::Mat& gray, const cv::Mat& disparity, cv::Mat& regions,
                                  const cv::Mat* segment_regions) {
    if (gray.size() != size_ || gray.type() != CV_8UC1 || disparity.size() != size_ || disparity.type() != CV_16SC1 ||
        regions.size() != size_ || regions.type() != CV_16UC1 ||
        (segment_regions != nullptr && (segment_regions->size() != size_ || segment_regions->type() != CV_16UC1)))
        throw std::invalid_argument(
            "edge regions: expected CV_8UC1 grey, CV_16SC1 disparity, CV_16UC1 regions of the configured size");
    const int W = size_.width, H = size_.height;
    const int jump16 = static_cast<int>(cfg_.depth_jump_px * 16.0);
    EdgeRegionsStats stats;
    // (a) depth steps between valid 4-neighbours (both sides are borders); (b) strong Sobel gradients.
    for (int y = 0; y < H; ++y) {
        const auto* d = disparity.ptr<std::int16_t>(y);
        const auto* d_down = y + 1 < H ? disparity.ptr<std::int16_t>(y + 1) : nullptr;
        const auto* g_up = gray.ptr<std::uint8_t>(std::max(y - 1, 0));
        const auto* g = gray.ptr<std::uint8_t>(y);
        const auto* g_down = gray.ptr<std::uint8_t>(std::min(y + 1, H - 1));
        std::uint8_t* b = border_ + y * W;
        if (segment_regions == nullptr) {
            for (int x = 0; x < W; ++x) {
                const int xl = std::max(x - 1, 0), xr = std::min(x + 1, W - 1);
                const int gx = (g_up[xr] + 2 * g[xr] + g_down[xr]) - (g_up[xl] + 2 * g[xl] + g_down[xl]);
                const int gy = (g_down[xl] + 2 * g_down[x] + g_down[xr]) - (g_up[xl] + 2 * g_up[x] + g_up[xr]);
                b[x] = std::abs(gx) + std::abs(gy) >= cfg_.gradient_threshold ? 1 : 0;
            }
        } else {
            // The segmentation's region borders instead: a pixel whose right or lower neighbour has
            // another label (its regions are closed, so are these borders).
            const auto* s = segment_regions->ptr<std::uint16_t>(y);
            const auto* s_down = segment_regions->ptr<std::uint16_t>(std::min(y + 1, H - 1));
            for (int x = 0; x < W; ++x) b[x] = (x + 1 < W && s[x + 1] != s[x]) || s_down[x] != s[x] ? 1 : 0;
        }
        for (int x = 0; x < W; ++x) {
            if (d[x] <= 0) continue;
            if (x + 1 < W && d[x + 1] > 0 && std::abs(d[x + 1] - d[x]) > jump16) b[x] = b[x + 1] = 1;
            if (d_down && d_down[x] > 0 && std::abs(d_down[x] - d[x]) > jump16) b[x] = b[x + W] = 1;
        }
    }
    const RegionLabelStats labelled = labeller_.run(border_, gray, regions);
    stats.regions = labelled.regions;
    stats.border_pixels = labelled.border_pixels;
    stats.unlabelled = labelled.unlabelled;
    return stats;
}

}  // namespace roomsense::algo
