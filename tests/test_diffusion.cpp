// Piecewise isotropic diffusion (seed 000) against answers known in advance and a direct sparse solve.
#include "algo/core/arena.hpp"
#include "algo/dense/diffusion.hpp"

#include <gtest/gtest.h>
#include <Eigen/Sparse>

#include <algorithm>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

using roomsense::algo::Arena;
using roomsense::algo::Diffusion;
using roomsense::algo::DiffusionConfig;

namespace {

double plane(int x, int y) { return 10.0 + 0.05 * x + 0.02 * y; }

// Sparse samples of `truth` at `density`, plus a block hole.
cv::Mat sample(const cv::Mat& truth, double density, cv::Rect hole, std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    cv::Mat s(truth.size(), CV_32FC1, cv::Scalar(0));
    for (int y = 0; y < truth.rows; ++y)
        for (int x = 0; x < truth.cols; ++x)
            if (u(rng) < density && !hole.contains({x, y})) s.at<float>(y, x) = truth.at<float>(y, x);
    return s;
}

cv::Mat plane_image(cv::Size size) {
    cv::Mat t(size, CV_32FC1);
    for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x) t.at<float>(y, x) = static_cast<float>(plane(x, y));
    return t;
}

}  // namespace

TEST(Diffusion, PlaneWithHolesBecomesThePlane) {
    const cv::Size size(160, 120);
    const cv::Mat truth = plane_image(size);
    const cv::Mat sparse = sample(truth, 0.1, cv::Rect(60, 40, 40, 30), 1);
    const cv::Mat regions(size, CV_16UC1, cv::Scalar(1));
    Arena arena(32u << 20, "test");
    Diffusion diffusion(DiffusionConfig{}, size, arena);
    cv::Mat dense(size, CV_32FC1);
    const auto stats = diffusion.run(sparse, regions, dense);
    EXPECT_EQ(stats.solved_pixels, size.area());
    std::vector<double> err;
    for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x) err.push_back(std::abs(dense.at<float>(y, x) - truth.at<float>(y, x)));
    std::sort(err.begin(), err.end());
    EXPECT_LT(err[err.size() / 2], 0.05) << "median error (px)";
    EXPECT_LT(err.back(), 0.6) << "max error (px)";
    EXPECT_LE(stats.max_residual_px, 0.05);
}

TEST(Diffusion, RegionsSeparatedByTheMaskNeverMix) {
    // A depth step along a region border: each side diffuses its own value only.
    const cv::Size size(120, 80);
    cv::Mat truth(size, CV_32FC1), regions(size, CV_16UC1);
    for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x) {
            const bool left = x < 50;
            truth.at<float>(y, x) = left ? 10.0f : 30.0f;
            regions.at<std::uint16_t>(y, x) = left ? 1 : 2;
        }
    const cv::Mat sparse = sample(truth, 0.05, cv::Rect(), 2);
    Arena arena(32u << 20, "test");
    Diffusion diffusion(DiffusionConfig{}, size, arena);
    cv::Mat dense(size, CV_32FC1);
    diffusion.run(sparse, regions, dense);
    double worst = 0;
    for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x)
            worst = std::max(worst, static_cast<double>(std::abs(dense.at<float>(y, x) - truth.at<float>(y, x))));
    EXPECT_LT(worst, 0.02) << "the step must survive exactly at the border";
}

TEST(Diffusion, RegionWithoutAKnownPixelGetsNoEstimate) {
    const cv::Size size(40, 30);
    cv::Mat regions(size, CV_16UC1, cv::Scalar(1)), sparse(size, CV_32FC1, cv::Scalar(0));
    regions(cv::Rect(20, 0, 20, 30)).setTo(2);
    sparse.at<float>(5, 5) = 12.0f;
    Arena arena(8u << 20, "test");
    DiffusionConfig cfg;
    cfg.abs_err_tol_px = 1e-6;  // to convergence: a single source makes the whole region its value
    cfg.max_iterations = 5000;
    Diffusion diffusion(cfg, size, arena);
    cv::Mat dense(size, CV_32FC1);
    const auto stats = diffusion.run(sparse, regions, dense);
    EXPECT_EQ(stats.solved_pixels, 20 * 30);
    EXPECT_FLOAT_EQ(dense.at<float>(10, 30), 0.0f);
    EXPECT_NEAR(dense.at<float>(25, 15), 12.0f, 1e-3);
}

