// The colour-image stages of seed 000: reflectance-only gradients ignore shading, the multi-scale
// segmentation closes regions, and the texture step marks low-texture bright large regions wall-like.
#include "algo/core/arena.hpp"
#include "algo/image/reflectance.hpp"
#include "algo/image/segmenter.hpp"
#include "algo/image/texture.hpp"
#include "app/config.hpp"
#include "tests/support/test_support.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/ximgproc/segmentation.hpp>

#include <random>

using roomsense::algo::Arena;
using roomsense::algo::ReflectanceConfig;
using roomsense::algo::ReflectanceGradients;
using roomsense::algo::Segmenter;
using roomsense::algo::SegmenterConfig;
using roomsense::algo::TextureConfig;
using roomsense::algo::WallTexture;

namespace {

// Left half a beige wall lit from the left (intensity falls by half across it), right half a blue
// wall of the same brightness at the border: one reflectance edge, and shading everywhere.
cv::Mat two_walls(cv::Size size) {
    cv::Mat img(size, CV_8UC3);
    for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x) {
            const double light = 1.0 - 0.5 * x / size.width;
            const cv::Vec3d albedo = x < size.width / 2 ? cv::Vec3d(150, 190, 220) : cv::Vec3d(230, 160, 120);  // BGR
            img.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<std::uint8_t>(albedo[0] * light),
                                                cv::saturate_cast<std::uint8_t>(albedo[1] * light),
                                                cv::saturate_cast<std::uint8_t>(albedo[2] * light));
        }
    return img;
}

double sum_over(const cv::Mat& m, cv::Rect r) { return cv::sum(m(r))[0]; }

// |gx| + |gy| of the classified gradients.
cv::Mat magnitude(const ReflectanceGradients& g) { return cv::abs(g.gradient_x()) + cv::abs(g.gradient_y()); }

}  // namespace

TEST(Reflectance, ShadingIsNotAReflectanceChangeButAColourStepIs) {
    const cv::Size size(160, 80);
    const cv::Mat img = two_walls(size);
    Arena arena(16u << 20, "test");
    ReflectanceConfig only, full;
    full.reflectance_only = false;
    ReflectanceGradients a(only, size, arena), b(full, size, arena);
    const auto sa = a.run(img);
    b.run(img);
    EXPECT_TRUE(sa.colour);
    const cv::Rect left_wall(5, 5, 60, 70), border(78, 5, 4, 70);
    EXPECT_LT(sum_over(magnitude(a), left_wall), 0.05 * sum_over(magnitude(b), left_wall)) << "shading must be dropped";
    EXPECT_GT(sum_over(magnitude(b), left_wall), 1.0) << "the full gradients see the shading";
    EXPECT_GT(sum_over(magnitude(a), border), 0.9 * sum_over(magnitude(b), border)) << "the colour edge must stay";
}

TEST(Reflectance, GreyImagesKeepEveryGradientAndSaySo) {
    const cv::Size size(64, 48);
    cv::Mat grey(size, CV_8UC1);
    for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x) grey.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(60 + 2 * x);
    Arena arena(8u << 20, "test");
    ReflectanceGradients r(ReflectanceConfig{}, size, arena);
    const auto st = r.run(grey);
    EXPECT_FALSE(st.colour);
    EXPECT_DOUBLE_EQ(st.reflectance_fraction, 1.0);
    EXPECT_GT(cv::sum(magnitude(r))[0], 0.0);
}

TEST(Segmenter, ShadowedWallsMakeTwoRegionsOnReflectanceGradientsOnly) {
    // The two lit walls, a hard shadow (x 0.8, a step of 0.22 in log intensity at constant
    // chromaticity) across the middle of the left one: shading, however sharp.
    const cv::Size size(160, 120);
    cv::Mat img = two_walls(size);
    for (int y = 0; y < size.height; ++y)
        for (int x = 40; x < 80; ++x) {
            auto& px = img.at<cv::Vec3b>(y, x);
            for (int c = 0; c < 3; ++c) px[c] = cv::saturate_cast<std::uint8_t>(px[c] * 0.8);
        }
    Arena arena(32u << 20, "test");
    ReflectanceConfig full_cfg;
    full_cfg.reflectance_only = false;
    ReflectanceGradients only(ReflectanceConfig{}, size, arena), full(full_cfg, size, arena);
    Segmenter segmenter(SegmenterConfig{}, size, arena);
    cv::Mat regions(size, CV_16UC1);
    only.run(img);
    const auto a = segmenter.run(only.gradient_x(), only.gradient_y(), only.chroma_r(), only.chroma_g(), regions);
    EXPECT_EQ(a.regions, 2);
    EXPECT_NE(regions.at<std::uint16_t>(60, 20), regions.at<std::uint16_t>(60, 140));
    EXPECT_EQ(regions.at<std::uint16_t>(60, 20), regions.at<std::uint16_t>(60, 60)) << "across the shadow";
    // The border on the colour edge (x = 80), within a cell and the filter's ramp.
    EXPECT_EQ(regions.at<std::uint16_t>(60, 76), regions.at<std::uint16_t>(60, 20));
    EXPECT_EQ(regions.at<std::uint16_t>(60, 84), regions.at<std::uint16_t>(60, 140));
    full.run(img);
    const auto b = segmenter.run(full.gradient_x(), full.gradient_y(), full.chroma_r(), full.chroma_g(), regions);
    EXPECT_EQ(b.regions, 3) << "with every gradient the shadow's edge is a border too";
    EXPECT_NE(regions.at<std::uint16_t>(60, 20), regions.at<std::uint16_t>(60, 60));
}

