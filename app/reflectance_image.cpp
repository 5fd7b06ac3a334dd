#include "app/reflectance_image.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace roomsense::app {

void reconstruct_reflectance(const cv::Mat& gx, const cv::Mat& gy, cv::Mat& out) {
    const int W = gx.cols, H = gx.rows;
    cv::Mat Gx, Gy;
    cv::dft(gx, Gx, cv::DFT_COMPLEX_OUTPUT);
    cv::dft(gy, Gy, cv::DFT_COMPLEX_OUTPUT);
    cv::Mat R(H, W, CV_32FC2);
    constexpr double kTwoPi = 6.283185307179586;
    for (int v = 0; v < H; ++v)
        for (int u = 0; u < W; ++u) {
            // Fx = e^{i 2 pi u / W} - 1, Fy = e^{i 2 pi v / H} - 1 (forward differences).
            const double ax = kTwoPi * u / W, ay = kTwoPi * v / H;
            const double fx_re = std::cos(ax) - 1, fx_im = std::sin(ax), fy_re = std::cos(ay) - 1, fy_im = std::sin(ay);
            const double denom = fx_re * fx_re + fx_im * fx_im + fy_re * fy_re + fy_im * fy_im;
            const cv::Vec2f gxv = Gx.at<cv::Vec2f>(v, u), gyv = Gy.at<cv::Vec2f>(v, u);
            cv::Vec2f r(0, 0);
            if (denom > 1e-12) {
                // conj(F) * G = (f_re - i f_im)(g_re + i g_im)
                const double re = fx_re * gxv[0] + fx_im * gxv[1] + fy_re * gyv[0] + fy_im * gyv[1];
                const double im = fx_re * gxv[1] - fx_im * gxv[0] + fy_re * gyv[1] - fy_im * gyv[0];
                r = cv::Vec2f(static_cast<float>(re / denom), static_cast<float>(im / denom));
            }
            R.at<cv::Vec2f>(v, u) = r;
        }
    cv::Mat log_r;
    cv::dft(R, log_r, cv::DFT_INVERSE | cv::DFT_SCALE | cv::DFT_REAL_OUTPUT);
    std::vector<float> values(log_r.begin<float>(), log_r.end<float>());
    std::sort(values.begin(), values.end());
    const float lo = values[values.size() / 100], hi = values[values.size() * 99 / 100];
    log_r.convertTo(out, CV_8U, 255.0 / std::max(1e-6f, hi - lo), -255.0 * lo / std::max(1e-6f, hi - lo));
}

}  // namespace roomsense::app