class DiffusionBlocks : public ::testing::TestWithParam<std::tuple<int, int>> {};

TEST_P(DiffusionBlocks, EqualsADirectSparseSolveOfTheSameSystem) {
    // The same steady state solved by Eigen's sparse LDLT: the iterative answer is within the tolerance,
    // whatever the block size (blocks couple through their fringes, so the answer must not depend on it)
    // and whether visits between the full ones solve the columns only.
    const cv::Size size(64, 48);
    cv::Mat truth(size, CV_32FC1), regions(size, CV_16UC1);
    std::mt19937 rng(4);
    for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x) {
            regions.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(x + y < 60 ? 1 : 2);
            truth.at<float>(y, x) = static_cast<float>(x + y < 60 ? 5 + 0.1 * x : 20 + 5 * std::sin(0.2 * y));
        }
    const cv::Mat sparse = sample(truth, 0.08, cv::Rect(10, 10, 15, 12), 5);
    Arena arena(16u << 20, "test");
    DiffusionConfig cfg;
    cfg.abs_err_tol_px = 1e-5;
    cfg.max_iterations = 5000;
    cfg.block_px = std::get<0>(GetParam());
    cfg.column_visits = std::get<1>(GetParam());
    Diffusion diffusion(cfg, size, arena);
    cv::Mat dense(size, CV_32FC1);
    const auto stats = diffusion.run(sparse, regions, dense);
    EXPECT_TRUE(stats.converged);
    EXPECT_LE(stats.max_residual_px, 1e-5);

    // Unknowns: every pixel without a known value (all are reachable here); known ones are Dirichlet.
    std::vector<int> index(static_cast<std::size_t>(size.area()), -1);
    int n = 0;
    for (int i = 0; i < size.area(); ++i)
        if (sparse.at<float>(i / size.width, i % size.width) <= 0) index[static_cast<std::size_t>(i)] = n++;
    std::vector<Eigen::Triplet<double>> t;
    Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
    for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x) {
            const int row = index[static_cast<std::size_t>(y * size.width + x)];
            if (row < 0) continue;
            double diag = 0;
            const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
            for (int k = 0; k < 4; ++k) {
                if (nx[k] < 0 || ny[k] < 0 || nx[k] >= size.width || ny[k] >= size.height) continue;
                if (regions.at<std::uint16_t>(ny[k], nx[k]) != regions.at<std::uint16_t>(y, x)) continue;
                diag += 1;
                const int col = index[static_cast<std::size_t>(ny[k] * size.width + nx[k])];
                if (col >= 0) t.emplace_back(row, col, -1.0);
                else
                    b[row] += sparse.at<float>(ny[k], nx[k]);
            }
            t.emplace_back(row, row, diag);
        }
    Eigen::SparseMatrix<double> A(n, n);
    A.setFromTriplets(t.begin(), t.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
    ASSERT_EQ(solver.info(), Eigen::Success);
    const Eigen::VectorXd u = solver.solve(b);
    double worst = 0;
    for (int i = 0; i < size.area(); ++i) {
        const int row = index[static_cast<std::size_t>(i)];
        if (row < 0) continue;
        worst = std::max(worst, std::abs(u[row] - dense.at<float>(i / size.width, i % size.width)));
    }
    EXPECT_LT(worst, 1e-3) << "largest difference to the direct solve (px)";
}

// Block sizes 8, 16, 32, 64: the 4-rows-at-once path; 4, 13: the scalar one. Column visits 0: every visit
// full; 2: the default.
INSTANTIATE_TEST_SUITE_P(BlockSizes, DiffusionBlocks,
                         ::testing::Combine(::testing::Values(4, 8, 13, 16, 32, 64), ::testing::Values(0, 2)));

