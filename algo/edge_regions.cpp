#include "algo/edge_regions.hpp"

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <stdexcept>

namespace roomsense::algo {
namespace {

std::int32_t find_root(std::int32_t* parent, std::int32_t p) {
    while (parent[p] != p) {
        parent[p] = parent[parent[p]];
        p = parent[p];
    }
    return p;
}

void unite(std::int32_t* parent, std::int32_t a, std::int32_t b) {
    a = find_root(parent, a);
    b = find_root(parent, b);
    if (a < b) parent[b] = a;
    else if (b < a) parent[a] = b;
}

}  // namespace

EdgeRegions::EdgeRegions(const EdgeRegionsConfig& cfg, cv::Size size, Arena& arena) : cfg_(cfg), size_(size) {
    if (!(cfg.depth_jump_px > 0)) throw std::invalid_argument("regions.depth_jump_px must be > 0");
    if (cfg.gradient_threshold < 1) throw std::invalid_argument("regions.gradient_threshold must be >= 1");
    const auto n = static_cast<std::size_t>(size.area());
    border_ = arena.array<std::uint8_t>(n, "edge regions");
    parent_ = arena.array<std::int32_t>(n, "edge regions");
}

EdgeRegionsStats EdgeRegions::run(const cv::Mat& gray, const cv::Mat& disparity, cv::Mat& regions) {
    if (gray.size() != size_ || gray.type() != CV_8UC1 || disparity.size() != size_ || disparity.type() != CV_16SC1 ||
        regions.size() != size_ || regions.type() != CV_16UC1)
        throw std::invalid_argument("edge regions: expected CV_8UC1 grey, CV_16SC1 disparity, CV_16UC1 regions of the configured size");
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
        for (int x = 0; x < W; ++x) {
            const int xl = std::max(x - 1, 0), xr = std::min(x + 1, W - 1);
            const int gx = (g_up[xr] + 2 * g[xr] + g_down[xr]) - (g_up[xl] + 2 * g[xl] + g_down[xl]);
            const int gy = (g_down[xl] + 2 * g_down[x] + g_down[xr]) - (g_up[xl] + 2 * g_up[x] + g_up[xr]);
            b[x] = std::abs(gx) + std::abs(gy) >= cfg_.gradient_threshold ? 1 : 0;
        }
        for (int x = 0; x < W; ++x) {
            if (d[x] <= 0) continue;
            if (x + 1 < W && d[x + 1] > 0 && std::abs(d[x + 1] - d[x]) > jump16) b[x] = b[x + 1] = 1;
            if (d_down && d_down[x] > 0 && std::abs(d_down[x] - d[x]) > jump16) b[x] = b[x + W] = 1;
        }
    }
    // Components of the pixels on no border.
    for (int y = 0, p = 0; y < H; ++y)
        for (int x = 0; x < W; ++x, ++p) {
            parent_[p] = p;
            if (border_[p]) continue;
            if (x > 0 && !border_[p - 1]) unite(parent_, p, p - 1);
            if (y > 0 && !border_[p - W]) unite(parent_, p, p - W);
        }
    // Labels in raster order of the components' first pixels (deterministic); the root's label is
    // kept in the root's parent slot as -(label).
    int next = 0;
    for (int y = 0, p = 0; y < H; ++y) {
        auto* out = regions.ptr<std::uint16_t>(y);
        for (int x = 0; x < W; ++x, ++p) {
            out[x] = 0;
            if (border_[p]) {
                ++stats.border_pixels;
                continue;
            }
            std::int32_t r = p;
            while (parent_[r] >= 0 && parent_[r] != r) r = parent_[r];
            if (parent_[r] == r) {  // a root seen first: give it the next label
                if (next < std::numeric_limits<std::uint16_t>::max()) {
                    ++next;
                    parent_[r] = -next;
                } else {
                    parent_[r] = -65536;  // out of labels: the component stays 0
                }
            }
            const int label = -parent_[r];
            out[x] = label <= 65535 ? static_cast<std::uint16_t>(label) : 0;
            if (r != p) parent_[p] = r;  // shortcut for the pixels after
        }
    }
    stats.regions = next;
    // Border pixels join the 4-neighbour of most similar intensity that has a region: a forward pass
    // (labels travel along a thick border) and a backward one for what the first could not reach.
    for (int pass = 0; pass < 2; ++pass) {
        for (int i = 0; i < W * H; ++i) {
            const int p = pass == 0 ? i : W * H - 1 - i;
            if (!border_[p]) continue;
            const int y = p / W, x = p % W;
            auto* out = regions.ptr<std::uint16_t>(y);
            if (out[x] != 0 && pass == 0) continue;
            const int v = gray.at<std::uint8_t>(y, x);
            int best = std::numeric_limits<int>::max();
            std::uint16_t label = out[x];
            const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
            for (int k = 0; k < 4; ++k) {
                if (nx[k] < 0 || ny[k] < 0 || nx[k] >= W || ny[k] >= H) continue;
                const std::uint16_t l = regions.at<std::uint16_t>(ny[k], nx[k]);
                if (l == 0) continue;
                const int diff = std::abs(gray.at<std::uint8_t>(ny[k], nx[k]) - v);
                if (diff < best) best = diff, label = l;
            }
            out[x] = label;
        }
    }
    for (int y = 0; y < H; ++y) {
        const auto* out = regions.ptr<std::uint16_t>(y);
        for (int x = 0; x < W; ++x) stats.unlabelled += out[x] == 0;
    }
    return stats;
}

}  // namespace roomsense::algo
