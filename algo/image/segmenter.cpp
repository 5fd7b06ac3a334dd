#include "algo/image/segmenter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace roomsense::algo {
namespace {

// A weight as its bin (the last bin holds everything above).
inline std::uint16_t bin_of(float weight) {
    return static_cast<std::uint16_t>(
        std::min(static_cast<float>(Segmenter::kBins - 1), weight * (1.0f / Segmenter::kBinWidth)));
}

}  // namespace

Segmenter::Segmenter(const SegmenterConfig& cfg, cv::Size size, Arena& arena)
    : cfg_(cfg), size_(size), grid_((size.width + 1) / 2, (size.height + 1) / 2) {
    check_keys(cfg, "segment");
    if (size.width < 4 || size.height < 4) throw std::invalid_argument("segmenter: the image must be at least 4x4");
    const auto n = static_cast<std::size_t>(grid_.area());
    bin_ = arena.scratch_array<std::uint16_t>(2 * n, "segmentation");
    order_ = arena.scratch_array<std::int32_t>(2 * n, "segmentation");
    parent_ = arena.scratch_array<std::int32_t>(n, "segmentation");
    area_ = arena.scratch_array<std::int32_t>(n, "segmentation");
    inside_ = arena.scratch_array<float>(n, "segmentation");
    label_ = arena.scratch_array<std::int32_t>(n, "segmentation");
    perimeter_ = arena.scratch_array<std::int32_t>(n, "segmentation");
    absorb_ = arena.scratch_array<std::uint8_t>(n, "segmentation");
    start_parent_ = arena.scratch_array<std::int32_t>(n, "segmentation");
    start_area_ = arena.scratch_array<std::int32_t>(n, "segmentation");
    threshold_ = arena.scratch_array<float>(n, "segmentation");
    candidate_ = arena.scratch_array<std::int32_t>(2 * n, "segmentation");
    cell_r_ = arena.scratch_array<float>(n, "segmentation");
    cell_g_ = arena.scratch_array<float>(n, "segmentation");
}

std::int32_t Segmenter::find(std::int32_t p) {
    while (parent_[p] != p) {
        parent_[p] = parent_[parent_[p]];  // path halving
        p = parent_[p];
    }
    return p;
}

std::int32_t Segmenter::unite(std::int32_t a, std::int32_t b, float weight) {
    if (area_[a] < area_[b]) std::swap(a, b);
    parent_[b] = a;
    area_[a] += area_[b];
    --roots_;
    inside_[a] = std::max({inside_[a], inside_[b], weight});
    return a;
}