TEST(Diffusion, BadSettingsAndInputsAreRejectedByName) {
    // Each bad value is refused at construction with the key it came from; a frame of the wrong size or
    // type is refused by run(), not read out of bounds.
    Arena arena(16u << 20, "test");
    auto message = [&](DiffusionConfig cfg, cv::Size size) {
        try {
            Diffusion d(cfg, size, arena);
        } catch (const std::invalid_argument& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    const cv::Size size(64, 48);
    DiffusionConfig c;
    c.levels = 0;
    EXPECT_NE(message(c, size).find("diffusion.levels"), std::string::npos);
    c = {};
    c.max_iterations = 0;
    EXPECT_NE(message(c, size).find("diffusion.max_iterations"), std::string::npos);
    c = {};
    c.column_visits = 17;
    EXPECT_NE(message(c, size).find("diffusion.column_visits"), std::string::npos);
    c = {};
    c.block_px = 3;
    EXPECT_NE(message(c, size).find("diffusion.block_px"), std::string::npos);
    c = {};
    c.abs_err_tol_px = 0;
    EXPECT_NE(message(c, size).find("diffusion.abs_err_tol_px"), std::string::npos);
    c = {};
    c.visit_change_factor = 0;
    EXPECT_NE(message(c, size).find("diffusion.visit_change_factor"), std::string::npos);
    c = {};
    c.coarse_tolerance_factor = 0.5;
    EXPECT_NE(message(c, size).find("diffusion.coarse_tolerance_factor"), std::string::npos);
    c = {};
    c.filtering = true;
    c.data_weight = 0;
    EXPECT_NE(message(c, size).find("diffusion.data_weight"), std::string::npos);
    c = {};
    c.min_disparity_px = -1;
    EXPECT_NE(message(c, size).find("diffusion.min_disparity_px"), std::string::npos);
    c = {};
    c.support_radius_px = 0;
    EXPECT_NE(message(c, size).find("diffusion.support_radius_px"), std::string::npos);
    c = {};
    c.support_change_px = 0;
    EXPECT_NE(message(c, size).find("diffusion.support_change_px"), std::string::npos);
    EXPECT_NE(message(DiffusionConfig{}, cv::Size(0, 10)).find("empty image size"), std::string::npos);
    EXPECT_TRUE(message(DiffusionConfig{}, size).empty());

    Diffusion diffusion(DiffusionConfig{}, size, arena);
    cv::Mat sparse(size, CV_32FC1, cv::Scalar(0)), regions(size, CV_16UC1, cv::Scalar(1)), dense(size, CV_32FC1);
    cv::Mat small(cv::Size(32, 24), CV_32FC1, cv::Scalar(0)), wrong_type(size, CV_8UC1, cv::Scalar(1));
    EXPECT_THROW(diffusion.run(small, regions, dense), std::invalid_argument);
    EXPECT_THROW(diffusion.run(sparse, wrong_type, dense), std::invalid_argument);
    EXPECT_NO_THROW(diffusion.run(sparse, regions, dense));
}

TEST(Diffusion, MemoryIsFixedPerPixelAndTheWorkingSetByTheBlock) {
    // Everything image-sized is an image of the level (inputs, values, the matrix); the scratch of a
    // block visit depends on block_px only. Four times the pixels -> at most four times the bytes.
    DiffusionConfig cfg;
    Arena small(64u << 20, "small"), large(64u << 20, "large");
    Diffusion a(cfg, cv::Size(320, 240), small), b(cfg, cv::Size(640, 480), large);
    const double per_pixel_small = static_cast<double>(small.used_bytes()) / (320 * 240);
    const double per_pixel_large = static_cast<double>(large.used_bytes()) / (640 * 480);
    EXPECT_LT(per_pixel_large, per_pixel_small * 1.01);
    std::printf("[ measured ] diffusion memory: %.1f bytes per pixel at 320x240, %.1f at 640x480\n", per_pixel_small,
                per_pixel_large);
    EXPECT_LT(per_pixel_small, 64.0) << "bytes per pixel, all levels";
}

TEST(Diffusion, ReportsWhenTheIterationCapStopsItShort) {
    const cv::Size size(96, 64);
    const cv::Mat truth = plane_image(size);
    const cv::Mat sparse = sample(truth, 0.01, cv::Rect(), 9);
    const cv::Mat regions(size, CV_16UC1, cv::Scalar(1));
    Arena arena(16u << 20, "test");
    DiffusionConfig cfg;
    cfg.levels = 1;
    cfg.max_iterations = 2;
    cfg.abs_err_tol_px = 1e-6;
    Diffusion diffusion(cfg, size, arena);
    cv::Mat dense(size, CV_32FC1);
    const auto stats = diffusion.run(sparse, regions, dense);
    EXPECT_FALSE(stats.converged);
    EXPECT_GT(stats.max_residual_px, 1e-6);
    EXPECT_EQ(stats.iterations, 2);
}

TEST(Diffusion, FilteringModeSmoothsTheKnownValuesToo) {
    const cv::Size size(100, 80);
    const cv::Mat truth = plane_image(size);
    cv::Mat noisy = sample(truth, 0.3, cv::Rect(), 6);
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0, 0.5);
    for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x)
            if (noisy.at<float>(y, x) > 0) noisy.at<float>(y, x) += static_cast<float>(noise(rng));
    const cv::Mat regions(size, CV_16UC1, cv::Scalar(1));
    Arena arena(16u << 20, "test");
    DiffusionConfig est, filt;
    filt.filtering = true;
    filt.data_weight = 0.5;
    Diffusion a(est, size, arena), b(filt, size, arena);
    cv::Mat da(size, CV_32FC1), db(size, CV_32FC1);
    a.run(noisy, regions, da);
    b.run(noisy, regions, db);
    double ea = 0, eb = 0;
    for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x) {
            ea += std::pow(da.at<float>(y, x) - truth.at<float>(y, x), 2);
            eb += std::pow(db.at<float>(y, x) - truth.at<float>(y, x), 2);
        }
    EXPECT_LT(eb, 0.5 * ea) << "filtering mode must remove much of the noise estimation mode keeps";
}

