#include "algo/reflectance.hpp"

#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace roomsense::algo {

ReflectanceGradients::ReflectanceGradients(const ReflectanceConfig& cfg, cv::Size size, Arena& arena)
    : cfg_(cfg), size_(size) {
    if (!(cfg.bilateral_sigma_grey > 0)) throw std::invalid_argument("reflectance.bilateral_sigma_grey must be > 0");
    if (!(cfg.chroma_threshold > 0)) throw std::invalid_argument("reflectance.chroma_threshold must be > 0");
    if (!(cfg.shading_max_step > 0)) throw std::invalid_argument("reflectance.shading_max_step must be > 0");
    smoothed_ = arena.mat(size, CV_8UC3, "reflectance");
    gray_ = arena.mat(size, CV_8UC1, "reflectance");
    sum_ = arena.mat(size, CV_16UC1, "reflectance");
    log_i_ = arena.mat(size, CV_32FC1, "reflectance");
    chroma_r_ = arena.mat(size, CV_32FC1, "reflectance");
    chroma_g_ = arena.mat(size, CV_32FC1, "reflectance");
    gx_ = arena.mat(size, CV_32FC1, "reflectance");
    gy_ = arena.mat(size, CV_32FC1, "reflectance");
    magnitude_ = arena.mat(size, CV_32FC1, "reflectance");
    // Range kernel on the summed channel difference d (0..765), as a mean grey difference d / 3.
    const double s = cfg.bilateral_sigma_grey;
    for (int d = 0; d < 766; ++d) {
        range_weight_[d] = static_cast<float>(std::exp(-0.5 * (d / 3.0) * (d / 3.0) / (s * s)));
        log_table_[d] = static_cast<float>(std::log(d + 3.0));
    }
}

