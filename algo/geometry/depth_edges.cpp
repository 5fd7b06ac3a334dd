#include "algo/geometry/depth_edges.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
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
    else if (b < a)
        parent[a] = b;
}

// A view of a CV_32FC1 map with a stride, along a line (a row: step 1; a column: step = row stride).
struct Line {
    const float* p;
    std::ptrdiff_t step;
    float operator[](int i) const { return p[i * step]; }
};

bool valid(float v) { return v > 0.0f; }  // NaN fails too

// The step between samples i and i + 1 of a line of n, beyond what the slopes on either side explain:
// R = (d(i+2) - d(i-1)) - 1.5 (gL + gR), gL, gR over `slope` px (a plane or a kink: R = 0; a step of
// J between i and i + 1: R = J). Returns 0 none, 1 weak, 2 strong; *front_right: the far side is i.
int occluding_step(Line d, int i, int n, const EdgesConfig& c, bool* front_right) {
    const int L = c.slope_px;
    if (i - 1 - L < 0 || i + 2 + L >= n) return 0;
    const float a2 = d[i - 1 - L], a = d[i - 1], l = d[i], r = d[i + 1], b = d[i + 2], b2 = d[i + 2 + L];
    if (!valid(a2) || !valid(a) || !valid(l) || !valid(r) || !valid(b) || !valid(b2)) return 0;
    // Non-maximum suppression on the neighbour difference: the step sits where it is largest.
    const float adj = std::fabs(r - l);
    if (adj < std::fabs(l - a) || adj <= std::fabs(b - r)) return 0;
    const double gl = (a - a2) / static_cast<double>(L), gr = (b2 - b) / static_cast<double>(L);
    const double residual = (b - a) - 1.5 * (gl + gr);
    if ((residual > 0) != (r > l)) return 0;
    const double far_px = residual > 0 ? a : b;  // Z_far / Z_near - 1 = (d_near - d_far) / d_far
    const double threshold = std::max(c.jump_min_px, c.jump_depth_ratio * far_px);
    const double magnitude = std::fabs(residual);
    if (magnitude < threshold) return 0;
    *front_right = residual > 0;
    return magnitude >= c.hysteresis_ratio * threshold ? 2 : 1;
}

// Box means of the disparity's valid pixels over an integral image ((W + 1) x (H + 1) sums and counts).
struct Boxes {
    const double* sum;
    const std::int32_t* count;
    int W, H;
    // The mean over [x - h, x + h] x [y - h, y + h] (inside the image), or < 0 when under half is valid.
    double mean(int x, int y, int h) const {
        const int x0 = x - h, x1 = x + h + 1, y0 = y - h, y1 = y + h + 1;
        const auto at = [&](int xx, int yy) { return static_cast<std::size_t>(yy) * static_cast<std::size_t>(W + 1) +
                                                     static_cast<std::size_t>(xx); };
        const int n = count[at(x1, y1)] - count[at(x0, y1)] - count[at(x1, y0)] + count[at(x0, y0)];
        const int side = 2 * h + 1;
        if (2 * n < side * side) return -1.0;
        return (sum[at(x1, y1)] - sum[at(x0, y1)] - sum[at(x1, y0)] + sum[at(x0, y0)]) / n;
    }
};

// Occluding pixels in [x0, x1) x [y0, y1) (clamped to the image) from their integral image.
int occluding_in(const std::int32_t* integral, int W, int H, int x0, int y0, int x1, int y1) {
    x0 = std::max(x0, 0), y0 = std::max(y0, 0), x1 = std::min(x1, W), y1 = std::min(y1, H);
    const auto at = [&](int x, int y) { return static_cast<std::size_t>(y) * static_cast<std::size_t>(W + 1) +
                                               static_cast<std::size_t>(x); };
    return integral[at(x1, y1)] - integral[at(x0, y1)] - integral[at(x1, y0)] + integral[at(x0, y0)];
}

