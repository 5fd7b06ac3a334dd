#include "algo/image/reflectance.hpp"
#include "algo/core/simd.hpp"

#include <opencv2/core/hal/intrin.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace roomsense::algo {

ReflectanceGradients::ReflectanceGradients(const ReflectanceConfig& cfg, cv::Size size, Arena& arena)
    : cfg_(cfg), size_(size) {
    check_keys(cfg, "reflectance");
    const auto padded = static_cast<std::size_t>((size.width + 2) * (size.height + 2));
    plane_b_ = arena.scratch_array<float>(padded, "reflectance");
    plane_g_ = arena.scratch_array<float>(padded, "reflectance");
    plane_r_ = arena.scratch_array<float>(padded, "reflectance");
    plane_sum_ = arena.scratch_array<std::uint16_t>(padded, "reflectance");
    pair_rows_ = arena.scratch_array<float>(8 * static_cast<std::size_t>(size.width + 2), "reflectance");
    filtered_rows_ = arena.scratch_array<float>(3 * static_cast<std::size_t>(size.width + 2), "reflectance");
    row_all_ = arena.scratch_array<float>(static_cast<std::size_t>(size.width), "reflectance");
    row_kept_ = arena.scratch_array<float>(static_cast<std::size_t>(size.width), "reflectance");
    inverse_row_ = arena.scratch_array<float>(static_cast<std::size_t>(size.width + 2), "reflectance");
    gray_ = arena.mat(size, CV_8UC1, "reflectance");
    log_i_ = arena.scratch_mat(size, CV_32FC1, "reflectance");
    chroma_r_ = arena.mat(size, CV_32FC1, "reflectance");
    chroma_g_ = arena.mat(size, CV_32FC1, "reflectance");
    gx_ = arena.mat(size, CV_32FC1, "reflectance");
    gy_ = arena.mat(size, CV_32FC1, "reflectance");
    // Range kernel on the summed channel difference d (0..765), as a mean grey difference d / 3.
    const double s = cfg.bilateral_sigma_grey;
    for (int d = 0; d < 766; ++d) {
        const double range = std::exp(-0.5 * (d / 3.0) * (d / 3.0) / (s * s));
        near_weight_[d] = static_cast<float>(0.6065 * range);
        diagonal_weight_[d] = static_cast<float>(0.3679 * range);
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
    // The channels as float planes and their sum B + G + R (0..765), with a one-pixel frame that
    // replicates the image border: every pixel has its 8 neighbours.
    const int P = W + 2;
    for (int Y = 0; Y < H + 2; ++Y) {
        const std::uint8_t* in = left.ptr<std::uint8_t>(std::clamp(Y - 1, 0, H - 1));
        float* pb = plane_b_ + Y * P;
        float* pg = plane_g_ + Y * P;
        float* pr = plane_r_ + Y * P;
        std::uint16_t* ps = plane_sum_ + Y * P;
        for (int X = 0; X < P; ++X) {
            const int x = std::clamp(X - 1, 0, W - 1);
            const std::uint8_t* c = in + (colour ? 3 * x : x);
            const int b = c[0], g = c[colour ? 1 : 0], r = c[colour ? 2 : 0];
            pb[X] = static_cast<float>(b), pg[X] = static_cast<float>(g), pr[X] = static_cast<float>(r);
            ps[X] = static_cast<std::uint16_t>(b + g + r);
        }
    }
    // 3x3 bilateral filter (spatial weights 1, 0.61, 0.37 for distance 0, 1, sqrt 2: sigma 1 px). A
    // pair's weight depends on the pair only (|difference of the sums|), so each is looked up once, for
    // the pairs a pixel forms with its right neighbour and the three below it; a row of those and the
    // row before it give each pixel its 8 weights, and the sums over the taps run along the row.
    auto pair_weights = [&](int Y, float* const* out) {
        const std::uint16_t* s0 = plane_sum_ + Y * P;
        const std::uint16_t* s1 = s0 + P;
        float* right = out[0];
        float* down = out[1];
        float* down_right = out[2];
        float* down_left = out[3];
        for (int X = 0; X < P; ++X) {
            const int c = s0[X];
            down[X] = near_weight_[std::abs(s1[X] - c)];
            if (X + 1 < P)
                right[X] = near_weight_[std::abs(s0[X + 1] - c)],
                down_right[X] = diagonal_weight_[std::abs(s1[X + 1] - c)];
            if (X > 0) down_left[X] = diagonal_weight_[std::abs(s1[X - 1] - c)];
        }
    };
    float* weights[2][4] = {{pair_rows_, pair_rows_ + P, pair_rows_ + 2 * P, pair_rows_ + 3 * P},
                            {pair_rows_ + 4 * P, pair_rows_ + 5 * P, pair_rows_ + 6 * P, pair_rows_ + 7 * P}};
    if (cfg_.bilateral) pair_weights(0, weights[0]);
    for (int y = 0; y < H; ++y) {
        const int Y = y + 1;
        float* const* above = weights[y % 2];
        float* const* here = weights[(y + 1) % 2];
        if (cfg_.bilateral) pair_weights(Y, here);
        auto* grey = gray_.ptr<std::uint8_t>(y);
        float* log_i = log_i_.ptr<float>(y);
        float* chroma_r = chroma_r_.ptr<float>(y);
        float* chroma_g = chroma_g_.ptr<float>(y);
        float* filtered[3] = {filtered_rows_, filtered_rows_ + P, filtered_rows_ + 2 * P};
        const float* planes[3] = {plane_b_, plane_g_, plane_r_};
        if (!cfg_.bilateral) {
            for (int ch = 0; ch < 3; ++ch) std::copy_n(planes[ch] + Y * P + 1, W, filtered[ch] + 1);
        } else {
            const float* w_right = here[0];
            const float* w_down = here[1];
            const float* w_down_right = here[2];
            const float* w_down_left = here[3];
            const float* w_up = above[1];
            const float* w_up_left = above[2];   // the pair (Y - 1, X - 1) - (Y, X)
            const float* w_up_right = above[3];  // the pair (Y - 1, X + 1) - (Y, X)
            float* inverse = inverse_row_;
            for (int X = 1; X <= W; ++X)
                inverse[X] = 1.0f / (1.0f + w_right[X - 1] + w_right[X] + w_up[X] + w_down[X] + w_up_left[X - 1] +
                                     w_up_right[X + 1] + w_down_left[X] + w_down_right[X]);
            for (int ch = 0; ch < 3; ++ch) {
                const float* c = planes[ch] + Y * P;
                const float* u = c - P;
                const float* d = c + P;
                float* out = filtered[ch];
                int X = 1;
#if ROOMSENSE_SIMD128
                auto at = [](const float* row, int i) { return cv::v_load(row + i); };
                for (; X + 4 <= W + 1; X += 4) {
                    const cv::v_float32x4 acc = at(c, X) + at(w_right, X - 1) * at(c, X - 1) +
                                                at(w_right, X) * at(c, X + 1) + at(w_up, X) * at(u, X) +
                                                at(w_down, X) * at(d, X) + at(w_up_left, X - 1) * at(u, X - 1) +
                                                at(w_up_right, X + 1) * at(u, X + 1) +
                                                at(w_down_left, X) * at(d, X - 1) + at(w_down_right, X) * at(d, X + 1);
                    cv::v_store(out + X, acc * at(inverse, X));
                }
#endif
                for (; X <= W; ++X) {
                    const float acc = c[X] + w_right[X - 1] * c[X - 1] + w_right[X] * c[X + 1] + w_up[X] * u[X] +
                                      w_down[X] * d[X] + w_up_left[X - 1] * u[X - 1] + w_up_right[X + 1] * u[X + 1] +
                                      w_down_left[X] * d[X - 1] + w_down_right[X] * d[X + 1];
                    out[X] = acc * inverse[X];
                }
            }
        }
        int x = 0;
#if ROOMSENSE_SIMD128
        // The same as below, 4 pixels at a time (the log a table look-up per pixel).
        const cv::v_float32x4 half = cv::v_setall_f32(0.5f), one = cv::v_setall_f32(1.0f),
                              three = cv::v_setall_f32(3.0f);
        for (; x + 4 <= W; x += 4) {
            const cv::v_int32x4 b = cv::v_trunc(cv::v_load(filtered[0] + x + 1) + half),
                                g = cv::v_trunc(cv::v_load(filtered[1] + x + 1) + half),
                                r = cv::v_trunc(cv::v_load(filtered[2] + x + 1) + half);
            const cv::v_int32x4 sum = b + g + r;
            alignas(16) std::int32_t sums[4];
            cv::v_store_aligned(sums, sum);
            for (int k = 0; k < 4; ++k) {
                grey[x + k] = static_cast<std::uint8_t>((sums[k] + 1) / 3);
                log_i[x + k] = log_table_[sums[k]];
            }
            const cv::v_float32x4 inv_sum = v_div_exact(one, cv::v_cvt_f32(sum) + three);
            cv::v_store(chroma_r + x, (cv::v_cvt_f32(r) + one) * inv_sum);
            cv::v_store(chroma_g + x, (cv::v_cvt_f32(g) + one) * inv_sum);
        }
#endif
        for (; x < W; ++x) {
            const int b = static_cast<int>(filtered[0][x + 1] + 0.5f), g = static_cast<int>(filtered[1][x + 1] + 0.5f),
                      r = static_cast<int>(filtered[2][x + 1] + 0.5f);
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
        float* m = row_kept_;
        const int y_up = std::max(y - 1, 0), y_down2 = std::min(y + 2, H - 1);
        const float* li_up = log_i_.ptr<float>(y_up);
        const float* li_down2 = log_i_.ptr<float>(y_down2);
        const float* r_up = chroma_r_.ptr<float>(y_up);
        const float* r_down2 = chroma_r_.ptr<float>(y_down2);
        const float* g_up = chroma_g_.ptr<float>(y_up);
        const float* g_down2 = chroma_g_.ptr<float>(y_down2);
        float* all = row_all_;
        // One pixel; xl, xr, xr2: x - 1, x + 1, x + 2, clamped to the row. Branch-free, so that the
        // interior (no clamping) runs 4 or 8 pixels at a time.
        auto one = [&](int x, int xl, int xr, int xr2) {
            float dx = li[xr] - li[x], dy = li_down[x] - li[x];
            all[x] = std::abs(dx) + std::abs(dy);
            if (classify) {
                // Also across the three pixels around the step: an antialiased or slightly blurred
                // boundary spreads its change over two pixels.
                const float chroma_x = std::max(std::abs(r[xr] - r[x]) + std::abs(g[xr] - g[x]),
                                                std::abs(r[xr2] - r[xl]) + std::abs(g[xr2] - g[xl]));
                const float step_x = std::max(std::abs(dx), std::abs(li[xr2] - li[xl]));
                const float chroma_y = std::max(std::abs(r_down[x] - r[x]) + std::abs(g_down[x] - g[x]),
                                                std::abs(r_down2[x] - r_up[x]) + std::abs(g_down2[x] - g_up[x]));
                const float step_y = std::max(std::abs(dy), std::abs(li_down2[x] - li_up[x]));
                dx = chroma_x < tau && step_x < step ? 0.0f : dx;
                dy = chroma_y < tau && step_y < step ? 0.0f : dy;
            }
            gx[x] = dx;
            gy[x] = dy;
            m[x] = std::abs(dx) + std::abs(dy);
        };
        auto clamped = [&](int x) { one(x, std::max(x - 1, 0), std::min(x + 1, W - 1), std::min(x + 2, W - 1)); };
        clamped(0);
        int x = 1;
#if ROOMSENSE_SIMD128
        if (classify) {
            // The same as one(), 4 pixels at a time.
            const cv::v_float32x4 tau4 = cv::v_setall_f32(tau), step4 = cv::v_setall_f32(step);
            auto d = [](const float* a, const float* b, int i) {
                return cv::v_abs(cv::v_load(a + i) - cv::v_load(b + i));
            };
            for (; x + 6 <= W; x += 4) {
                const cv::v_float32x4 here = cv::v_load(li + x);
                const cv::v_float32x4 dx = cv::v_load(li + x + 1) - here, dy = cv::v_load(li_down + x) - here;
                cv::v_store(all + x, cv::v_abs(dx) + cv::v_abs(dy));
                const cv::v_float32x4 chroma_x =
                    cv::v_max(d(r + 1, r, x) + d(g + 1, g, x), d(r + 2, r - 1, x) + d(g + 2, g - 1, x));
                const cv::v_float32x4 step_x = cv::v_max(cv::v_abs(dx), d(li + 2, li - 1, x));
                const cv::v_float32x4 chroma_y =
                    cv::v_max(d(r_down, r, x) + d(g_down, g, x), d(r_down2, r_up, x) + d(g_down2, g_up, x));
                const cv::v_float32x4 step_y = cv::v_max(cv::v_abs(dy), d(li_down2, li_up, x));
                const cv::v_float32x4 kept_x =
                    cv::v_reinterpret_as_f32(~cv::v_reinterpret_as_u32((chroma_x < tau4) & (step_x < step4))) & dx;
                const cv::v_float32x4 kept_y =
                    cv::v_reinterpret_as_f32(~cv::v_reinterpret_as_u32((chroma_y < tau4) & (step_y < step4))) & dy;
                cv::v_store(gx + x, kept_x);
                cv::v_store(gy + x, kept_y);
                cv::v_store(m + x, cv::v_abs(kept_x) + cv::v_abs(kept_y));
            }
        }
#endif
        for (; x + 2 < W; ++x) one(x, x - 1, x + 1, x + 2);
        for (; x < W; ++x) clamped(x);
        // The row's sums in 8 partial sums (one float sum would wait on itself every pixel).
        float total8[8] = {}, kept8[8] = {};
        x = 0;
        for (; x + 8 <= W; x += 8)
            for (int k = 0; k < 8; ++k) total8[k] += all[x + k], kept8[k] += m[x + k];
        for (; x < W; ++x) total8[0] += all[x], kept8[0] += m[x];
        for (int k = 0; k < 8; ++k) total += total8[k], kept += kept8[k];
    }
    stats.reflectance_fraction = total > 0 ? kept / total : 0;
    return stats;
}

}  // namespace roomsense::algo
