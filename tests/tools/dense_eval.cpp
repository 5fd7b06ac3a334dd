// roomsense_dense_eval: the dense depth of the product's pipeline on the rendered dev rooms (issue 14).
// usage: roomsense_dense_eval DEV_DIR [--set KEY=VALUE ...] [--diagnose]
// Per room, with the config's own disparity range (default 64): the share of the image with a dense
// depth; of those pixels with a truth depth, the share off by more than 0.5 m and the share at under
// half the truth; the largest dense depth against the truth's largest; then the same over the pixels
// the dense map's confidence calls trustworthy (confidence > 0: measured, or diffused from a sample of
// its region within diffusion.support_radius_px and diffusion.support_change_px), with their share of
// the image.
// --diagnose adds, per room, where the wild pixels (off by > 0.5 m) come from: measured or diffused;
// the same regions diffused from the right samples only (what the wrong ones cost); the diffused
// pixels' error by their distance to a sample; the wrong samples by their distance to a region
// border; the samples under 1 px; the regions with the most wild pixels.
#include "algo/dense/diffusion.hpp"
#include "algo/depth/stereo_matcher.hpp"
#include "app/config.hpp"
#include "tests/support/middlebury.hpp"

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

using namespace roomsense;
namespace fs = std::filesystem;

namespace {

struct Figures {
    double fraction = 0;  // share of the image in the map
    double off = 0;       // of those with a truth: share off by > 0.5 m
    double under = 0;     // share at under half the truth
    double max_m = 0;     // largest depth in the map
};

// depth, gt: CV_16UC1 mm, 0 = none. mask: CV_8UC1 (pixels taken where non-zero) or empty (all).
Figures figures(const cv::Mat& depth, const cv::Mat& gt, const cv::Mat& mask) {
    Figures f;
    long in = 0, scored = 0, off = 0, under = 0;
    int largest = 0;
    for (int y = 0; y < gt.rows; ++y)
        for (int x = 0; x < gt.cols; ++x) {
            const int z = depth.at<std::uint16_t>(y, x);
            if (z == 0 || (!mask.empty() && mask.at<std::uint8_t>(y, x) == 0)) continue;
            ++in;
            largest = std::max(largest, z);
            const int g = gt.at<std::uint16_t>(y, x);
            if (g == 0) continue;
            ++scored;
            off += std::abs(z - g) > 500;
            under += 2 * z < g;
        }
    f.fraction = static_cast<double>(in) / static_cast<double>(gt.total());
    f.off = static_cast<double>(off) / static_cast<double>(std::max(scored, 1L));
    f.under = static_cast<double>(under) / static_cast<double>(std::max(scored, 1L));
    f.max_m = largest / 1000.0;
    return f;
}

// Where the wild pixels come from. Per region of the diffusion's map: its samples (filtered
// disparities), their spread, and per wild diffused pixel the distance to the nearest sample.
void diagnose(const app::FrameContext& r, const cv::Mat& gt, double fx_b_mm,
              const algo::DiffusionConfig& diffusion_cfg) {
    const cv::Mat& regions = r.diffusion_regions;
    double max_label = 0;
    cv::minMaxLoc(regions, nullptr, &max_label);
    const auto labels = static_cast<std::size_t>(max_label) + 1;
    std::vector<int> samples(labels, 0), area(labels, 0);
    std::vector<float> lo(labels, 1e9f), hi(labels, 0.0f);
    for (int y = 0; y < regions.rows; ++y)
        for (int x = 0; x < regions.cols; ++x) {
            const auto id = regions.at<std::uint16_t>(y, x);
            ++area[id];
            const int d = r.disparity_filtered.at<std::int16_t>(y, x);
            if (d <= 0) continue;
            const float px = static_cast<float>(d) / 16.0f;
            ++samples[id];
            lo[id] = std::min(lo[id], px);
            hi[id] = std::max(hi[id], px);
        }
    cv::Mat no_sample = r.disparity_filtered <= 0, distance;
    cv::distanceTransform(no_sample, distance, cv::DIST_L2, 3);
    long wild_measured = 0, wild_diffused = 0, measured = 0, diffused = 0;
    long few = 0, spread = 0, far_away = 0, tiny = 0, wild_tiny_sample = 0, trusted_wild_measured = 0,
         trusted_wild_diffused = 0;
    for (int y = 0; y < gt.rows; ++y)
        for (int x = 0; x < gt.cols; ++x) {
            const int z = r.depth_dense_mm.at<std::uint16_t>(y, x), g = gt.at<std::uint16_t>(y, x);
            if (z == 0 || g == 0) continue;
            const bool is_measured = r.disparity_filtered.at<std::int16_t>(y, x) > 0;
            (is_measured ? measured : diffused) += 1;
            if (std::abs(z - g) <= 500) continue;
            const int c = r.depth_confidence.at<std::uint8_t>(y, x);
            trusted_wild_measured += c == 255;
            trusted_wild_diffused += c > 0 && c < 255;
            if (is_measured) {
                ++wild_measured;
                wild_tiny_sample += r.disparity_filtered.at<std::int16_t>(y, x) < 16;
                continue;
            }
            ++wild_diffused;
            const auto id = regions.at<std::uint16_t>(y, x);
            few += samples[id] < 20;
            spread += hi[id] > 1.5f * lo[id] + 1.0f;
            far_away += distance.at<float>(y, x) > 20.0f;
            tiny += r.disparity_dense.at<float>(y, x) < 1.0f;
        }
    std::printf(
        "      measured %ld px (%ld wild, %ld of those at a sample under 1 px), diffused %ld px (%ld wild: region with "
        "< 20 "
        "samples %ld, samples spread > 1.5x %ld, > 20 px from a sample %ld, dense disparity < 1 px %ld)\n",
        measured, wild_measured, wild_tiny_sample, diffused, wild_diffused, few, spread, far_away, tiny);
    std::printf("      wild pixels the confidence trusts: %ld samples (255), %ld diffused (1..254)\n",
                trusted_wild_measured, trusted_wild_diffused);
    // The samples themselves: how many are under 1 px (beyond fx B / 1 px), and the smallest.
    long under_one = 0;
    double smallest = 1e9;
    for (int y = 0; y < gt.rows; ++y)
        for (int x = 0; x < gt.cols; ++x) {
            const int d = r.disparity_filtered.at<std::int16_t>(y, x);
            if (d <= 0) continue;
            under_one += d < 16;
            smallest = std::min(smallest, d / 16.0);
        }
    // What the wrong samples cost: the same regions diffused from the samples within 0.5 m of the truth.
    {
        algo::Arena arena(std::size_t{64} << 20, "oracle");
        algo::Diffusion solver(diffusion_cfg, gt.size(), arena);
        cv::Mat sparse(gt.size(), CV_32FC1, cv::Scalar(0)), dense(gt.size(), CV_32FC1), depth(gt.size(), CV_16UC1);
        for (int y = 0; y < gt.rows; ++y)
            for (int x = 0; x < gt.cols; ++x) {
                const int d = r.disparity_filtered.at<std::int16_t>(y, x), g = gt.at<std::uint16_t>(y, x);
                if (d > 0 && g > 0 && std::abs(fx_b_mm * 16.0 / d - g) <= 500)
                    sparse.at<float>(y, x) = static_cast<float>(d) / 16.0f;
            }
        solver.run(sparse, regions, dense);
        algo::disparity_px_to_depth_mm(dense, fx_b_mm / 1000.0, 1.0, depth);
        const Figures f = figures(depth, gt, cv::Mat());
        std::printf("      right samples only: dense %.1f %%, off %.1f %%, under %.1f %%, max %.1f m\n",
                    100 * f.fraction, 100 * f.off, 100 * f.under, f.max_m);
    }
    {
        // Error rate of the diffused pixels by their distance to the nearest sample (px, any region).
        const double edges[] = {0, 2, 4, 8, 16, 32, 64, 1e9};
        long n[7] = {}, bad[7] = {};
        for (int y = 0; y < gt.rows; ++y)
            for (int x = 0; x < gt.cols; ++x) {
                const int z = r.depth_dense_mm.at<std::uint16_t>(y, x), g = gt.at<std::uint16_t>(y, x);
                if (z == 0 || g == 0 || r.disparity_filtered.at<std::int16_t>(y, x) > 0) continue;
                const double dist = distance.at<float>(y, x);
                int b = 0;
                while (dist >= edges[b + 1]) ++b;
                ++n[b];
                bad[b] += std::abs(z - g) > 500;
            }
        std::printf("      diffused, by distance to a sample:");
        for (int b = 0; b < 7; ++b)
            std::printf("  <%g: %ld px %.0f %%", edges[b + 1], n[b],
                        100.0 * static_cast<double>(bad[b]) / static_cast<double>(std::max(n[b], 1L)));
        std::printf("\n");
    }
    {
        // Wrong samples (off > 0.5 m) by their distance to another region of the diffusion's map.
        cv::Mat inner(gt.size(), CV_8UC1, cv::Scalar(255));
        for (int y = 0; y < gt.rows; ++y)
            for (int x = 0; x < gt.cols; ++x) {
                const auto id = regions.at<std::uint16_t>(y, x);
                if ((x + 1 < gt.cols && regions.at<std::uint16_t>(y, x + 1) != id) ||
                    (y + 1 < gt.rows && regions.at<std::uint16_t>(y + 1, x) != id))
                    inner.at<std::uint8_t>(y, x) = 0;
            }
        cv::Mat to_border;
        cv::distanceTransform(inner, to_border, cv::DIST_L2, 3);
        const double edges[] = {0, 2, 5, 10, 1e9};
        long n[4] = {}, bad[4] = {};
        for (int y = 0; y < gt.rows; ++y)
            for (int x = 0; x < gt.cols; ++x) {
                const int d = r.disparity_filtered.at<std::int16_t>(y, x), g = gt.at<std::uint16_t>(y, x);
                if (d <= 0 || g == 0) continue;
                int b = 0;
                while (to_border.at<float>(y, x) >= edges[b + 1]) ++b;
                ++n[b];
                bad[b] += std::abs(fx_b_mm * 16.0 / d - g) > 500;
            }
        std::printf("      samples, by distance to a region border:");
        for (int b = 0; b < 4; ++b)
            std::printf("  <%g: %ld px %.0f %% wrong", edges[b + 1], n[b],
                        100.0 * static_cast<double>(bad[b]) / static_cast<double>(std::max(n[b], 1L)));
        std::printf("\n");
    }
    std::printf("      filtered samples under 1 px: %ld; smallest %.4f px (%.1f m)\n", under_one, smallest,
                fx_b_mm / smallest / 1000.0);
    // The largest wild regions by their wild pixels.
    std::vector<long> wild_of(labels, 0);
    for (int y = 0; y < gt.rows; ++y)
        for (int x = 0; x < gt.cols; ++x) {
            const int z = r.depth_dense_mm.at<std::uint16_t>(y, x), g = gt.at<std::uint16_t>(y, x);
            if (z != 0 && g != 0 && std::abs(z - g) > 500) ++wild_of[regions.at<std::uint16_t>(y, x)];
        }
    std::vector<std::size_t> order(labels);
    for (std::size_t i = 0; i < labels; ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return wild_of[a] > wild_of[b]; });
    for (std::size_t k = 0; k < std::min<std::size_t>(5, labels) && wild_of[order[k]] > 0; ++k) {
        const auto id = order[k];
        std::printf("      region %5zu: %6d px, %5ld wild, %5d samples, disparity %.3f..%.3f px (%.2f..%.2f m)\n", id,
                    area[id], wild_of[id], samples[id], samples[id] ? lo[id] : 0.0, hi[id],
                    samples[id] ? fx_b_mm / hi[id] / 1000.0 : 0.0, samples[id] ? fx_b_mm / lo[id] / 1000.0 : 0.0);
    }
}

}  // namespace