// The crease response at (x, y) along (dx, dy): the slope change S / s of the scale whose |S| passes
// its threshold by the widest margin (0: none), S the second difference of s x s box means (about
// s-fold less noise; exact on a plane); *strong: past hysteresis_ratio x that threshold.
float crease_response(const Boxes& boxes, int x, int y, int dx, int dy, const EdgesConfig& c,
                      const std::int32_t* occluding, bool* strong) {
    float best = 0.0f;
    double best_margin = 0;
    for (const int s : {c.scale_small_px, c.scale_large_px}) {
        const int h = s / 2;
        if (x - h - s * dx < 0 || y - h - s * dy < 0 || x + h + s * dx >= boxes.W || y + h + s * dy >= boxes.H)
            continue;
        // No occluding pixel under the boxes (one pixel more): beside a step the second difference is
        // the step itself.
        const int rx = h + s * dx + 1, ry = h + s * dy + 1;
        if (occluding_in(occluding, boxes.W, boxes.H, x - rx, y - ry, x + rx + 1, y + ry + 1) != 0) continue;
        const double a = boxes.mean(x - s * dx, y - s * dy, h), m = boxes.mean(x, y, h),
                     b = boxes.mean(x + s * dx, y + s * dy, h);
        if (a < 0 || m < 0 || b < 0) continue;
        const double second = a + b - 2.0 * m;
        const double threshold = std::max(c.crease_min_px, c.crease_slope_change * s);
        const double margin = std::fabs(second) / threshold;
        if (margin < 1.0 || margin <= best_margin) continue;
        best_margin = margin;
        best = static_cast<float>(second / s);
    }
    *strong = best_margin >= c.hysteresis_ratio;
    return best;
}

}  // namespace

DepthEdges::DepthEdges(const EdgesConfig& cfg, cv::Size size, Arena& arena) : cfg_(cfg), size_(size) {
    check_keys(cfg, "edges");
    if (size.width < 1 || size.height < 1) throw std::invalid_argument("edges: empty frame size");
    const auto n = static_cast<std::size_t>(size.area());
    const auto W = static_cast<std::size_t>(size.width), H = static_cast<std::size_t>(size.height);
    occluding_ = arena.array<std::int32_t>((W + 1) * (H + 1), "depth edges");
    crease_x_ = arena.array<float>(n, "depth edges");
    crease_y_ = arena.array<float>(n, "depth edges");
    crease_strong_ = arena.array<std::uint8_t>(n, "depth edges");
    strong_ = arena.array<std::uint8_t>(n, "depth edges");
    parent_ = arena.array<std::int32_t>(n, "depth edges");
    size_of_ = arena.array<std::int32_t>(n, "depth edges");
    strong_of_ = arena.array<std::int32_t>(n, "depth edges");
    convex_of_ = arena.array<std::int32_t>(n, "depth edges");
    concave_of_ = arena.array<std::int32_t>(n, "depth edges");
    box_sum_ = arena.array<double>((W + 1) * (H + 1), "depth edges");
    box_count_ = arena.array<std::int32_t>((W + 1) * (H + 1), "depth edges");
}

EdgeStats DepthEdges::run(const cv::Mat& disparity_px, cv::Mat& labels_out, cv::Mat& regions_out) {
    if (disparity_px.size() != size_ || disparity_px.type() != CV_32FC1 || labels_out.size() != size_ ||
        labels_out.type() != CV_8UC1 || regions_out.size() != size_ || regions_out.type() != CV_16UC1)
        throw std::invalid_argument("edges: expected CV_32FC1 disparity, CV_8UC1 labels and CV_16UC1 regions of the "
                                    "configured size");
    EdgeStats stats;
    detect(disparity_px, labels_out);
    link(labels_out, stats);
    label_regions(disparity_px, labels_out, regions_out, stats);
    return stats;
}