int Segmenter::merge_small(int min_px) {
    // Which regions join a neighbour: those below min_px cells, and the thin ones (narrower than
    // min_width_px: a boundary's antialiased ramp leaves strips of its own between the two sides). A
    // region's width is that of the rectangle of its area and perimeter (its boundaries to other
    // regions): the smaller root of w^2 - (P / 2) w + A = 0. Thinness is judged again after each round
    // (strips that joined each other may be a region now), for a few rounds.
    const double min_width_cells = cfg_.min_width_px / 2.0;
    constexpr int kRounds = 2;
    for (int p = 0; p < grid_.area(); ++p) parent_[p] = find(p);  // flat: each find below is a step or two
    for (int round = 0; round < kRounds; ++round) {
        // Perimeters in raster order over the flat union-find (each cell's parent its root).
        if (round > 0)
            for (int p = 0; p < grid_.area(); ++p) parent_[p] = find(p);
        std::fill(perimeter_, perimeter_ + grid_.area(), 0);
        const int W = grid_.width, H = grid_.height;
        for (int Y = 0; Y < H; ++Y) {
            const std::int32_t* row = parent_ + Y * W;
            const std::int32_t* below = Y + 1 < H ? row + W : row;
            for (int X = 0; X < W; ++X) {
                const std::int32_t a = row[X], right = row[std::min(X + 1, W - 1)], down = below[X];
                const int across = a != right, under = a != down;
                perimeter_[a] += across + under, perimeter_[right] += across, perimeter_[down] += under;
            }
        }
        bool any = false;
        for (int p = 0; p < grid_.area(); ++p) {
            if (parent_[p] != p) continue;
            const double half_perimeter = 0.5 * perimeter_[p], area = area_[p];
            const double width =
                0.5 * (half_perimeter - std::sqrt(std::max(0.0, half_perimeter * half_perimeter - 4.0 * area)));
            absorb_[p] = area_[p] < min_px || (perimeter_[p] > 0 && width < min_width_cells);
            any |= absorb_[p] != 0;
        }
        if (!any) break;
        // Weakest boundary first: such a region joins the neighbour it is least separated from. A
        // union is absorbed further only while it is below min_px; only a union of two absorbed ones
        // can be thin again, and only then is there another round. Only the boundaries of regions
        // absorbed at the start can join anything (a region not absorbed is not small, nor is any union
        // with it), so only those are gathered, in raster order, and sorted by weight (counting sort,
        // stable: the order of the full sort).
        std::fill(bin_count_, bin_count_ + kBins + 1, 0);
        auto gather = [&](auto&& take) {
            for (int Y = 0; Y < H; ++Y)
                for (int X = 0; X < W; ++X) {
                    const int p = Y * W + X;
                    const std::int32_t a = parent_[p];
                    if (X + 1 < W) {
                        const std::int32_t b = parent_[p + 1];
                        if (a != b && (absorb_[a] | absorb_[b])) take(2 * p);
                    }
                    if (Y + 1 < H) {
                        const std::int32_t b = parent_[p + W];
                        if (a != b && (absorb_[a] | absorb_[b])) take(2 * p + 1);
                    }
                }
        };
        gather([&](int e) { ++bin_count_[bin_[e]]; });
        int candidates = 0;
        for (int b = 0; b <= kBins; ++b) {
            const int c = bin_count_[b];
            bin_count_[b] = candidates;
            candidates += c;
        }
        gather([&](int e) { candidate_[bin_count_[bin_[e]]++] = e; });
        bool again = false;
        for (int k = 0; k < candidates; ++k) {
            const int e = candidate_[k], p = e >> 1, q = (e & 1) ? p + W : p + 1;
            const std::int32_t a = find(p), b = find(q);
            if (a == b || !(absorb_[a] || absorb_[b])) continue;
            again |= absorb_[a] && absorb_[b];
            // The boundary it joins across is not a contrast inside the union (FH's internal
            // difference stays the two sides' own): a later merging at a larger scale judges it as before.
            const std::int32_t root = unite(a, b, 0.0f);
            absorb_[root] = area_[root] < min_px;
        }
        if (!again) break;
    }
    return roots_;
}

void Segmenter::merge_regions(double merge_scale, int min_px) {
    const float k = static_cast<float>(merge_scale / 4);  // per cell: merge_scale is per pixel
    const int W = grid_.width;
    // Each root's threshold inside + k / area, kept up to date at each union (a division per union
    // instead of two per boundary).
    for (int c = 0; c < grid_.area(); ++c)
        if (parent_[c] == c) threshold_[c] = inside_[c] + k / static_cast<float>(area_[c]);
    for (int i = 0; i < boundaries_; ++i) {
        const int e = sorted_[i], p = e >> 1, q = (e & 1) ? p + W : p + 1;
        const std::int32_t a = find(p), b = find(q);
        if (a == b) continue;
        const float w = static_cast<float>(bin_[e]) * kBinWidth;
        if (w <= std::min(threshold_[a], threshold_[b])) {
            const std::int32_t root = unite(a, b, w);
            threshold_[root] = inside_[root] + k / static_cast<float>(area_[root]);
        }
    }
    int at_least = min_px;
    for (int count = merge_small(at_least); count > cfg_.max_regions; count = merge_small(at_least)) at_least *= 2;
}