ReflectanceStats ReflectanceGradients::run(const cv::Mat& left) {
    if (left.size() != size_ || (left.type() != CV_8UC3 && left.type() != CV_8UC1))
        throw std::invalid_argument("reflectance: expected an 8-bit BGR or grey image of the configured size");
    const int W = size_.width, H = size_.height;
    const bool colour = left.type() == CV_8UC3;
    ReflectanceStats stats;
    stats.colour = colour;
    // Channel sums B + G + R (0..765) once per pixel: the bilateral filter's range distance is the
    // difference of sums (one look-up per tap instead of three channel differences).
    const int channels = colour ? 3 : 1;
    for (int y = 0; y < H; ++y) {
        const std::uint8_t* in = left.ptr<std::uint8_t>(y);
        auto* sum = sum_.ptr<std::uint16_t>(y);
        if (colour)
            for (int x = 0; x < W; ++x) sum[x] = static_cast<std::uint16_t>(in[3 * x] + in[3 * x + 1] + in[3 * x + 2]);
        else
            for (int x = 0; x < W; ++x) sum[x] = static_cast<std::uint16_t>(3 * in[x]);
    }
    // 3x3 bilateral filter (spatial weights 1, 0.61, 0.37 for distance 0, 1, sqrt 2: sigma 1 px), the
    // image border replicated.
    static constexpr float kSpatial[3] = {1.0f, 0.6065f, 0.3679f};
    for (int y = 0; y < H; ++y) {
        const int ys[3] = {std::max(y - 1, 0), y, std::min(y + 1, H - 1)};
        const std::uint8_t* rows[3] = {left.ptr<std::uint8_t>(ys[0]), left.ptr<std::uint8_t>(ys[1]), left.ptr<std::uint8_t>(ys[2])};
        const std::uint16_t* sums[3] = {sum_.ptr<std::uint16_t>(ys[0]), sum_.ptr<std::uint16_t>(ys[1]), sum_.ptr<std::uint16_t>(ys[2])};
        auto* out = smoothed_.ptr<std::uint8_t>(y);
        auto* grey = gray_.ptr<std::uint8_t>(y);
        float* log_i = log_i_.ptr<float>(y);
        float* chroma_r = chroma_r_.ptr<float>(y);
        float* chroma_g = chroma_g_.ptr<float>(y);
        for (int x = 0; x < W; ++x) {
            const int xs[3] = {std::max(x - 1, 0), x, std::min(x + 1, W - 1)};
            const std::uint8_t* c = rows[1] + channels * x;
            int b = c[0], g = c[colour ? 1 : 0], r = c[colour ? 2 : 0];
            if (cfg_.bilateral) {
                const int centre = sums[1][x];
                float acc_b = 0, acc_g = 0, acc_r = 0, wsum = 0;
                for (int dy = 0; dy < 3; ++dy)
                    for (int dx = 0; dx < 3; ++dx) {
                        const std::uint8_t* q = rows[dy] + channels * xs[dx];
                        const float w = kSpatial[(dx != 1) + (dy != 1)] * range_weight_[std::abs(sums[dy][xs[dx]] - centre)];
                        acc_b += w * static_cast<float>(q[0]);
                        if (colour) acc_g += w * static_cast<float>(q[1]), acc_r += w * static_cast<float>(q[2]);
                        wsum += w;
                    }
                const float inv = 1.0f / wsum;
                b = static_cast<int>(acc_b * inv + 0.5f);
                if (colour) g = static_cast<int>(acc_g * inv + 0.5f), r = static_cast<int>(acc_r * inv + 0.5f);
                else g = r = b;
            }
            out[3 * x] = static_cast<std::uint8_t>(b), out[3 * x + 1] = static_cast<std::uint8_t>(g), out[3 * x + 2] = static_cast<std::uint8_t>(r);
            const int sum = b + g + r;
            grey[x] = static_cast<std::uint8_t>((sum + 1) / 3);
            log_i[x] = log_table_[sum];
            const float inv_sum = 1.0f / static_cast<float>(sum + 3);
            chroma_r[x] = static_cast<float>(r + 1) * inv_sum;
            chroma_g[x] = static_cast<float>(g + 1) * inv_sum;
        }
    }
    // Gradients of log I (forward differences), classified by the change of chromaticity across them.
    const float tau = static_cast<float>(cfg_.chroma_threshold);
    const float step = static_cast<float>(cfg_.shading_max_step);
    const bool classify = colour && cfg_.reflectance_only;
    double total = 0, kept = 0;
    for (int y = 0; y < H; ++y) {
        const float* li = log_i_.ptr<float>(y);
        const float* li_down = log_i_.ptr<float>(std::min(y + 1, H - 1));
        const float* r = chroma_r_.ptr<float>(y);
        const float* r_down = chroma_r_.ptr<float>(std::min(y + 1, H - 1));
        const float* g = chroma_g_.ptr<float>(y);
        const float* g_down = chroma_g_.ptr<float>(std::min(y + 1, H - 1));
        float* gx = gx_.ptr<float>(y);
        float* gy = gy_.ptr<float>(y);
        float* m = magnitude_.ptr<float>(y);
        for (int x = 0; x < W; ++x) {
            const int xr = std::min(x + 1, W - 1);
            float dx = li[xr] - li[x], dy = li_down[x] - li[x];
            total += std::abs(dx) + std::abs(dy);
            if (classify) {
                if (std::abs(r[xr] - r[x]) + std::abs(g[xr] - g[x]) < tau && std::abs(dx) < step) dx = 0;
                if (std::abs(r_down[x] - r[x]) + std::abs(g_down[x] - g[x]) < tau && std::abs(dy) < step) dy = 0;
            }
            gx[x] = dx;
            gy[x] = dy;
            m[x] = std::abs(dx) + std::abs(dy);
            kept += m[x];
        }
    }
    stats.reflectance_fraction = total > 0 ? kept / total : 0;
    return stats;
}

}  // namespace roomsense::algo