int main(int argc, char** argv) {
    cv::setNumThreads(0);
    if (argc < 2) {
        std::fprintf(stderr, "usage: roomsense_dense_eval DEV_DIR [--set KEY=VALUE ...] [--diagnose]\n");
        return 2;
    }
    try {
        app::ConfigStore store;
        bool want_diagnosis = false;
        for (int i = 2; i < argc; ++i) {
            const std::string a = argv[i];
            if (a == "--set" && i + 1 < argc) store.apply_set(argv[++i]);
            else if (a == "--diagnose")
                want_diagnosis = true;
            else {
                std::fprintf(stderr, "roomsense_dense_eval: unknown or incomplete option '%s'\n", a.c_str());
                return 2;
            }
        }
        const app::Config cfg = store.typed();
        std::vector<fs::path> rooms;
        for (const auto& e : fs::directory_iterator(argv[1]))
            if (e.is_directory() && fs::exists(e.path() / "depth.png")) rooms.push_back(e.path());
        std::sort(rooms.begin(), rooms.end());
        std::printf(
            "dense depth, num_disparities %d: dense %% of the image; of the dense pixels with a truth: %% off > 0.5 m, "
            "%% under half the truth; max dense vs the truth's max (m)\n",
            cfg.stereo.num_disparities);
        std::printf("%-5s %7s %7s %7s %7s %7s | %9s %7s %7s %7s\n", "room", "dense", "off", "under", "max", "truth",
                    "confident", "off", "under", "max");
        Figures mean, mean_confident;
        for (const auto& dir : rooms) {
            testing::MiddleburyPair p;  // the same files: left, right, calib.yaml
            p.dir = dir;
            p.name = dir.filename().string();
            p.left = cv::imread((dir / "left.png").string(), cv::IMREAD_COLOR);
            p.right = cv::imread((dir / "right.png").string(), cv::IMREAD_COLOR);
            const cv::Mat gt = cv::imread((dir / "depth.png").string(), cv::IMREAD_UNCHANGED);
            if (p.left.empty() || p.right.empty() || gt.empty()) continue;
            testing::PipelineRun run;
            testing::run_pipeline(cfg, p, run);
            const app::FrameContext& r = *run.result;
            double truth_max = 0;
            cv::minMaxLoc(gt, nullptr, &truth_max);
            const Figures all = figures(r.depth_dense_mm, gt, cv::Mat());
            const Figures sure = figures(r.depth_dense_mm, gt, r.depth_confidence);
            mean.fraction += all.fraction, mean.off += all.off, mean.under += all.under;
            mean_confident.fraction += sure.fraction, mean_confident.off += sure.off,
                mean_confident.under += sure.under;
            std::printf("%-5s %6.1f%% %6.1f%% %6.1f%% %7.1f %7.1f | %8.1f%% %6.1f%% %6.1f%% %7.1f\n", p.name.c_str(),
                        100 * all.fraction, 100 * all.off, 100 * all.under, all.max_m, truth_max / 1000.0,
                        100 * sure.fraction, 100 * sure.off, 100 * sure.under, sure.max_m);
            if (want_diagnosis) {
                const auto& g = run.pipeline->geometry();
                diagnose(r, gt, g.fx * g.baseline_m * 1000.0, cfg.diffusion);
            }
        }
        const double n = static_cast<double>(std::max<std::size_t>(rooms.size(), 1));
        std::printf("%-5s %6.1f%% %6.1f%% %6.1f%% %15s | %8.1f%% %6.1f%% %6.1f%%\n", "mean", 100 * mean.fraction / n,
                    100 * mean.off / n, 100 * mean.under / n, "", 100 * mean_confident.fraction / n,
                    100 * mean_confident.off / n, 100 * mean_confident.under / n);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "roomsense_dense_eval: %s\n", e.what());
        return 2;
    }
    return 0;
}