int Segmenter::write_labels(cv::Mat& regions) {
    // Labels 1.. in raster order of the regions' first cells; each pixel takes its cell's.
    const int W = grid_.width, H = grid_.height;
    int next = 0;
    std::fill(label_, label_ + grid_.area(), 0);
    for (int c = 0; c < W * H; ++c) {
        const std::int32_t r = find(c);
        parent_[c] = r;
        if (label_[r] == 0) label_[r] = ++next;
    }
    for (int y = 0; y < size_.height; ++y) {
        auto* out = regions.ptr<std::uint16_t>(y);
        if (y % 2 == 1) {  // the same cells as the row above
            std::copy_n(regions.ptr<std::uint16_t>(y - 1), size_.width, out);
            continue;
        }
        const std::int32_t* cells = parent_ + (y / 2) * W;
        int x = 0;
        for (int X = 0; X < W; ++X, x += 2) {
            const auto label = static_cast<std::uint16_t>(label_[cells[X]]);
            out[x] = label;
            if (x + 1 < size_.width) out[x + 1] = label;
        }
    }
    return next;
}

SegmentStats Segmenter::run(const cv::Mat& gradient_x, const cv::Mat& gradient_y, const cv::Mat& chroma_r,
                            const cv::Mat& chroma_g, cv::Mat& regions, cv::Mat* fine_regions) {
    for (const cv::Mat* m : {&gradient_x, &gradient_y, &chroma_r, &chroma_g})
        if (m->size() != size_ || m->type() != CV_32FC1)
            throw std::invalid_argument(
                "segmenter: expected CV_32FC1 gradients and chromaticities of the configured size");
    if (regions.size() != size_ || regions.type() != CV_16UC1 ||
        (fine_regions != nullptr && (fine_regions->size() != size_ || fine_regions->type() != CV_16UC1)))
        throw std::invalid_argument("segmenter: expected CV_16UC1 regions of the configured size");
    const int width = size_.width, height = size_.height;
    const int W = grid_.width, H = grid_.height, N = W * H;
    // The graph's nodes are 2x2 cells (half scale). Boundary weights, binned: boundary 2c to the right
    // of cell c, 2c + 1 below it. A weight is the largest of the full-scale steps across the boundary
    // (one per pixel line through it) and the step between the two cells' mean log intensities (half
    // scale: a soft boundary spread over two pixels counts in full, and a one-pixel gap in a contour
    // is bridged by the line beside it).
    auto row_of = [&](const cv::Mat& m, int y) { return m.ptr<float>(std::min(y, height - 1)); };
    for (int Y = 0; Y < H; ++Y) {
        const float* r0 = row_of(chroma_r, 2 * Y);
        const float* r1 = row_of(chroma_r, 2 * Y + 1);
        const float* q0 = row_of(chroma_g, 2 * Y);
        const float* q1 = row_of(chroma_g, 2 * Y + 1);
        for (int X = 0; X < W; ++X) {
            const int x0 = 2 * X, x1 = std::min(2 * X + 1, width - 1);
            cell_r_[Y * W + X] = 0.25f * (r0[x0] + r0[x1] + r1[x0] + r1[x1]);
            cell_g_[Y * W + X] = 0.25f * (q0[x0] + q0[x1] + q1[x0] + q1[x1]);
        }
    }
    const float chroma_weight = static_cast<float>(cfg_.chroma_weight);
    auto chroma_step = [&](int a, int b) {
        return chroma_weight * (std::abs(cell_r_[a] - cell_r_[b]) + std::abs(cell_g_[a] - cell_g_[b]));
    };
    for (int Y = 0; Y < H; ++Y) {
        const float* g0 = row_of(gradient_x, 2 * Y);
        const float* g1 = row_of(gradient_x, 2 * Y + 1);
        std::uint16_t* right = bin_ + 2 * Y * W;
        for (int X = 0; X + 1 < W; ++X) {
            const int xa = 2 * X, xb = std::min(2 * X + 1, width - 1), xc = std::min(2 * X + 2, width - 1);
            const float cells = 0.25f * (g0[xa] + 2.0f * g0[xb] + g0[xc] + g1[xa] + 2.0f * g1[xb] + g1[xc]);
            right[2 * X] = bin_of(std::max({std::abs(g0[xb]), std::abs(g1[xb]), std::abs(cells)}) +
                                  chroma_step(Y * W + X, Y * W + X + 1));
        }
        right[2 * (W - 1)] = kBins;  // past the last column
    }
    for (int Y = 0; Y < H; ++Y) {
        std::uint16_t* down = bin_ + 2 * Y * W + 1;
        if (Y + 1 == H) {
            for (int X = 0; X < W; ++X) down[2 * X] = kBins;  // past the last row
            break;
        }
        const float* ga = row_of(gradient_y, 2 * Y);
        const float* gb = row_of(gradient_y, 2 * Y + 1);
        const float* gc = row_of(gradient_y, 2 * Y + 2);
        for (int X = 0; X < W; ++X) {
            const int x0 = 2 * X, x1 = std::min(2 * X + 1, width - 1);
            const float cells = 0.25f * (ga[x0] + 2.0f * gb[x0] + gc[x0] + ga[x1] + 2.0f * gb[x1] + gc[x1]);
            down[2 * X] = bin_of(std::max({std::abs(gb[x0]), std::abs(gb[x1]), std::abs(cells)}) +
                                 chroma_step(Y * W + X, (Y + 1) * W + X));
        }
    }
    // Boundaries of weight 0 (bin 0: no reflectance step) join their cells whatever the sizes: first,
    // as runs along the rows (each cell's parent the run's first cell), the runs joined to the runs
    // below them once per stretch of zero boundaries. The others sorted by weight (counting sort, stable).
    // (Branch-free where the pattern is the image's: those branches would not be predicted.)
    std::fill(bin_count_, bin_count_ + kBins + 1, 0);
    for (int p = 0; p < N; ++p) area_[p] = 0, inside_[p] = 0.0f;
    roots_ = 0;
    for (int y = 0; y < H; ++y) {
        int head = y * W;
        for (int p = y * W; p < (y + 1) * W; ++p) {
            const bool joined = p > y * W && bin_[2 * (p - 1)] == 0;
            head = joined ? head : p;
            roots_ += !joined;
            parent_[p] = head;
            ++area_[head];
            ++bin_count_[bin_[2 * p]];
            ++bin_count_[bin_[2 * p + 1]];
        }
    }
    for (int y = 0; y + 1 < H; ++y)
        for (int p = y * W; p < (y + 1) * W; ++p) {
            if (bin_[2 * p + 1] != 0) continue;
            // Already joined through the pixel before when both runs go on from it.
            if (p > y * W && bin_[2 * (p - 1) + 1] == 0 && bin_[2 * (p - 1)] == 0 && bin_[2 * (p - 1 + W)] == 0)
                continue;
            const std::int32_t a = find(p), b = find(p + W);
            if (a != b) unite(a, b, 0.0f);
        }
    // Every boundary gets a place (bin 0 and the past-the-edge ones too, so that the scatter needs
    // no branch); the sorted ones are bins 1 .. kBins - 1, from first_sorted.
    int start = 0;
    for (int b = 0; b <= kBins; ++b) {
        const int c = bin_count_[b];
        bin_count_[b] = start;
        start += c;
    }
    const int first_sorted = bin_count_[1];
    boundaries_ = bin_count_[kBins] - first_sorted;
    for (int e = 0; e < 2 * N; ++e) order_[bin_count_[bin_[e]]++] = e;
    sorted_ = order_ + first_sorted;
    // Felzenszwalb-Huttenlocher's criterion on the reflectance boundaries, the small and thin regions
    // absorbed, the count bounded: for the fine map (fine_merge_scale) from the zero-weight unions,
    // then again from those unions at merge_scale. (Not the coarse on top of the fine: the criterion's
    // internal difference of a region is the strongest boundary it merged across while small, and
    // judged against that, a second pass would merge everything.)
    const int min_px = std::max(1, static_cast<int>(std::lround(cfg_.min_region_fraction * N)));
    SegmentStats stats;
    if (fine_regions != nullptr) {
        std::copy_n(parent_, N, start_parent_);
        std::copy_n(area_, N, start_area_);
        const int start_roots = roots_;
        merge_regions(cfg_.fine_merge_scale, min_px);
        stats.fine_regions = write_labels(*fine_regions);
        std::copy_n(start_parent_, N, parent_);
        std::copy_n(start_area_, N, area_);
        roots_ = start_roots;
        std::fill(inside_, inside_ + N, 0.0f);  // zero-weight unions only: nothing inside yet
    }
    merge_regions(cfg_.merge_scale, min_px);
    stats.regions = write_labels(regions);
    return stats;
}

}  // namespace roomsense::algo
