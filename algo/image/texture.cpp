#include "algo/image/texture.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace roomsense::algo {
namespace {

constexpr int kMaxLabel = 65535;

double feature_score(double value, bool greater, double soft, double hard, double w_soft, double w_hard) {
    const bool meets_soft = greater ? value > soft : value < soft;
    const bool meets_hard = greater ? value > hard : value < hard;
    return meets_soft ? w_soft : meets_hard ? w_hard : 0.0;
}

}  // namespace

WallTexture::WallTexture(const TextureConfig& cfg, cv::Size size, Arena& arena) : cfg_(cfg), size_(size) {
    check_keys(cfg, "texture");
    area_ = arena.scratch_array<std::int32_t>(kMaxLabel + 1, "texture");
    grey_sum_ = arena.scratch_array<std::int64_t>(kMaxLabel + 1, "texture");
    slot_ = arena.scratch_array<std::int16_t>(kMaxLabel + 1, "texture");
    wall_ = arena.scratch_array<std::uint8_t>(kMaxLabel + 1, "texture");
    glcm_ = arena.scratch_array<std::uint32_t>(static_cast<std::size_t>(kMaxCandidates * cfg.levels * cfg.levels),
                                               "texture");
}

int WallTexture::run(const cv::Mat& gray, const cv::Mat& regions, int max_label, cv::Mat& wall_mask) {
    if (gray.size() != size_ || gray.type() != CV_8UC1 || regions.size() != size_ || regions.type() != CV_16UC1 ||
        wall_mask.size() != size_ || wall_mask.type() != CV_8UC1 || max_label < 0 || max_label > kMaxLabel)
        throw std::invalid_argument("texture: expected CV_8UC1 grey and mask, CV_16UC1 regions of the configured size");
    const int W = size_.width, H = size_.height, L = cfg_.levels;
    std::fill(area_, area_ + max_label + 1, 0);
    std::fill(grey_sum_, grey_sum_ + max_label + 1, std::int64_t{0});
    for (int y = 0; y < H; ++y) {
        const auto* r = regions.ptr<std::uint16_t>(y);
        const auto* g = gray.ptr<std::uint8_t>(y);
        for (int x = 0; x < W; ++x) {
            const int l = std::min<int>(r[x], max_label);
            ++area_[l];
            grey_sum_[l] += g[x];
        }
    }
    // Candidates: regions spanning more than the minimum share of the image (seed: Iw * Ih / 15).
    const double min_span = cfg_.min_span_fraction * W * H;
    int n = 0;
    for (int l = 0; l <= max_label; ++l) {
        slot_[l] = -1;
        wall_[l] = 0;
        if (l == 0 || area_[l] <= min_span || n >= kMaxCandidates) continue;
        slot_[l] = static_cast<std::int16_t>(n);
        RegionTexture& c = candidates_[n];
        c = RegionTexture{};
        c.label = static_cast<std::uint16_t>(l);
        c.area = area_[l];
        c.mean_grey = static_cast<double>(grey_sum_[l]) / area_[l];
        ++n;
    }
    std::fill(glcm_, glcm_ + n * L * L, 0u);
    // Exposure: with normalise_exposure the grey-level test sees the image as if its median were mid-grey
    // (what an auto-exposed camera delivers), so a dim room's walls are judged as a bright one's.
    double grey_scale = 1.0;
    if (cfg_.normalise_exposure) {
        std::uint32_t histogram[256] = {};
        for (int y = 0; y < H; ++y) {
            const auto* g = gray.ptr<std::uint8_t>(y);
            for (int x = 0; x < W; ++x) ++histogram[g[x]];
        }
        std::uint64_t seen = 0;
        int median = 0;
        for (; median < 255 && seen + histogram[median] < static_cast<std::uint64_t>(W) * H / 2; ++median)
            seen += histogram[median];
        grey_scale = 128.0 / std::max(median, 1);
    }
    // Co-occurrences of horizontal neighbours inside one region.
    for (int y = 0; y < H; ++y) {
        const auto* r = regions.ptr<std::uint16_t>(y);
        const auto* g = gray.ptr<std::uint8_t>(y);
        for (int x = 0; x + 1 < W; ++x) {
            if (r[x] != r[x + 1] || r[x] > max_label) continue;
            const int s = slot_[r[x]];
            if (s < 0) continue;
            const int i = g[x] * L / 256, j = g[x + 1] * L / 256;
            ++glcm_[(s * L + i) * L + j];
        }
    }
    for (int s = 0; s < n; ++s) {
        RegionTexture& c = candidates_[s];
        const std::uint32_t* m = glcm_ + s * L * L;
        double total = 0;
        for (int k = 0; k < L * L; ++k) total += m[k];
        if (total <= 0) continue;
        // Features with 1-based grey levels as MATLAB's graycoprops has them (the seed's thresholds).
        double mu_i = 0, mu_j = 0;
        for (int i = 0; i < L; ++i)
            for (int j = 0; j < L; ++j) {
                const double p = m[i * L + j] / total;
                mu_i += (i + 1) * p;
                mu_j += (j + 1) * p;
            }
        double var_i = 0, var_j = 0, cov = 0;
        for (int i = 0; i < L; ++i)
            for (int j = 0; j < L; ++j) {
                const double p = m[i * L + j] / total;
                if (p <= 0) continue;
                c.contrast += (i - j) * (i - j) * p;
                c.homogeneity += p / (1.0 + std::abs(i - j));
                c.energy += p * p;
                c.entropy -= p * std::log2(p);
                var_i += (i + 1 - mu_i) * (i + 1 - mu_i) * p;
                var_j += (j + 1 - mu_j) * (j + 1 - mu_j) * p;
                cov += (i + 1 - mu_i) * (j + 1 - mu_j) * p;
            }
        c.correlation_defined = var_i > 1e-12 && var_j > 1e-12;
        c.correlation = c.correlation_defined ? cov / std::sqrt(var_i * var_j) : 0.0;
        const auto& sf = cfg_.soft;
        const auto& hd = cfg_.hard;
        const auto& ws = cfg_.soft_weight;
        const auto& wh = cfg_.hard_weight;
        c.score =
            feature_score(c.homogeneity, true, sf.homogeneity_min, hd.homogeneity_min, ws.homogeneity, wh.homogeneity) +
            feature_score(c.contrast, false, sf.contrast_max, hd.contrast_max, ws.contrast, wh.contrast) +
            feature_score(c.energy, true, sf.energy_min, hd.energy_min, ws.energy, wh.energy) +
            feature_score(c.entropy, false, sf.entropy_max, hd.entropy_max, ws.entropy, wh.entropy);
        // Correlation: the seed counts a uniform region (undefined) or a negative one as meeting it.
        if (!c.correlation_defined || c.correlation < 0) c.score += ws.correlation;
        else
            c.score += feature_score(c.correlation, true, sf.correlation_min, hd.correlation_min, ws.correlation,
                                     wh.correlation);
        c.wall_like = c.score > cfg_.score_threshold && c.mean_grey * grey_scale > cfg_.min_mean_grey;
        wall_[c.label] = c.wall_like ? 255 : 0;
    }
    for (int y = 0; y < H; ++y) {
        const auto* r = regions.ptr<std::uint16_t>(y);
        auto* out = wall_mask.ptr<std::uint8_t>(y);
        for (int x = 0; x < W; ++x) out[x] = r[x] <= max_label ? wall_[r[x]] : 0;
    }
    return n;
}

}  // namespace roomsense::algo
