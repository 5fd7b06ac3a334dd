#include "algo/segmenter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace roomsense::algo {
namespace {

cv::Size cells_of(cv::Size size) {
    return cv::Size((size.width + Segmenter::kCell - 1) / Segmenter::kCell, (size.height + Segmenter::kCell - 1) / Segmenter::kCell);
}

int min_cells(const SegmenterConfig& cfg, cv::Size size) {
    return std::max(1, static_cast<int>(std::lround(cfg.min_region_fraction * size.area() / (Segmenter::kCell * Segmenter::kCell))));
}

}  // namespace

Segmenter::Segmenter(const SegmenterConfig& cfg, cv::Size size, Arena& arena)
    : cfg_(cfg), size_(size), cells_(cells_of(size)), labeller_(cells_of(size), cfg.max_regions, min_cells(cfg, size), arena),
      filler_(size) {
    if (!(cfg.edge_threshold > 0)) throw std::invalid_argument("segment.edge_threshold must be > 0");
    half_ = arena.mat(cv::Size((size.width + 1) / 2, (size.height + 1) / 2), CV_32FC1, "segmentation");
    edges_ = arena.mat(size, CV_8UC1, "segmentation");
    cell_border_ = arena.packed_mat(cells_, CV_8UC1, "segmentation");
    cell_gray_ = arena.mat(cells_, CV_8UC1, "segmentation");
    cell_regions_ = arena.mat(cells_, CV_16UC1, "segmentation");
}

RegionLabelStats Segmenter::run(const cv::Mat& magnitude, const cv::Mat& gray, cv::Mat& regions) {
    if (magnitude.size() != size_ || magnitude.type() != CV_32FC1 || gray.size() != size_ || gray.type() != CV_8UC1 ||
        regions.size() != size_ || regions.type() != CV_16UC1)
        throw std::invalid_argument("segmenter: expected CV_32FC1 magnitude, CV_8UC1 grey, CV_16UC1 regions of the configured size");
    const int W = size_.width, H = size_.height;
    for (int Y = 0; Y < half_.rows; ++Y) {
        const float* a = magnitude.ptr<float>(std::min(2 * Y, H - 1));
        const float* b = magnitude.ptr<float>(std::min(2 * Y + 1, H - 1));
        float* o = half_.ptr<float>(Y);
        for (int X = 0; X < half_.cols; ++X) {
            const int x0 = std::min(2 * X, W - 1), x1 = std::min(2 * X + 1, W - 1);
            o[X] = 0.25f * (a[x0] + a[x1] + b[x0] + b[x1]);
        }
    }
    const float t0 = static_cast<float>(cfg_.edge_threshold), t1 = t0 / 2;
    std::fill(cell_border_.ptr<std::uint8_t>(0), cell_border_.ptr<std::uint8_t>(0) + cells_.area(), std::uint8_t{0});
    for (int y = 0; y < H; ++y) {
        const float* m = magnitude.ptr<float>(y);
        const float* h = half_.ptr<float>(y / 2);
        auto* e = edges_.ptr<std::uint8_t>(y);
        auto* cb = cell_border_.ptr<std::uint8_t>(y / kCell);
        for (int x = 0; x < W; ++x) {
            e[x] = (m[x] >= t0 && h[x / 2] >= t1) ? 1 : 0;
            cb[x / kCell] |= e[x];
        }
    }
    // 4x4 mean grey of the cells (for the coarse fill).
    for (int Y = 0; Y < cells_.height; ++Y) {
        auto* cg = cell_gray_.ptr<std::uint8_t>(Y);
        for (int X = 0; X < cells_.width; ++X) {
            int sum = 0, n = 0;
            for (int y = Y * kCell; y < std::min(H, (Y + 1) * kCell); ++y) {
                const auto* g = gray.ptr<std::uint8_t>(y);
                for (int x = X * kCell; x < std::min(W, (X + 1) * kCell); ++x) sum += g[x], ++n;
            }
            cg[X] = static_cast<std::uint8_t>(sum / std::max(n, 1));
        }
    }
    RegionLabelStats stats = labeller_.run(cell_border_.ptr<std::uint8_t>(0), cell_gray_, cell_regions_);
    // Back to full scale: cells that are regions give their label; border cells fill from their
    // neighbours by grey level, pixel by pixel.
    for (int y = 0; y < H; ++y) {
        const auto* cb = cell_border_.ptr<std::uint8_t>(y / kCell);
        const auto* cr = cell_regions_.ptr<std::uint16_t>(y / kCell);
        auto* out = regions.ptr<std::uint16_t>(y);
        for (int x = 0; x < W; ++x) out[x] = cb[x / kCell] ? 0 : cr[x / kCell];
    }
    // A small component the coarse labeller absorbed is labelled in cell_regions_ but its cells are
    // not border cells: they came through above. Only the border cells' pixels remain.
    stats.unlabelled = filler_.run(gray, regions);
    stats.border_pixels = 0;
    for (int y = 0; y < H; ++y) {
        const auto* e = edges_.ptr<std::uint8_t>(y);
        for (int x = 0; x < W; ++x) stats.border_pixels += e[x];
    }
    return stats;
}

}  // namespace roomsense::algo