// Issue 14: dense depth far beyond the room. A floor sampled at ~20 px with a patch of matches at
// 0.6 px (a periodic texture matched one period off): under 1 px the matcher's sub-pixel fit leans on
// disparity 0, which never wins, so such samples are no samples; every dense value is then a mean of
// samples at or above the floor, and no depth lies beyond fx * B / 1 px.
TEST(Diffusion, SamplesUnderTheSearchFloorGiveNoDepthBeyondIt) {
    const cv::Size size(80, 60);
    cv::Mat sparse(size, CV_32FC1, cv::Scalar(0));
    const cv::Mat regions(size, CV_16UC1, cv::Scalar(1));
    for (int y = 2; y < size.height; y += 8)
        for (int x = 2; x < size.width; x += 8) sparse.at<float>(y, x) = static_cast<float>(18.0 + 0.05 * y);
    sparse(cv::Rect(36, 26, 6, 6)).setTo(0.6);
    Arena arena(16u << 20, "test");
    Diffusion diffusion(DiffusionConfig{}, size, arena);
    cv::Mat dense(size, CV_32FC1);
    const auto stats = diffusion.run(sparse, regions, dense);
    EXPECT_EQ(stats.solved_pixels, size.area());
    double lowest = 0, highest = 0;
    cv::minMaxLoc(dense, &lowest, &highest);
    EXPECT_GE(lowest, 18.0 - 1e-3)
        << "no dense disparity under the region's accepted samples (the 0.6 px patch is none)";
    EXPECT_LE(highest, 18.0 + 0.05 * 58 + 1e-3) << "nor over them";
    EXPECT_NEAR(dense.at<float>(28, 38), 18.0 + 0.05 * 28, 0.3) << "the patch is filled from the floor around it";
}

