// The region map the diffusion keeps to until the 2D segmentation exists: depth steps and strong
// image edges split regions, border pixels join a neighbouring region, labels are deterministic.
#include "algo/core/arena.hpp"
#include "algo/dense/edge_regions.hpp"

#include <gtest/gtest.h>

using roomsense::algo::Arena;
using roomsense::algo::EdgeRegions;
using roomsense::algo::EdgeRegionsConfig;

namespace {

struct Scene {
    cv::Mat gray, disparity;
};

// A flat grey image (no image edges) whose left and right halves lie at different depths.
Scene depth_step(cv::Size size, int step_x) {
    Scene s{cv::Mat(size, CV_8UC1, cv::Scalar(120)), cv::Mat(size, CV_16SC1, cv::Scalar(0))};
    for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x)
            if ((x + y) % 3 == 0)
                s.disparity.at<std::int16_t>(y, x) = static_cast<std::int16_t>(x < step_x ? 20 * 16 : 35 * 16);
    // Pairs of valid neighbours across the step, so that the step is seen.
    for (int y = 0; y < size.height; ++y) {
        s.disparity.at<std::int16_t>(y, step_x - 1) = 20 * 16;
        s.disparity.at<std::int16_t>(y, step_x) = 35 * 16;
    }
    return s;
}

}  // namespace

TEST(EdgeRegions, ADepthStepSplitsRegionsWhereTheImageShowsNoEdge) {
    const cv::Size size(80, 60);
    const Scene s = depth_step(size, 40);
    Arena arena(8u << 20, "test");
    EdgeRegions regions_of(EdgeRegionsConfig{}, size, arena);
    cv::Mat regions(size, CV_16UC1);
    const auto stats = regions_of.run(s.gray, s.disparity, regions);
    EXPECT_EQ(stats.unlabelled, 0);
    const auto left = regions.at<std::uint16_t>(30, 10), right = regions.at<std::uint16_t>(30, 70);
    EXPECT_NE(left, 0);
    EXPECT_NE(right, 0);
    EXPECT_NE(left, right) << "the two depths must be two regions";
    for (int y = 0; y < size.height; ++y) {
        for (int x = 0; x < 39; ++x) ASSERT_EQ(regions.at<std::uint16_t>(y, x), left) << x << "," << y;
        for (int x = 41; x < size.width; ++x) ASSERT_EQ(regions.at<std::uint16_t>(y, x), right) << x << "," << y;
    }
}

TEST(EdgeRegions, AStrongImageEdgeSplitsAndAWeakOneDoesNot) {
    const cv::Size size(60, 40);
    cv::Mat gray(size, CV_8UC1, cv::Scalar(60)), disparity(size, CV_16SC1, cv::Scalar(0));
    gray(cv::Rect(30, 0, 30, 40)).setTo(200);  // step of 140 grey levels: Sobel |G| = 560
    gray(cv::Rect(0, 20, 30, 20)).setTo(70);   // step of 10: |G| = 40, below the default 100
    Arena arena(8u << 20, "test");
    EdgeRegions regions_of(EdgeRegionsConfig{}, size, arena);
    cv::Mat regions(size, CV_16UC1);
    const auto stats = regions_of.run(gray, disparity, regions);
    EXPECT_EQ(stats.regions, 2);
    EXPECT_EQ(stats.unlabelled, 0);
    EXPECT_EQ(regions.at<std::uint16_t>(5, 5), regions.at<std::uint16_t>(35, 5));
    EXPECT_NE(regions.at<std::uint16_t>(5, 5), regions.at<std::uint16_t>(5, 50));
    // Border pixels joined the side of their own intensity.
    EXPECT_EQ(regions.at<std::uint16_t>(10, 29), regions.at<std::uint16_t>(10, 5));
    EXPECT_EQ(regions.at<std::uint16_t>(10, 30), regions.at<std::uint16_t>(10, 50));
}

TEST(EdgeRegions, LabelsAreDeterministicAndInRasterOrder) {
    const cv::Size size(50, 50);
    cv::Mat gray(size, CV_8UC1), disparity(size, CV_16SC1, cv::Scalar(0));
    for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x)
            gray.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(((x / 10 + y / 10) % 2) * 200);
    Arena arena(8u << 20, "test");
    EdgeRegions regions_of(EdgeRegionsConfig{}, size, arena);
    cv::Mat a(size, CV_16UC1), b(size, CV_16UC1);
    regions_of.run(gray, disparity, a);
    regions_of.run(gray, disparity, b);
    EXPECT_EQ(cv::countNonZero(a != b), 0);
    EXPECT_EQ(a.at<std::uint16_t>(0, 0), 1);  // the first region in raster order is 1
    EXPECT_EQ(a.at<std::uint16_t>(5, 15), 2);
}

TEST(EdgeRegions, RejectsImagesOfAnotherSize) {
    Arena arena(8u << 20, "test");
    EdgeRegions regions_of(EdgeRegionsConfig{}, cv::Size(40, 30), arena);
    cv::Mat gray(20, 20, CV_8UC1, cv::Scalar(0)), disparity(20, 20, CV_16SC1, cv::Scalar(0)), regions(20, 20, CV_16UC1);
    EXPECT_THROW(regions_of.run(gray, disparity, regions), std::invalid_argument);
}
