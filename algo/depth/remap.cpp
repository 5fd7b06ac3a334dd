#include "algo/depth/remap.hpp"

#include <cstdint>

namespace roomsense::algo {
namespace {

constexpr int kTableBits = 5;  // cv::INTER_BITS: 32 sub-pixel steps per axis
constexpr int kTableSize = 1 << kTableBits;
constexpr int kWeightBits = 2 * kTableBits;

template <int Channels>
void remap_rows(const cv::Mat& src, cv::Mat& dst, const cv::Mat& map_xy, const cv::Mat& map_frac) {
    const int src_w = src.cols, src_h = src.rows;
    const std::size_t src_step = src.step[0];
    const std::uint8_t* src_data = src.data;
    for (int y = 0; y < dst.rows; ++y) {
        const std::int16_t* xy = map_xy.ptr<std::int16_t>(y);
        const std::uint16_t* frac = map_frac.ptr<std::uint16_t>(y);
        std::uint8_t* out = dst.ptr<std::uint8_t>(y);
        for (int x = 0; x < dst.cols; ++x, out += Channels) {
            const int sx = xy[2 * x], sy = xy[2 * x + 1];
            const int ax = frac[x] & (kTableSize - 1), ay = frac[x] >> kTableBits;
            const int w00 = (kTableSize - ax) * (kTableSize - ay), w01 = ax * (kTableSize - ay);
            const int w10 = (kTableSize - ax) * ay, w11 = ax * ay;
            if (static_cast<unsigned>(sx) < static_cast<unsigned>(src_w - 1) &&
                static_cast<unsigned>(sy) < static_cast<unsigned>(src_h - 1)) {
                const std::uint8_t* p0 = src_data + static_cast<std::size_t>(sy) * src_step + sx * Channels;
                const std::uint8_t* p1 = p0 + src_step;
                for (int c = 0; c < Channels; ++c) {
                    const int v = w00 * p0[c] + w01 * p0[c + Channels] + w10 * p1[c] + w11 * p1[c + Channels];
                    out[c] = static_cast<std::uint8_t>((v + (1 << (kWeightBits - 1))) >> kWeightBits);
                }
            } else {
                // Border: neighbours outside the image count as 0.
                auto at = [&](int px, int py, int c) -> int {
                    if (px < 0 || py < 0 || px >= src_w || py >= src_h) return 0;
                    return src_data[static_cast<std::size_t>(py) * src_step + px * Channels + c];
                };
                for (int c = 0; c < Channels; ++c) {
                    const int v = w00 * at(sx, sy, c) + w01 * at(sx + 1, sy, c) + w10 * at(sx, sy + 1, c) +
                                  w11 * at(sx + 1, sy + 1, c);
                    out[c] = static_cast<std::uint8_t>((v + (1 << (kWeightBits - 1))) >> kWeightBits);
                }
            }
        }
    }
}

}  // namespace

void remap_bilinear_fixed(const cv::Mat& src, cv::Mat& dst, const cv::Mat& map_xy, const cv::Mat& map_frac) {
    CV_Assert(map_xy.type() == CV_16SC2 && map_frac.type() == CV_16UC1 && map_xy.size() == map_frac.size());
    CV_Assert(dst.size() == map_xy.size() && dst.type() == src.type());
    if (src.type() == CV_8UC1) {
        remap_rows<1>(src, dst, map_xy, map_frac);
    } else {
        CV_Assert(src.type() == CV_8UC3);
        remap_rows<3>(src, dst, map_xy, map_frac);
    }
}

}  // namespace roomsense::algo