TEST(Diffusion, ASearchFloorOfZeroTakesEveryPositiveSample) {
    const cv::Size size(40, 30);
    cv::Mat sparse(size, CV_32FC1, cv::Scalar(0));
    const cv::Mat regions(size, CV_16UC1, cv::Scalar(1));
    sparse.at<float>(5, 5) = 20.0f;
    sparse.at<float>(20, 30) = 0.6f;
    Arena arena(8u << 20, "test");
    DiffusionConfig cfg;
    cfg.min_disparity_px = 0;
    Diffusion diffusion(cfg, size, arena);
    cv::Mat dense(size, CV_32FC1);
    diffusion.run(sparse, regions, dense);
    double lowest = 0;
    cv::minMaxLoc(dense, &lowest, nullptr);
    EXPECT_FLOAT_EQ(static_cast<float>(lowest), 0.6f);
}

// Issue 14: the confidence map says which dense pixels rest on a sample and which the solve guessed.
TEST(Diffusion, ConfidenceMarksSamplesSupportedAndGuessedPixels) {
    const cv::Size size(160, 40);
    cv::Mat sparse(size, CV_32FC1, cv::Scalar(0)), regions(size, CV_16UC1, cv::Scalar(1));
    regions(cv::Rect(60, 0, 50, 40)).setTo(2);
    regions(cv::Rect(110, 0, 50, 40)).setTo(3);
    // Region 1 (x 0..59): samples of 10 px in its first 3 columns only; far from them the region is filled
    // with 10 px all the same, but nothing measured it.
    sparse(cv::Rect(0, 0, 3, 40)).setTo(10.0);
    // Region 2 (x 60..109): 10 px at its left border, 20 px at its right one: the middle is a blend that
    // differs from either side by far more than a depth edge (regions.depth_jump_px, 1 px).
    sparse(cv::Rect(60, 0, 2, 40)).setTo(10.0);
    sparse(cv::Rect(108, 0, 2, 40)).setTo(20.0);
    // Region 3 (x 110..159): no sample.
    Arena arena(16u << 20, "test");
    DiffusionConfig cfg;
    cfg.abs_err_tol_px = 1e-5;
    cfg.max_iterations = 20000;
    Diffusion diffusion(cfg, size, arena);
    cv::Mat dense(size, CV_32FC1), confidence(size, CV_8UC1, cv::Scalar(7));
    const auto stats = diffusion.run(sparse, regions, dense, &confidence);
    auto c = [&](int x) { return static_cast<int>(confidence.at<std::uint8_t>(20, x)); };
    EXPECT_EQ(c(1), 255) << "a sample";
    EXPECT_EQ(c(61), 255);
    EXPECT_GT(c(3), c(10)) << "supported: falling with the distance to the nearest sample";
    EXPECT_GT(c(10), c(30));
    EXPECT_GT(c(30), 0);
    EXPECT_LE(c(3), 254);
    EXPECT_EQ(c(2 + 33), 0) << "33 px from the nearest sample (support_radius_px 32): guessed";
    EXPECT_NEAR(dense.at<float>(20, 50), 10.0f, 1e-3) << "guessed pixels are still filled";
    EXPECT_GT(c(62), 0) << "next to the 10 px samples";
    EXPECT_EQ(c(85), 0) << "a blend of 10 and 20 px: guessed, though within the radius";
    EXPECT_NEAR(dense.at<float>(20, 85), 15.0f, 0.3f);
    EXPECT_EQ(c(130), 0) << "no estimate";
    EXPECT_EQ(dense.at<float>(20, 130), 0.0f);
    EXPECT_EQ(stats.confident_pixels, cv::countNonZero(confidence));
    EXPECT_LT(stats.confident_pixels, stats.solved_pixels);
    // Deterministic, and the same whether or not the confidence is asked for.
    cv::Mat dense2(size, CV_32FC1), confidence2(size, CV_8UC1);
    diffusion.run(sparse, regions, dense2);
    diffusion.run(sparse, regions, dense2, &confidence2);
    EXPECT_EQ(cv::norm(dense, dense2, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(confidence, confidence2, cv::NORM_INF), 0.0);
    cv::Mat wrong(size, CV_16UC1);
    EXPECT_THROW(diffusion.run(sparse, regions, dense, &wrong), std::invalid_argument);
}