void DepthEdges::detect(const cv::Mat& d, cv::Mat& labels) {
    const int W = size_.width, H = size_.height;
    const auto stride = static_cast<std::ptrdiff_t>(d.step1());
    const float* base = d.ptr<float>(0);
    // Occluding steps, along rows (pairs (x, x + 1)) and columns (pairs (y, y + 1)).
    for (int y = 0; y < H; ++y) {
        std::uint8_t* lab = labels.ptr<std::uint8_t>(y);
        std::fill(lab, lab + W, std::uint8_t{kEdgeNone});
        std::fill(strong_ + y * W, strong_ + (y + 1) * W, std::uint8_t{0});
    }
    auto mark = [&](int x, int y, bool front, bool strong) {
        std::uint8_t& l = labels.ptr<std::uint8_t>(y)[x];
        if (front) l = kEdgeOccludingFront;
        else if (l == kEdgeNone)
            l = kEdgeOccludingBack;
        strong_[y * W + x] |= static_cast<std::uint8_t>(strong);
    };
    for (int y = 0; y < H; ++y) {
        const Line row{base + y * stride, 1};
        for (int x = 0; x + 1 < W; ++x) {
            bool front_right = false;
            const int f = occluding_step(row, x, W, cfg_, &front_right);
            if (f == 0) continue;
            mark(x, y, !front_right, f == 2);
            mark(x + 1, y, front_right, f == 2);
        }
    }
    for (int y = 0; y + 1 < H; ++y)
        for (int x = 0; x < W; ++x) {
            const Line col{base + x, stride};
            bool front_down = false;
            const int f = occluding_step(col, y, H, cfg_, &front_down);
            if (f == 0) continue;
            mark(x, y, !front_down, f == 2);
            mark(x, y + 1, front_down, f == 2);
        }
    // Creases: the integral image of the valid disparities, the response along x and along y, each
    // pixel judged along its stronger direction.
    for (int x = 0; x <= W; ++x) box_sum_[x] = 0, box_count_[x] = 0, occluding_[x] = 0;
    for (int y = 0; y < H; ++y) {
        const float* row = base + y * stride;
        const std::uint8_t* lab = labels.ptr<std::uint8_t>(y);
        double* sum = box_sum_ + (y + 1) * (W + 1);
        std::int32_t* count = box_count_ + (y + 1) * (W + 1);
        std::int32_t* occ = occluding_ + (y + 1) * (W + 1);
        sum[0] = 0, count[0] = 0, occ[0] = 0;
        double row_sum = 0;
        std::int32_t row_count = 0, row_occ = 0;
        for (int x = 0; x < W; ++x) {
            if (valid(row[x])) row_sum += row[x], ++row_count;
            row_occ += lab[x] != kEdgeNone;
            sum[x + 1] = sum[x + 1 - (W + 1)] + row_sum;
            count[x + 1] = count[x + 1 - (W + 1)] + row_count;
            occ[x + 1] = occ[x + 1 - (W + 1)] + row_occ;
        }
    }
    const Boxes boxes{box_sum_, box_count_, W, H};
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            bool sx = false, sy = false;
            const bool centre = valid(base[y * stride + x]);
            crease_x_[y * W + x] =
                centre ? crease_response(boxes, x, y, 1, 0, cfg_, occluding_, &sx) : 0.0f;
            crease_y_[y * W + x] = centre ? crease_response(boxes, x, y, 0, 1, cfg_, occluding_, &sy) : 0.0f;
            crease_strong_[y * W + x] = static_cast<std::uint8_t>((sx ? 1 : 0) | (sy ? 2 : 0));
        }
    for (int y = 0; y < H; ++y) {
        std::uint8_t* lab = labels.ptr<std::uint8_t>(y);
        for (int x = 0; x < W; ++x) {
            const int p = y * W + x;
            if (lab[x] != kEdgeNone) continue;
            const float rx = std::fabs(crease_x_[p]), ry = std::fabs(crease_y_[p]);
            if (rx == 0.0f && ry == 0.0f) continue;
            // Non-maximum suppression along the stronger direction (>= before, > after).
            bool keep = false, strong = false;
            float value = 0;
            if (rx >= ry) {
                keep = (x == 0 || rx >= std::fabs(crease_x_[p - 1])) && (x + 1 == W || rx > std::fabs(crease_x_[p + 1]));
                value = crease_x_[p], strong = (crease_strong_[p] & 1) != 0;
            } else {
                keep = (y == 0 || ry >= std::fabs(crease_y_[p - W])) && (y + 1 == H || ry > std::fabs(crease_y_[p + W]));
                value = crease_y_[p], strong = (crease_strong_[p] & 2) != 0;
            }
            if (!keep) continue;
            lab[x] = value > 0 ? kEdgeConcave : kEdgeConvex;
            strong_[p] = static_cast<std::uint8_t>(strong);
        }
    }
}

