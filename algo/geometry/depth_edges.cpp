#include "algo/geometry/depth_edges.hpp"

#include "algo/core/union_find.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>

namespace roomsense::algo {
namespace {

// Occluding bits of a grid pixel.
constexpr std::uint8_t kFront = 1, kBack = 2, kStrong = 4;

// A length in input px on the half-resolution grid (at least 1).
int on_grid(int px) { return std::max(1, (px + 1) / 2); }

struct StepThresholds {
    float min_px, ratio, hysteresis, inv_slope;
};

// The step between l and r (samples i and i + 1 of a line; a2 = i - 1 - L, a = i - 1, b = i + 2,
// b2 = i + 2 + L) beyond what the slopes on either side explain: R = (b - a) - 1.5 (gL + gR), gL, gR
// over L samples (a plane or a kink: R = 0; a step of J between l and r: R = J). A pair is an edge
// where all six samples are valid, |r - l| is the largest neighbour difference (>= before, > after),
// R has the sign of r - l and |R| >= max(min_px, ratio x the far side). Returns the bits of sample i
// (kFront or kBack, kStrong past hysteresis x the threshold), 0 for none; sample i + 1 takes the other
// side (second_of). Every value is computed and the tests are combined as integers (no branch, no
// conditional floating-point operation), so that the loops over a row vectorise.
inline std::int32_t step_bits(float a2, float a, float l, float r, float b, float b2, const StepThresholds& t) {
    const float adj = std::fabs(r - l);
    const float residual = (b - a) - 1.5f * ((a - a2) + (b2 - b)) * t.inv_slope;
    const float far = residual > 0.0f ? a : b;  // Z_far / Z_near - 1 = d_near / d_far - 1
    const float threshold = std::max(t.min_px, t.ratio * far);
    const float magnitude = std::fabs(residual);
    const float strong_threshold = t.hysteresis * threshold;
    const int rising = residual > 0.0f;  // the far side is i (sample i + 1 is in front)
    const int all = (a2 > 0.0f) & (a > 0.0f) & (l > 0.0f) & (r > 0.0f) & (b > 0.0f) & (b2 > 0.0f);
    const int peak = (adj >= std::fabs(l - a)) & (adj > std::fabs(b - r));
    const int agree = rising == static_cast<int>(r > l);
    const int edge = all & peak & agree & static_cast<int>(magnitude >= threshold);
    const int strong = magnitude >= strong_threshold;
    return (kFront + rising + kStrong * strong) & -edge;  // kFront + 1 = kBack
}

// The bits of the second sample of a pair from the first's: front and back swapped.
inline std::int32_t second_of(std::int32_t first) { return first ^ ((kFront | kBack) & -static_cast<int>(first != 0)); }

}  // namespace

DepthEdges::DepthEdges(const EdgesConfig& cfg, cv::Size size, Arena& arena) : cfg_(cfg), size_(size) {
    check_keys(cfg, "edges");
    if (size.width < 1 || size.height < 1) throw std::invalid_argument("edges: empty frame size");
    w_ = (size.width + 1) / 2;
    h_ = (size.height + 1) / 2;
    slope_ = on_grid(cfg.slope_px);
    const int scales[2] = {cfg.scale_small_px, cfg.scale_large_px};
    for (int k = 0; k < 2; ++k) {
        shift_[k] = on_grid(scales[k]);
        half_box_[k] = shift_[k] / 2;
        // The shift in input px is 2 s: a kink of slope change c (px per input px) gives S ~ 2 s c.
        crease_threshold_[k] =
            static_cast<float>(std::max(cfg.crease_min_px, cfg.crease_slope_change * 2.0 * shift_[k]));
        crease_value_[k] = 1.0f / static_cast<float>(2 * shift_[k]);
    }
    const auto w = static_cast<std::size_t>(w_), h = static_cast<std::size_t>(h_), n = w * h;
    half_ = arena.scratch_array<float>(n, "depth edges");
    steps_ = arena.scratch_array<std::uint8_t>(n, "depth edges");
    occluding_ = arena.scratch_array<std::int32_t>((w + 3) * (h + 3), "depth edges");
    for (auto& m : mean_) m = arena.scratch_array<float>(n, "depth edges");
    row_a_ = arena.scratch_array<float>(w + 1, "depth edges");
    row_b_ = arena.scratch_array<float>(w + 1, "depth edges");
    row_c_ = arena.scratch_array<float>(w + 1, "depth edges");
    row_d_ = arena.scratch_array<float>(w + 1, "depth edges");
    row_code_ = arena.scratch_array<std::int32_t>(w + 1, "depth edges");
    crease_x_ = arena.scratch_array<float>((w + 2) * (h + 2), "depth edges");
    crease_y_ = arena.scratch_array<float>((w + 2) * (h + 2), "depth edges");
    crease_strong_ = arena.scratch_array<std::uint8_t>(n, "depth edges");
    labels_ = arena.scratch_array<std::uint8_t>(n, "depth edges");
    strong_ = arena.scratch_array<std::uint8_t>(n, "depth edges");
    parent_ = arena.scratch_array<std::int32_t>(n, "depth edges");
    size_of_ = arena.scratch_array<std::int32_t>(n, "depth edges");
    strong_of_ = arena.scratch_array<std::int32_t>(n, "depth edges");
    convex_of_ = arena.scratch_array<std::int32_t>(n, "depth edges");
    concave_of_ = arena.scratch_array<std::int32_t>(n, "depth edges");
    const std::size_t runs = h * ((w + 1) / 2);
    row_runs_ = arena.scratch_array<std::int32_t>(h + 1, "depth edges");
    run_x0_ = arena.scratch_array<std::int32_t>(runs, "depth edges");
    run_x1_ = arena.scratch_array<std::int32_t>(runs, "depth edges");
    run_parent_ = arena.scratch_array<std::int32_t>(runs, "depth edges");
    run_size_ = arena.scratch_array<std::int32_t>(runs, "depth edges");
    run_id_ = arena.scratch_array<std::int32_t>(runs, "depth edges");
}

EdgeStats DepthEdges::run(const cv::Mat& disparity_px, cv::Mat& labels_out, cv::Mat& regions_out) {
    if (disparity_px.size() != size_ || disparity_px.type() != CV_32FC1 || labels_out.size() != size_ ||
        labels_out.type() != CV_8UC1 || regions_out.size() != size_ || regions_out.type() != CV_16UC1)
        throw std::invalid_argument("edges: expected CV_32FC1 disparity, CV_8UC1 labels and CV_16UC1 regions of the "
                                    "configured size");
    EdgeStats stats;
    // The creases' one-cell frame reads as no crease. The grids are scratch: find_creases() writes their
    // inside every run, the frame is cleared here.
    const std::ptrdiff_t cw = w_ + 2, ch = h_ + 2;
    for (float* grid : {crease_x_, crease_y_}) {
        std::fill(grid, grid + cw, 0.0f);
        std::fill(grid + (ch - 1) * cw, grid + ch * cw, 0.0f);
        for (std::ptrdiff_t y = 1; y + 1 < ch; ++y) grid[y * cw] = grid[y * cw + cw - 1] = 0.0f;
    }
    downsample(disparity_px);
    find_steps();
    box_means();
    find_creases();
    link(stats);
    find_regions(stats);
    write_out(disparity_px, labels_out, regions_out, stats);
    return stats;
}

// The grid pixel (x, y) is the mean of the valid ones of input pixels 2x..2x+1 x 2y..2y+1 (0: none);
// an odd last column or row counts twice.
void DepthEdges::downsample(const cv::Mat& d) {
    const int W = size_.width, H = size_.height, w = w_;
    const int pairs = W / 2;
    for (int y = 0; y < h_; ++y) {
        const float* r0 = d.ptr<float>(2 * y);
        const float* r1 = d.ptr<float>(std::min(2 * y + 1, H - 1));
        float* out = half_ + static_cast<std::ptrdiff_t>(y) * w;
        for (int x = 0; x < pairs; ++x) {
            const float a = r0[2 * x], b = r0[2 * x + 1], c = r1[2 * x], e = r1[2 * x + 1];
            const float sum = (a > 0.0f ? a : 0.0f) + (b > 0.0f ? b : 0.0f) + (c > 0.0f ? c : 0.0f) + (e > 0.0f ? e : 0.0f);
            const float n = (a > 0.0f ? 1.0f : 0.0f) + (b > 0.0f ? 1.0f : 0.0f) + (c > 0.0f ? 1.0f : 0.0f) +
                            (e > 0.0f ? 1.0f : 0.0f);
            out[x] = n > 0.0f ? sum / n : 0.0f;
        }
        if (pairs < w) {
            const float a = r0[W - 1], c = r1[W - 1];
            const float sum = (a > 0.0f ? a : 0.0f) + (c > 0.0f ? c : 0.0f);
            const float n = (a > 0.0f ? 1.0f : 0.0f) + (c > 0.0f ? 1.0f : 0.0f);
            out[pairs] = n > 0.0f ? sum / n : 0.0f;
        }
    }
}

// Occluding steps along the grid's rows (pairs (x, x + 1)) and columns (pairs (y, y + 1)); then the
// labels (front before back) and the integral image of the occluding pixels.
void DepthEdges::find_steps() {
    const int w = w_, h = h_, L = slope_;
    const StepThresholds t{static_cast<float>(cfg_.jump_min_px), static_cast<float>(cfg_.jump_depth_ratio),
                           static_cast<float>(cfg_.hysteresis_ratio), 1.0f / static_cast<float>(L)};
    std::int32_t* code = row_code_;  // code[x + 1]: the first sample's bits of the pair (x, x + 1)
    std::fill(code, code + w + 1, 0);
    const int x0 = L + 1, x1 = w - 2 - L;  // pairs whose six samples are inside
    for (int y = 0; y < h; ++y) {
        const float* d = half_ + static_cast<std::ptrdiff_t>(y) * w;
        for (int x = x0; x < x1; ++x)
            code[x + 1] = step_bits(d[x - 1 - L], d[x - 1], d[x], d[x + 1], d[x + 2], d[x + 2 + L], t);
        std::uint8_t* bits = steps_ + static_cast<std::ptrdiff_t>(y) * w;
        for (int x = 0; x < w; ++x) bits[x] = static_cast<std::uint8_t>(code[x + 1] | second_of(code[x]));
    }
    for (int y = L + 1; y < h - 2 - L; ++y) {
        const float* a2 = half_ + static_cast<std::ptrdiff_t>(y - 1 - L) * w;
        const float* a = half_ + static_cast<std::ptrdiff_t>(y - 1) * w;
        const float* l = a + w;
        const float* r = l + w;
        const float* b = r + w;
        const float* b2 = half_ + static_cast<std::ptrdiff_t>(y + 2 + L) * w;
        std::uint8_t* top = steps_ + static_cast<std::ptrdiff_t>(y) * w;
        std::uint8_t* bottom = top + w;
        for (int x = 0; x < w; ++x) code[x] = step_bits(a2[x], a[x], l[x], r[x], b[x], b2[x], t);
        for (int x = 0; x < w; ++x) {
            top[x] = static_cast<std::uint8_t>(top[x] | code[x]);
            bottom[x] = static_cast<std::uint8_t>(bottom[x] | second_of(code[x]));
        }
    }
    // Labels, and the occluding pixels' integral image I(x, y) (pixels left of x and above y) for
    // x, y = -1 .. w + 1, h + 1, clamped to the grid: I(x, y) at occluding_[(y + 1) (w + 3) + x + 1].
    const int iw = w + 3;
    std::fill(occluding_, occluding_ + 2 * iw, 0);
    for (int y = 0; y < h; ++y) {
        const std::uint8_t* bits = steps_ + static_cast<std::ptrdiff_t>(y) * w;
        std::uint8_t* lab = labels_ + static_cast<std::ptrdiff_t>(y) * w;
        std::uint8_t* strong = strong_ + static_cast<std::ptrdiff_t>(y) * w;
        for (int x = 0; x < w; ++x) {
            const std::uint8_t v = bits[x];
            lab[x] = (v & kFront) ? std::uint8_t{kEdgeOccludingFront}
                                  : ((v & kBack) ? std::uint8_t{kEdgeOccludingBack} : std::uint8_t{kEdgeNone});
            strong[x] = static_cast<std::uint8_t>((v & kStrong) != 0);
        }
        std::int32_t* row = occluding_ + static_cast<std::ptrdiff_t>(y + 2) * iw;
        const std::int32_t* above = row - iw;
        row[0] = row[1] = 0;
        std::int32_t run = 0;
        for (int x = 0; x < w; ++x) {
            run += lab[x] != kEdgeNone;
            row[x + 2] = above[x + 2] + run;
        }
        row[w + 2] = row[w + 1];
    }
    std::copy(occluding_ + static_cast<std::ptrdiff_t>(h + 1) * iw, occluding_ + static_cast<std::ptrdiff_t>(h + 2) * iw,
              occluding_ + static_cast<std::ptrdiff_t>(h + 2) * iw);
}

// The (2 b + 1)^2 box means of the valid grid pixels, per scale, where the box is inside the grid;
// -1 where under half of it is valid. Sums of a few values (no running sums), so exact to float.
void DepthEdges::box_means() {
    const int w = w_, h = h_;
    float* col_sum = row_a_;
    float* col_count = row_b_;
    float* sum = row_c_;
    float* count = row_d_;
    for (int k = 0; k < 2; ++k) {
        const int b = half_box_[k];
        const float half_area = 0.5f * static_cast<float>((2 * b + 1) * (2 * b + 1));
        for (int y = b; y < h - b; ++y) {
            std::fill(col_sum, col_sum + w, 0.0f);
            std::fill(col_count, col_count + w, 0.0f);
            for (int yy = y - b; yy <= y + b; ++yy) {
                const float* d = half_ + static_cast<std::ptrdiff_t>(yy) * w;
                for (int x = 0; x < w; ++x) {
                    col_sum[x] += d[x] > 0.0f ? d[x] : 0.0f;
                    col_count[x] += d[x] > 0.0f ? 1.0f : 0.0f;
                }
            }
            const int n = w - 2 * b;  // boxes centred on b .. w - b - 1
            if (n <= 0) continue;
            std::fill(sum, sum + n, 0.0f);
            std::fill(count, count + n, 0.0f);
            for (int j = 0; j <= 2 * b; ++j)
                for (int i = 0; i < n; ++i) sum[i] += col_sum[i + j], count[i] += col_count[i + j];
            float* mean = mean_[k] + static_cast<std::ptrdiff_t>(y) * w + b;
            for (int i = 0; i < n; ++i) {
                const float q = sum[i] / std::max(count[i], 1.0f);
                mean[i] = count[i] >= half_area ? q : -1.0f;
            }
        }
    }
}

// Creases: per grid pixel with disparity and direction, the slope change S / (2 s) (px per input px)
// of the scale whose second difference S = m(p + s) + m(p - s) - 2 m(p) passes its threshold by the
// widest margin, where the three boxes are inside, each at least half valid, and no occluding pixel
// lies under them: beside a step S is the step itself. Then non-maximum suppression
// along each pixel's stronger direction (>= before, > after) on the pixels no step claimed. The
// boxes' extent on the grid (b + s grid px) already reaches past their extent in input px.
void DepthEdges::find_creases() {
    const int w = w_, h = h_, iw = w + 3, cw = w + 2;
    const float hysteresis = static_cast<float>(cfg_.hysteresis_ratio);
    float* best_x = row_a_;
    float* margin_x = row_b_;
    float* best_y = row_c_;
    float* margin_y = row_d_;
    // The occluding pixels in [x - rx, x + rx] x [y - ry, y + ry] from rows top = y - ry, bottom = y + ry + 1.
    const auto occluded = [&](int y, int rx, int ry) {
        const std::int32_t* top = occluding_ + static_cast<std::ptrdiff_t>(y - ry + 1) * iw + 1;
        const std::int32_t* bottom = occluding_ + static_cast<std::ptrdiff_t>(y + ry + 2) * iw + 1;
        return [top, bottom, rx](int x) {
            return bottom[x + rx + 1] - bottom[x - rx] - top[x + rx + 1] + top[x - rx];
        };
    };
    for (int y = 0; y < h; ++y) {
        std::fill(best_x, best_x + w, 0.0f);
        std::fill(margin_x, margin_x + w, 0.0f);
        std::fill(best_y, best_y + w, 0.0f);
        std::fill(margin_y, margin_y + w, 0.0f);
        for (int k = 0; k < 2; ++k) {
            const int s = shift_[k], b = half_box_[k];
            const float inv_threshold = 1.0f / crease_threshold_[k], value = crease_value_[k];
            const float* m = mean_[k] + static_cast<std::ptrdiff_t>(y) * w;
            if (y >= b && y < h - b) {  // along x
                const auto occ = occluded(y, b + s, b);
                for (int x = b + s; x < w - b - s; ++x) {
                    const float a = m[x - s], c = m[x], e = m[x + s];
                    const float second = a + e - 2.0f * c;
                    const float margin = std::fabs(second) * inv_threshold, slope_change = second * value;
                    const float old_margin = margin_x[x], old_best = best_x[x];
                    const int take = static_cast<int>(occ(x) == 0) & (a >= 0.0f) & (c >= 0.0f) & (e >= 0.0f) &
                                     (margin >= 1.0f) & (margin > old_margin);
                    margin_x[x] = take ? margin : old_margin;
                    best_x[x] = take ? slope_change : old_best;
                }
            }
            if (y >= b + s && y < h - b - s) {  // along y
                const auto occ = occluded(y, b, b + s);
                const float* up = m - static_cast<std::ptrdiff_t>(s) * w;
                const float* down = m + static_cast<std::ptrdiff_t>(s) * w;
                for (int x = b; x < w - b; ++x) {
                    const float a = up[x], c = m[x], e = down[x];
                    const float second = a + e - 2.0f * c;
                    const float margin = std::fabs(second) * inv_threshold, slope_change = second * value;
                    const float old_margin = margin_y[x], old_best = best_y[x];
                    const int take = static_cast<int>(occ(x) == 0) & (a >= 0.0f) & (c >= 0.0f) & (e >= 0.0f) &
                                     (margin >= 1.0f) & (margin > old_margin);
                    margin_y[x] = take ? margin : old_margin;
                    best_y[x] = take ? slope_change : old_best;
                }
            }
        }
        const float* d = half_ + static_cast<std::ptrdiff_t>(y) * w;
        float* cx = crease_x_ + static_cast<std::ptrdiff_t>(y + 1) * cw + 1;
        float* cy = crease_y_ + static_cast<std::ptrdiff_t>(y + 1) * cw + 1;
        std::uint8_t* cs = crease_strong_ + static_cast<std::ptrdiff_t>(y) * w;
        for (int x = 0; x < w; ++x) {
            const float bx = best_x[x], by = best_y[x];
            const int centre = d[x] > 0.0f;
            cx[x] = centre ? bx : 0.0f;
            cy[x] = centre ? by : 0.0f;
            cs[x] = static_cast<std::uint8_t>(static_cast<int>(margin_x[x] >= hysteresis) |
                                              (static_cast<int>(margin_y[x] >= hysteresis) << 1));
        }
    }
    for (int y = 0; y < h; ++y) {
        const float* cx = crease_x_ + static_cast<std::ptrdiff_t>(y + 1) * cw + 1;
        const float* cy = crease_y_ + static_cast<std::ptrdiff_t>(y + 1) * cw + 1;
        const std::uint8_t* cs = crease_strong_ + static_cast<std::ptrdiff_t>(y) * w;
        std::uint8_t* lab = labels_ + static_cast<std::ptrdiff_t>(y) * w;
        std::uint8_t* strong = strong_ + static_cast<std::ptrdiff_t>(y) * w;
        for (int x = 0; x < w; ++x) {
            const float c = cx[x], left = cx[x - 1], right = cx[x + 1];
            const float u = cy[x], above = cy[x - cw], below = cy[x + cw];
            const float rx = std::fabs(c), ry = std::fabs(u);
            const int along_x = rx >= ry;
            const int peak_x = (rx >= std::fabs(left)) & (rx > std::fabs(right));
            const int peak_y = (ry >= std::fabs(above)) & (ry > std::fabs(below));
            const float v = along_x ? c : u;
            const int concave = v > 0.0f;
            const int keep = static_cast<int>(lab[x] == kEdgeNone) & ((rx > 0.0f) | (ry > 0.0f)) &
                             ((peak_x & along_x) | (peak_y & (1 - along_x)));
            const int is_strong = (cs[x] >> (1 - along_x)) & 1;
            lab[x] = static_cast<std::uint8_t>(keep ? kEdgeConvex + concave : lab[x]);  // kEdgeConvex + 1 = kEdgeConcave
            strong[x] = static_cast<std::uint8_t>(keep ? is_strong : strong[x]);
        }
    }
}

// 8-connected edge pixels of the grid are chains; chains under min_chain_px (input px: a grid pixel
// of a line stands for two) or without a strong pixel are dropped; crease pixels take their chain's
// majority crease class.
void DepthEdges::link(EdgeStats& stats) {
    const int w = w_, h = h_;
    for (int y = 0; y < h; ++y) {
        const std::uint8_t* lab = labels_ + static_cast<std::ptrdiff_t>(y) * w;
        const std::uint8_t* above = y > 0 ? lab - w : lab;
        for (int x = 0; x < w; ++x) {
            if (lab[x] == kEdgeNone) continue;
            const std::int32_t p = y * w + x;
            parent_[p] = p;
            size_of_[p] = strong_of_[p] = convex_of_[p] = concave_of_[p] = 0;
            if (x > 0 && lab[x - 1] != kEdgeNone) unite(parent_, p, p - 1);
            if (y > 0) {
                if (x > 0 && above[x - 1] != kEdgeNone) unite(parent_, p, p - w - 1);
                if (above[x] != kEdgeNone) unite(parent_, p, p - w);
                if (x + 1 < w && above[x + 1] != kEdgeNone) unite(parent_, p, p - w + 1);
            }
        }
    }
    for (int p = 0; p < w * h; ++p) {
        const std::uint8_t l = labels_[p];
        if (l == kEdgeNone) continue;
        const std::int32_t r = find_root(parent_, p);
        ++size_of_[r];
        strong_of_[r] += strong_[p];
        convex_of_[r] += l == kEdgeConvex;
        concave_of_[r] += l == kEdgeConcave;
    }
    for (int p = 0; p < w * h; ++p) {
        std::uint8_t& l = labels_[p];
        if (l == kEdgeNone) continue;
        const std::int32_t r = find_root(parent_, p);
        if (2 * size_of_[r] < cfg_.min_chain_px || strong_of_[r] == 0) {
            l = kEdgeNone;
            continue;
        }
        stats.chains += r == p;
        if (l == kEdgeConvex || l == kEdgeConcave) {
            if (convex_of_[r] > concave_of_[r]) l = kEdgeConvex;
            else if (concave_of_[r] > convex_of_[r])
                l = kEdgeConcave;
        }
    }
}

// Surface regions: the 4-connected components of the grid's non-edge pixels with disparity, found as
// runs along the rows joined with the overlapping runs of the row above; ids in raster order, id 0 for
// a region under min_region_px (input px: a grid pixel stands for four) or past max_regions.
void DepthEdges::find_regions(EdgeStats& stats) {
    const int w = w_, h = h_;
    std::int32_t runs = 0;
    for (int y = 0; y < h; ++y) {
        row_runs_[y] = runs;
        const std::uint8_t* lab = labels_ + static_cast<std::ptrdiff_t>(y) * w;
        const float* d = half_ + static_cast<std::ptrdiff_t>(y) * w;
        for (int x = 0; x < w;) {
            while (x < w && !(lab[x] == kEdgeNone && d[x] > 0.0f)) ++x;
            if (x == w) break;
            const int x0 = x;
            while (x < w && lab[x] == kEdgeNone && d[x] > 0.0f) ++x;
            run_x0_[runs] = x0;
            run_x1_[runs] = x;
            run_parent_[runs] = runs;
            run_size_[runs] = 0;
            run_id_[runs] = 0;
            ++runs;
        }
        if (y == 0) continue;
        std::int32_t j = row_runs_[y - 1];
        const std::int32_t above_end = row_runs_[y];
        for (std::int32_t i = row_runs_[y]; i < runs; ++i) {
            while (j < above_end && run_x1_[j] <= run_x0_[i]) ++j;
            for (std::int32_t k = j; k < above_end && run_x0_[k] < run_x1_[i]; ++k) unite(run_parent_, i, k);
        }
    }
    row_runs_[h] = runs;
    for (std::int32_t i = 0; i < runs; ++i) run_size_[find_root(run_parent_, i)] += run_x1_[i] - run_x0_[i];
    for (std::int32_t i = 0; i < runs; ++i) {
        const std::int32_t r = find_root(run_parent_, i);
        if (run_id_[r] == 0) {
            if (4 * run_size_[r] < cfg_.min_region_px) run_id_[r] = -1;
            else if (stats.regions < cfg_.max_regions)
                run_id_[r] = ++stats.regions;
            else {
                run_id_[r] = -1;
                ++stats.region_overflow;
            }
        }
        // Runs come after their root (the root is the region's first run), so the root's id is final.
        if (i != r) run_id_[i] = run_id_[r];
    }
}

// The grid's labels and regions on the input pixels (2 x 2 blocks), on the pixels with disparity only.
void DepthEdges::write_out(const cv::Mat& d, cv::Mat& labels, cv::Mat& regions, EdgeStats& stats) const {
    const int W = size_.width, H = size_.height, pairs = W / 2;
    int counts[kEdgeClasses] = {};
    for (int Y = 0; Y < H; ++Y) {
        const int y = Y / 2;
        const float* disparity = d.ptr<float>(Y);
        const std::uint8_t* lab = labels_ + static_cast<std::ptrdiff_t>(y) * w_;
        std::uint8_t* out = labels.ptr<std::uint8_t>(Y);
        for (int x = 0; x < pairs; ++x) {
            out[2 * x] = disparity[2 * x] > 0.0f ? lab[x] : std::uint8_t{kEdgeNone};
            out[2 * x + 1] = disparity[2 * x + 1] > 0.0f ? lab[x] : std::uint8_t{kEdgeNone};
        }
        if (pairs < w_) out[W - 1] = disparity[W - 1] > 0.0f ? lab[pairs] : std::uint8_t{kEdgeNone};
        for (int c = 1; c < kEdgeClasses; ++c) {
            int n = 0;
            for (int x = 0; x < W; ++x) n += out[x] == c;
            counts[c] += n;
        }
        auto* ids = regions.ptr<std::uint16_t>(Y);
        std::fill(ids, ids + W, std::uint16_t{0});
        for (std::int32_t i = row_runs_[y]; i < row_runs_[y + 1]; ++i) {
            if (run_id_[i] <= 0) continue;
            const auto id = static_cast<std::uint16_t>(run_id_[i]);
            const int x1 = std::min(2 * run_x1_[i], W);
            for (int x = 2 * run_x0_[i]; x < x1; ++x) ids[x] = disparity[x] > 0.0f ? id : std::uint16_t{0};
        }
    }
    int edges = 0;
    for (int c = 1; c < kEdgeClasses; ++c) stats.pixels[c] = counts[c], edges += counts[c];
    stats.pixels[kEdgeNone] = W * H - edges;
}

}  // namespace roomsense::algo
