#include "algo/dense/region_labels.hpp"

#include "algo/core/union_find.hpp"

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <stdexcept>

namespace roomsense::algo {
namespace {

}  // namespace

RegionLabeller::RegionLabeller(cv::Size size, int max_regions, int min_region_px, Arena& arena)
    : size_(size), max_regions_(max_regions), min_region_px_(min_region_px), filler_(size) {
    if (max_regions < 1 || max_regions > 65535) throw std::invalid_argument("max_regions must be 1..65535");
    if (min_region_px < 1) throw std::invalid_argument("min_region_px must be >= 1");
    // At most every other pixel of a row starts a run.
    const auto runs = static_cast<std::size_t>(size.height) * static_cast<std::size_t>((size.width + 1) / 2);
    parent_ = arena.scratch_array<std::int32_t>(runs, "region labels");
    area_ = arena.scratch_array<std::int32_t>(runs, "region labels");
    run_x0_ = arena.scratch_array<std::int32_t>(runs, "region labels");
    run_x1_ = arena.scratch_array<std::int32_t>(runs, "region labels");
    row_runs_ = arena.scratch_array<std::int32_t>(static_cast<std::size_t>(size.height) + 1, "region labels");
    order_ = arena.scratch_array<std::int32_t>(static_cast<std::size_t>(size.area()) + 1, "region labels");
}

RegionLabelStats RegionLabeller::run(const std::uint8_t* border, const cv::Mat& gray, cv::Mat& regions) {
    if (gray.size() != size_ || gray.type() != CV_8UC1 || regions.size() != size_ || regions.type() != CV_16UC1)
        throw std::invalid_argument("region labels: expected CV_8UC1 grey and CV_16UC1 regions of the configured size");
    const int W = size_.width, H = size_.height, N = W * H;
    RegionLabelStats stats;
    // The rows' runs of pixels on no border, in raster order; a run joins the runs of the row above that
    // it overlaps (4-connectivity). The smallest index is a component's root: its first run in raster order.
    int runs = 0;
    for (int y = 0; y < H; ++y) {
        row_runs_[y] = runs;
        const std::uint8_t* b = border + y * W;
        for (int x = 0; x < W;) {
            if (b[x]) {
                ++stats.border_pixels, ++x;
                continue;
            }
            const int x0 = x;
            while (x < W && !b[x]) ++x;
            run_x0_[runs] = x0, run_x1_[runs] = x, parent_[runs] = runs, area_[runs] = 0;
            ++runs;
        }
        if (y == 0) continue;
        int above = row_runs_[y - 1];
        const int above_end = row_runs_[y];
        for (int k = row_runs_[y]; k < runs; ++k) {
            while (above < above_end && run_x1_[above] <= run_x0_[k]) ++above;
            for (int j = above; j < above_end && run_x0_[j] < run_x1_[k]; ++j) unite(parent_, k, j);
        }
    }
    row_runs_[H] = runs;
    // Component sizes at their roots (parent_[k] <= k: one pass in index order flattens).
    int components = 0, largest = 0;
    for (int k = 0; k < runs; ++k) {
        parent_[k] = parent_[parent_[k]];
        if (parent_[k] == k) ++components;
        area_[parent_[k]] += run_x1_[k] - run_x0_[k];
    }
    for (int k = 0; k < runs; ++k)
        if (parent_[k] == k) largest = std::max(largest, area_[k]);
    // Which components are regions: at least min_region_px, and the max_regions largest. The size at
    // which the cut falls comes from a histogram of the sizes (order_ as its bins, capped).
    int cut_size = min_region_px_;
    if (components > max_regions_) {
        const int bins = std::min(largest + 1, N);
        std::fill(order_, order_ + bins, 0);
        for (int k = 0; k < runs; ++k)
            if (parent_[k] == k) ++order_[std::min(area_[k], bins - 1)];
        int kept = 0, s = bins - 1;
        for (; s >= cut_size; --s) {
            if (kept + order_[s] > max_regions_) break;
            kept += order_[s];
        }
        cut_size = std::max(cut_size, s + 1);
    }
    // Labels in raster order of the regions' first runs; a root's label is kept as -(label).
    int next = 0;
    for (int y = 0; y < H; ++y) {
        auto* out = regions.ptr<std::uint16_t>(y);
        std::fill(out, out + W, std::uint16_t{0});
        for (int k = row_runs_[y]; k < row_runs_[y + 1]; ++k) {
            const std::int32_t r = parent_[k];  // the root (flattened above), or k itself
            if (r == k) {
                if (area_[k] >= cut_size && next < max_regions_) parent_[k] = -(++next);
                else
                    parent_[k] = -(65536);  // not a region
            }
            const int label = -parent_[r];
            const auto value = label <= 65535 ? static_cast<std::uint16_t>(label) : std::uint16_t{0};
            std::fill(out + run_x0_[k], out + run_x1_[k], value);
        }
    }
    stats.regions = next;
    stats.unlabelled = filler_.run(gray, regions);
    return stats;
}

int RegionFiller::run(const cv::Mat& gray, cv::Mat& regions) const {
    // Pixels in no region join the 4-neighbour region of most similar grey level: a forward sweep
    // (labels travel along a border band from its top-left side) and a backward one for what the
    // first could not reach.
    if (gray.size() != size_ || regions.size() != size_)
        throw std::invalid_argument("region fill: images of another size than configured");
    const int W = size_.width, H = size_.height;
    auto visit = [&](int x, int y) {
        std::uint16_t* out = regions.ptr<std::uint16_t>(y);
        const std::uint8_t* g = gray.ptr<std::uint8_t>(y);
        const int v = g[x];
        int best = std::numeric_limits<int>::max();
        std::uint16_t label = 0;
        auto consider = [&](std::uint16_t l, int grey) {
            const int diff = std::abs(grey - v);
            if (l != 0 && diff < best) best = diff, label = l;
        };
        if (x > 0) consider(out[x - 1], g[x - 1]);
        if (x + 1 < W) consider(out[x + 1], g[x + 1]);
        if (y > 0) consider(regions.ptr<std::uint16_t>(y - 1)[x], gray.ptr<std::uint8_t>(y - 1)[x]);
        if (y + 1 < H) consider(regions.ptr<std::uint16_t>(y + 1)[x], gray.ptr<std::uint8_t>(y + 1)[x]);
        out[x] = label;
    };
    int unlabelled = 0;
    for (int y = 0; y < H; ++y) {
        const std::uint16_t* out = regions.ptr<std::uint16_t>(y);
        for (int x = 0; x < W; ++x)
            if (out[x] == 0) visit(x, y);
    }
    for (int y = H - 1; y >= 0; --y) {
        const std::uint16_t* out = regions.ptr<std::uint16_t>(y);
        for (int x = W - 1; x >= 0; --x)
            if (out[x] == 0) visit(x, y);
        for (int x = 0; x < W; ++x) unlabelled += out[x] == 0;
    }
    return unlabelled;
}

}  // namespace roomsense::algo