TEST(Segmenter, ColourStepsAtEqualBrightnessAreBordersAndTheRegionCountIsBounded) {
    // A checkerboard of 8x8 px squares in 4 colours, 3 of them of equal brightness (B + G + R = 300):
    // 300 squares.
    const cv::Size size(160, 120);
    cv::Mat img(size, CV_8UC3);
    const cv::Vec3b colours[4] = {{40, 200, 60}, {200, 60, 40}, {60, 40, 200}, {200, 200, 40}};
    for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x) img.at<cv::Vec3b>(y, x) = colours[(x / 8 + 2 * (y / 8)) % 4];
    Arena arena(32u << 20, "test");
    ReflectanceGradients gradients(ReflectanceConfig{}, size, arena);
    gradients.run(img);
    const cv::Mat &gx = gradients.gradient_x(), &gy = gradients.gradient_y(), &r = gradients.chroma_r(),
                  &g = gradients.chroma_g();
    cv::Mat regions(size, CV_16UC1);
    SegmenterConfig free_cfg;
    free_cfg.merge_scale = 1;
    free_cfg.min_region_fraction = 0;
    free_cfg.max_regions = 65535;
    Segmenter free_segmenter(free_cfg, size, arena);
    const int squares = free_segmenter.run(gx, gy, r, g, regions).regions;
    EXPECT_GE(squares, 290);
    EXPECT_LE(squares, 310);
    SegmenterConfig brightness_only = free_cfg;
    brightness_only.chroma_weight = 0;
    EXPECT_LT(Segmenter(brightness_only, size, arena).run(gx, gy, r, g, regions).regions, 100)
        << "without the chromaticity the equally bright squares run together";
    SegmenterConfig bounded = free_cfg;
    bounded.max_regions = 20;
    Segmenter bounded_segmenter(bounded, size, arena);
    const auto st = bounded_segmenter.run(gx, gy, r, g, regions);
    EXPECT_LE(st.regions, 20);
    EXPECT_GE(st.regions, 2);
    double lowest = 0, highest = 0;
    cv::minMaxLoc(regions, &lowest, &highest);
    EXPECT_EQ(lowest, 1) << "every pixel has a region";
    EXPECT_EQ(highest, st.regions);
    // The fine map at a smaller scale: at least as many regions, and its count is its largest label.
    SegmenterConfig two_maps = free_cfg;
    two_maps.merge_scale = 1000;
    two_maps.fine_merge_scale = 1;
    cv::Mat fine(size, CV_16UC1);
    const auto both = Segmenter(two_maps, size, arena).run(gx, gy, r, g, regions, &fine);
    cv::minMaxLoc(fine, &lowest, &highest);
    EXPECT_EQ(highest, both.fine_regions);
    EXPECT_GE(both.fine_regions, 290);
    EXPECT_LT(both.regions, both.fine_regions);
    SegmenterConfig bad = free_cfg;
    bad.max_regions = 0;
    EXPECT_THROW(Segmenter(bad, size, arena), std::invalid_argument);
    bad = free_cfg;
    bad.merge_scale = -1;
    EXPECT_THROW(Segmenter(bad, size, arena), std::invalid_argument);
    const cv::Mat transposed = gx.t();
    EXPECT_THROW(free_segmenter.run(gx, transposed, r, g, regions), std::invalid_argument);
}

