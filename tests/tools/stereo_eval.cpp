// roomsense_stereo_eval: the depth stages on real pairs with ground truth (Middlebury), beside
// StereoSGBM. usage: roomsense_stereo_eval MIDDLEBURY_DIR [--macro-threshold T] [--core-threshold T]
#include "algo/arena.hpp"
#include "algo/hysteresis_filter.hpp"
#include "algo/stereo_matcher.hpp"

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <cstdlib>
#include <string>

using namespace roomsense::algo;

struct Score {
    double bad1_kept = 0, bad2_kept = 0, density = 0;
};

Score score(const cv::Mat& disp, const cv::Mat& gt, const cv::Mat& mask) {
    int n = 0, kept = 0, bad1 = 0, bad2 = 0;
    for (int y = 0; y < gt.rows; ++y)
        for (int x = 0; x < gt.cols; ++x) {
            if (mask.at<std::uint8_t>(y, x) != 255 || gt.at<std::uint16_t>(y, x) == 0) continue;
            ++n;
            const int d = disp.at<std::int16_t>(y, x);
            if (d <= 0) continue;
            ++kept;
            const double e = std::abs(d / 16.0 - gt.at<std::uint16_t>(y, x) / 16.0);
            bad1 += e > 1;
            bad2 += e > 2;
        }
    return {100.0 * bad1 / std::max(kept, 1), 100.0 * bad2 / std::max(kept, 1), 100.0 * kept / std::max(n, 1)};
}

int main(int argc, char** argv) {
    cv::setNumThreads(0);
    if (argc < 2) {
        std::fprintf(stderr, "usage: roomsense_stereo_eval MIDDLEBURY_DIR [options]\n");
        return 2;
    }
    HysteresisConfig hc;
    StereoMatcherConfig mc;
    for (int i = 2; i + 1 < argc; i += 2) {
        const std::string k = argv[i];
        const double v = std::atof(argv[i + 1]);
        if (k == "--macro-threshold") hc.macro_threshold = v;
        else if (k == "--core-threshold") hc.core_threshold = v;
        else if (k == "--limit") hc.neighbour_limit_px = v;
        else if (k == "--region") hc.min_region_fraction = v;
        else if (k == "--reconstruct") hc.reconstruct = v != 0;
        else if (k == "--block") mc.block_size = static_cast<int>(v);
        else if (k == "--uniqueness") mc.uniqueness_ratio = static_cast<int>(v);
        else if (k == "--lr") mc.left_right_max_diff_px = v;
        else if (k == "--guard") mc.discontinuity_guard_px = static_cast<int>(v);
        else if (k == "--reach") mc.discontinuity_reach_px = static_cast<int>(v);
    }
    for (const char* name : {"tsukuba", "venus", "teddy", "cones"}) {
        const std::string dir = std::string(argv[1]) + "/" + name + "/";
        const cv::Mat left = cv::imread(dir + "left.png", cv::IMREAD_GRAYSCALE), right = cv::imread(dir + "right.png", cv::IMREAD_GRAYSCALE);
        const cv::Mat gt = cv::imread(dir + "gt_disparity.png", cv::IMREAD_UNCHANGED), mask = cv::imread(dir + "mask_nonocc.png", cv::IMREAD_GRAYSCALE);
        Arena arena(64 << 20, "eval");
        StereoMatcher ours(mc, left.size(), arena);
        StereoMatcherConfig sc = mc;
        sc.algorithm = "sgbm";
        sc.block_size = 3;
        sc.uniqueness_ratio = 10;
        sc.left_right_check = false;
        sc.discontinuity_guard_px = 0;
        StereoMatcher sgbm(sc, left.size(), arena);
        HysteresisFilter filter(hc, left.size(), arena);
        cv::Mat disp(left.size(), CV_16SC1), conf(left.size(), CV_8UC1), filtered(left.size(), CV_16SC1), sg(left.size(), CV_16SC1), sconf(left.size(), CV_8UC1);
        ours.compute(left, right, disp, conf);
        const auto st = filter.run(disp, conf, filtered);
        sgbm.compute(left, right, sg, sconf);
        const Score r = score(disp, gt, mask), f = score(filtered, gt, mask), s = score(sg, gt, mask);
        std::printf("%-8s raw bad2 %5.2f%% dens %5.1f%% | filtered bad1 %5.2f bad2 %5.2f%% dens %5.1f%% (it %d, noise %d..%d, restored %d) | SGBM bad1 %5.2f bad2 %5.2f%% dens %5.1f%% | dens ratio %.2f %s\n",
                    name, r.bad2_kept, r.density, f.bad1_kept, f.bad2_kept, f.density, st.iterations, st.noise_first, st.noise_last, st.restored_pixels, s.bad1_kept, s.bad2_kept, s.density,
                    f.density / s.density, f.bad2_kept <= s.bad2_kept && f.density >= 0.5 * s.density ? "OK" : "short");
    }
}
