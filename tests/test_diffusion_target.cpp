// Issue 5 on real data: the diffusion on Middlebury, (1) filling the truth with most of it removed
// (region map from the truth's own discontinuities), (2) in the product's pipeline against StereoSGBM.
#include "algo/core/arena.hpp"
#include "algo/dense/diffusion.hpp"
#include "algo/dense/edge_regions.hpp"
#include "app/config.hpp"
#include "tests/support/disparity_scores.hpp"
#include "tests/support/middlebury.hpp"
#include "tests/support/test_support.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

using roomsense::algo::Arena;
using roomsense::testing::data_dir;

namespace {

const roomsense::app::Config& defaults() {
    static const roomsense::app::Config cfg = roomsense::app::ConfigStore().typed();
    return cfg;
}

double mean_squared_error(const cv::Mat& dense, const cv::Mat& gt) {
    double sum = 0;
    int n = 0;
    for (int y = 0; y < gt.rows; ++y)
        for (int x = 0; x < gt.cols; ++x) {
            const float g = gt.at<float>(y, x), d = dense.at<float>(y, x);
            if (g <= 0 || d <= 0) continue;
            sum += (d - g) * (d - g);
            ++n;
        }
    return sum / std::max(n, 1);
}

}  // namespace

TEST(DiffusionTarget, NinetyPercentOfTheTruthRemovedComesBack) {
    REQUIRE_SHARED_DATA();
    for (const char* name : {"tsukuba", "venus"}) {
        roomsense::testing::MiddleburyPair p;
        ASSERT_TRUE(roomsense::testing::load_middlebury(data_dir() / "middlebury" / name, p)) << name;
        cv::Mat gt, gt_s16, regions(p.gt16.size(), CV_16UC1);
        p.gt16.convertTo(gt, CV_32F, 1.0 / 16.0);
        p.gt16.convertTo(gt_s16, CV_16S);
        Arena arena(64u << 20, "test");
        roomsense::algo::EdgeRegionsConfig rc;
        rc.gradient_threshold = 2041;  // the truth's depth edges only
        roomsense::algo::EdgeRegions(rc, gt.size(), arena).run(p.left_gray, gt_s16, regions);
        // 90 % removed at random; sigma 1 px of noise on what is left for the filtering comparison.
        std::mt19937 rng(3);
        std::uniform_real_distribution<double> u(0, 1);
        std::normal_distribution<double> noise(0, 1.0);
        cv::Mat sparse(gt.size(), CV_32FC1, cv::Scalar(0)), noisy(gt.size(), CV_32FC1, cv::Scalar(0));
        for (int y = 0; y < gt.rows; ++y)
            for (int x = 0; x < gt.cols; ++x)
                if (gt.at<float>(y, x) > 0 && u(rng) < 0.1) {
                    sparse.at<float>(y, x) = gt.at<float>(y, x);
                    noisy.at<float>(y, x) = std::max(0.01f, gt.at<float>(y, x) + static_cast<float>(noise(rng)));
                }
        auto est_cfg = defaults().diffusion;
        auto filt_cfg = est_cfg;
        filt_cfg.filtering = true;
        roomsense::algo::Diffusion estimation(est_cfg, gt.size(), arena), filtering(filt_cfg, gt.size(), arena);
        cv::Mat dense(gt.size(), CV_32FC1);
        const auto st = estimation.run(sparse, regions, dense);
        const double clean = mean_squared_error(dense, gt);
        EXPECT_TRUE(st.converged) << name;
        EXPECT_GT(st.solved_pixels, 0.99 * cv::countNonZero(gt > 0)) << name;
        estimation.run(noisy, regions, dense);
        const double est = mean_squared_error(dense, gt);
        filtering.run(noisy, regions, dense);
        const double filt = mean_squared_error(dense, gt);
        std::printf(
            "[ measured ] %-8s 90 %% removed: MSE %.3f px^2; noisy (sigma 1 px): estimation %.3f, filtering %.3f\n",
            name, clean, est, filt);
        EXPECT_LT(clean, 0.5) << name;
        EXPECT_LT(filt, est) << name << ": filtering must remove noise estimation keeps";
        EXPECT_LT(est, 1.0) << name << ": estimation keeps the samples' noise (1 px^2) only where they are";
    }
}

TEST(DiffusionTarget, DenseDepthIsWithinTwoPixelsOnMorePixelsThanSgbm) {
    // bad-2 with pixels without an estimate counted as bad (non-occluded mask), the region map from the
    // 2D segmentation joined with the depth edges. teddy is the close one (13.4 % vs SGBM's 13.8 %).
    REQUIRE_SHARED_DATA();
    for (const char* name : {"tsukuba", "venus", "teddy", "cones"}) {
        roomsense::testing::MiddleburyPair p;
        ASSERT_TRUE(roomsense::testing::load_middlebury(data_dir() / "middlebury" / name, p)) << name;
        roomsense::testing::PipelineRun run;
        roomsense::testing::run_pipeline(defaults(), p, run);
        ASSERT_TRUE(run.result->diffused);
        // The reported wall-like share is the mask's (the pipeline takes it from the candidates' areas).
        EXPECT_DOUBLE_EQ(run.result->wall_fraction, static_cast<double>(cv::countNonZero(run.result->wall_mask)) /
                                                        static_cast<double>(run.result->wall_mask.total()))
            << name;
        const auto dense = roomsense::testing::score_disparity(roomsense::testing::to_x16(run.result->disparity_dense),
                                                               p.gt16, p.nonocc);
        const auto sgbm = roomsense::testing::score_disparity(
            roomsense::testing::sgbm_sample_disparity(p.left_gray, p.right_gray, defaults().stereo.num_disparities),
            p.gt16, p.nonocc);
        std::printf(
            "[ measured ] %-8s dense bad2 (missing = bad) %.2f %% density %.1f %% | SGBM %.2f %% density %.1f %%\n",
            name, dense.bad2_all, dense.density, sgbm.bad2_all, sgbm.density);
        EXPECT_LT(dense.bad2_all, sgbm.bad2_all) << name;
    }
}