TEST(Texture, LargeBrightPlainRegionsAreWallLikeTexturedOrDarkOnesAreNot) {
    const cv::Size size(120, 90);
    cv::Mat grey(size, CV_8UC1), regions(size, CV_16UC1), mask(size, CV_8UC1);
    std::mt19937 rng(5);
    std::uniform_int_distribution<int> texture(0, 255);
    std::normal_distribution<double> noise(0, 2.0);
    for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x) {
            const int region = x < 40 ? 1 : x < 80 ? 2 : 3;
            regions.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(region);
            const double v = region == 1 ? 180 + noise(rng) : region == 2 ? texture(rng) : 60 + noise(rng);
            grey.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(v);
        }
    Arena arena(16u << 20, "test");
    WallTexture wt(TextureConfig{}, size, arena);
    const int n = wt.run(grey, regions, 3, mask);
    ASSERT_EQ(n, 3);  // each region spans a third of the image (> 1/15)
    EXPECT_TRUE(wt.candidates()[0].wall_like) << "plain and bright";
    EXPECT_FALSE(wt.candidates()[1].wall_like) << "textured";
    EXPECT_FALSE(wt.candidates()[2].wall_like) << "plain but dark (grey < 100)";
    EXPECT_GT(wt.candidates()[0].homogeneity, 0.99);
    EXPECT_GT(wt.candidates()[1].contrast, 1.0);
    EXPECT_EQ(mask.at<std::uint8_t>(45, 20), 255);
    EXPECT_EQ(mask.at<std::uint8_t>(45, 60), 0);
    EXPECT_EQ(mask.at<std::uint8_t>(45, 100), 0);
}

TEST(WallsTarget, MaskMislabelsFewerPixelsThanFelzenszwalbHuttenlocher) {
    // Issue 6 on the dev rooms (ground truth wall | floor | ceiling): today ours mislabels 0.79 of what
    // FH + the same texture step does (the target is 0.50); the bounds guard what there is.
    REQUIRE_SHARED_DATA();
    const auto cfg = roomsense::app::ConfigStore().typed();
    long ours = 0, full = 0, fh = 0;
    for (int k = 0; k < 12; ++k) {
        char name[8];
        std::snprintf(name, sizeof name, "d%03d", k);
        const auto dir = roomsense::testing::data_dir() / "dev" / name;
        const cv::Mat bgr = cv::imread((dir / "left.png").string(), cv::IMREAD_COLOR);
        const cv::Mat labels = cv::imread((dir / "labels.png").string(), cv::IMREAD_UNCHANGED);
        ASSERT_FALSE(bgr.empty() || labels.empty()) << name;
        const cv::Mat truth = (labels == 1) | (labels == 2) | (labels == 3);
        Arena arena(64u << 20, "test");
        auto mislabelled = [&](const cv::Mat& mask) {
            return static_cast<long>(cv::countNonZero((mask != 0) != truth));
        };
        for (const bool only : {true, false}) {
            auto rc = cfg.reflectance;
            rc.reflectance_only = only;
            ReflectanceGradients r(rc, bgr.size(), arena);
            Segmenter s(cfg.segment, bgr.size(), arena);
            WallTexture t(cfg.texture, bgr.size(), arena);
            cv::Mat regions(bgr.size(), CV_16UC1), mask(bgr.size(), CV_8UC1);
            r.run(bgr);
            const auto st = s.run(r.gradient_x(), r.gradient_y(), r.chroma_r(), r.chroma_g(), regions);
            t.run(r.smoothed_gray(), regions, st.regions, mask);
            (only ? ours : full) += mislabelled(mask);
            if (!only) continue;
            auto seg =
                cv::ximgproc::segmentation::createGraphSegmentation(0.5, 300, static_cast<int>(0.0005 * 307200) + 1);
            cv::Mat labels32, fh_regions, fh_mask(bgr.size(), CV_8UC1);
            seg->processImage(bgr, labels32);
            labels32.convertTo(fh_regions, CV_16U, 1, 1);
            double max_label = 0;
            cv::minMaxLoc(labels32, nullptr, &max_label);
            WallTexture(cfg.texture, bgr.size(), arena)
                .run(r.smoothed_gray(), fh_regions, static_cast<int>(max_label) + 1, fh_mask);
            fh += mislabelled(fh_mask);
        }
    }
    std::printf("[ measured ] dev mislabelled: ours %ld, full gradients %ld, FH + texture %ld (ours / FH %.2f)\n", ours,
                full, fh, static_cast<double>(ours) / static_cast<double>(fh));
    EXPECT_LT(ours, 0.85 * static_cast<double>(fh));
    EXPECT_LT(ours, 0.95 * static_cast<double>(full));
}