void DepthEdges::link(cv::Mat& labels, EdgeStats& stats) {
    const int W = size_.width, H = size_.height;
    auto lab = [&](int x, int y) { return labels.ptr<std::uint8_t>(y)[x]; };
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const int p = y * W + x;
            parent_[p] = p;
            size_of_[p] = strong_of_[p] = convex_of_[p] = concave_of_[p] = 0;
            if (lab(x, y) == kEdgeNone) continue;
            if (x > 0 && lab(x - 1, y) != kEdgeNone) unite(parent_, p, p - 1);
            if (y > 0) {
                if (x > 0 && lab(x - 1, y - 1) != kEdgeNone) unite(parent_, p, p - W - 1);
                if (lab(x, y - 1) != kEdgeNone) unite(parent_, p, p - W);
                if (x + 1 < W && lab(x + 1, y - 1) != kEdgeNone) unite(parent_, p, p - W + 1);
            }
        }
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const int p = y * W + x;
            const std::uint8_t l = lab(x, y);
            if (l == kEdgeNone) continue;
            const std::int32_t r = find_root(parent_, p);
            ++size_of_[r];
            strong_of_[r] += strong_[p];
            convex_of_[r] += l == kEdgeConvex;
            concave_of_[r] += l == kEdgeConcave;
        }
    for (int y = 0; y < H; ++y) {
        std::uint8_t* row = labels.ptr<std::uint8_t>(y);
        for (int x = 0; x < W; ++x) {
            const int p = y * W + x;
            if (row[x] == kEdgeNone) {
                ++stats.pixels[kEdgeNone];
                continue;
            }
            const std::int32_t r = find_root(parent_, p);
            if (size_of_[r] < cfg_.min_chain_px || strong_of_[r] == 0) {
                row[x] = kEdgeNone;
                ++stats.pixels[kEdgeNone];
                continue;
            }
            stats.chains += r == p;
            if (row[x] == kEdgeConvex || row[x] == kEdgeConcave) {
                if (convex_of_[r] > concave_of_[r]) row[x] = kEdgeConvex;
                else if (concave_of_[r] > convex_of_[r])
                    row[x] = kEdgeConcave;
            }
            ++stats.pixels[row[x]];
        }
    }
}

void DepthEdges::label_regions(const cv::Mat& d, const cv::Mat& labels, cv::Mat& regions, EdgeStats& stats) {
    const int W = size_.width, H = size_.height;
    auto inside = [&](int x, int y) {
        return labels.ptr<std::uint8_t>(y)[x] == kEdgeNone && valid(d.ptr<float>(y)[x]);
    };
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const int p = y * W + x;
            parent_[p] = p;
            size_of_[p] = 0;
            convex_of_[p] = 0;  // a root's region id (0: none yet, -1: not a region)
            if (!inside(x, y)) continue;
            if (x > 0 && inside(x - 1, y)) unite(parent_, p, p - 1);
            if (y > 0 && inside(x, y - 1)) unite(parent_, p, p - W);
        }
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            if (inside(x, y)) ++size_of_[find_root(parent_, y * W + x)];
    for (int y = 0; y < H; ++y) {
        auto* out = regions.ptr<std::uint16_t>(y);
        for (int x = 0; x < W; ++x) {
            out[x] = 0;
            if (!inside(x, y)) continue;
            const std::int32_t r = find_root(parent_, y * W + x);
            if (convex_of_[r] == 0) {
                if (size_of_[r] < cfg_.min_region_px) convex_of_[r] = -1;
                else if (stats.regions < cfg_.max_regions)
                    convex_of_[r] = ++stats.regions;
                else {
                    convex_of_[r] = -1;
                    ++stats.region_overflow;
                }
            }
            if (convex_of_[r] > 0) out[x] = static_cast<std::uint16_t>(convex_of_[r]);
        }
    }
}

}  // namespace roomsense::algo
