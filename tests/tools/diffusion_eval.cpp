// roomsense_diffusion_eval: the piecewise isotropic diffusion (seed 000) on real pairs with ground truth.
// usage: roomsense_diffusion_eval DATA_DIR [--set KEY=VALUE ...]
//   1. Removal: Middlebury ground truth with 75 / 90 / 97 % of its pixels removed, at random and in
//      8x8 blocks, the region map from the ground truth's own discontinuities (steps > 1 px): mean
//      squared error (px^2) of the estimated dense map against the truth; then noisy samples (sigma
//      2 px): the samples' own MSE, estimation mode, filtering mode (seed 000's Middlebury example).
//   2. Pipeline: our matcher + hysteresis filter + edge regions + diffusion against StereoSGBM, bad-2
//      with pixels without an estimate counted as bad (non-occluded and all-pixel masks).
#include "algo/core/arena.hpp"
#include "algo/dense/diffusion.hpp"
#include "algo/dense/edge_regions.hpp"
#include "algo/depth/stereo_matcher.hpp"
#include "app/config.hpp"
#include "tests/support/depth_scores.hpp"
#include "tests/support/disparity_scores.hpp"
#include "tests/support/middlebury.hpp"

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

using namespace roomsense;
namespace fs = std::filesystem;

namespace {

struct Pair {
    std::string name;
    cv::Mat left, right, gt16, nonocc, all;
    cv::Mat gt;  // CV_32FC1 px, 0 = unknown
};

bool load(const fs::path& dir, Pair& p) {
    p.name = dir.filename().string();
    p.left = cv::imread((dir / "left.png").string(), cv::IMREAD_GRAYSCALE);
    p.right = cv::imread((dir / "right.png").string(), cv::IMREAD_GRAYSCALE);
    p.gt16 = cv::imread((dir / "gt_disparity.png").string(), cv::IMREAD_UNCHANGED);
    p.nonocc = cv::imread((dir / "mask_nonocc.png").string(), cv::IMREAD_GRAYSCALE);
    p.all = cv::imread((dir / "mask_all.png").string(), cv::IMREAD_GRAYSCALE);
    if (p.left.empty() || p.right.empty() || p.gt16.empty() || p.nonocc.empty() || p.all.empty()) return false;
    p.gt16.convertTo(p.gt, CV_32F, 1.0 / 16.0);
    return true;
}

double mse(const cv::Mat& est, const cv::Mat& gt, const cv::Mat& where, double* coverage) {
    double sum = 0;
    int n = 0, covered = 0;
    for (int y = 0; y < gt.rows; ++y)
        for (int x = 0; x < gt.cols; ++x) {
            if (gt.at<float>(y, x) <= 0 || (!where.empty() && where.at<std::uint8_t>(y, x) == 0)) continue;
            ++n;
            const float e = est.at<float>(y, x);
            if (e <= 0) continue;
            ++covered;
            sum += std::pow(e - gt.at<float>(y, x), 2);
        }
    if (coverage) *coverage = 100.0 * covered / std::max(n, 1);
    return sum / std::max(covered, 1);
}

// Removes `fraction` of the pixels of gt: at random, or in 8x8 blocks placed at random.
cv::Mat remove_pixels(const cv::Mat& gt, double fraction, bool blocks, std::uint32_t seed) {
    std::mt19937 rng(seed);
    cv::Mat s = gt.clone();
    if (!blocks) {
        std::uniform_real_distribution<double> u(0, 1);
        for (int y = 0; y < s.rows; ++y)
            for (int x = 0; x < s.cols; ++x)
                if (u(rng) < fraction) s.at<float>(y, x) = 0;
        return s;
    }
    cv::Mat removed(gt.size(), CV_8UC1, cv::Scalar(0));
    const long target = std::lround(fraction * static_cast<double>(gt.total()));
    long count = 0;
    std::uniform_int_distribution<int> ux(0, gt.cols - 1), uy(0, gt.rows - 1);
    while (count < target) {
        const int x0 = ux(rng), y0 = uy(rng);
        for (int y = y0; y < std::min(y0 + 8, gt.rows) && count < target; ++y)
            for (int x = x0; x < std::min(x0 + 8, gt.cols) && count < target; ++x)
                if (!removed.at<std::uint8_t>(y, x)) removed.at<std::uint8_t>(y, x) = 1, ++count;
    }
    s.setTo(0, removed);
    return s;
}

void removal(const app::Config& cfg, const Pair& p) {
    algo::Arena arena(256u << 20, "eval");
    // The region map of the truth's own discontinuities: edge regions on the truth with no image edges.
    algo::EdgeRegionsConfig rc;
    rc.depth_jump_px = 1.0;
    rc.gradient_threshold = 4 * 255 * 2 + 1;
    algo::EdgeRegions regions_of(rc, p.gt.size(), arena);
    cv::Mat gt_s16, regions(p.gt.size(), CV_16UC1);
    p.gt16.convertTo(gt_s16, CV_16S);
    regions_of.run(p.left, gt_s16, regions);
    algo::DiffusionConfig est = cfg.diffusion, filt = est;
    est.filtering = false;
    filt.filtering = true;
    algo::Diffusion estimation(est, p.gt.size(), arena), filtering(filt, p.gt.size(), arena);
    cv::Mat dense(p.gt.size(), CV_32FC1);
    for (const bool blocks : {false, true})
        for (const double fraction : {0.75, 0.90, 0.97}) {
            const cv::Mat sparse = remove_pixels(p.gt, fraction, blocks, 11);
            const auto st = estimation.run(sparse, regions, dense);
            double coverage = 0;
            const double e = mse(dense, p.gt, cv::Mat(), &coverage);
            std::printf("%-8s %-7s %3.0f %% removed   MSE %8.3f px^2  coverage %5.1f %%  residual %.4f px%s\n",
                        p.name.c_str(), blocks ? "blocks" : "random", 100 * fraction, e, coverage, st.max_residual_px,
                        st.converged ? "" : " (not converged)");
        }
    // Noisy samples: 90 % removed, sigma 2 px on the rest.
    cv::Mat noisy = remove_pixels(p.gt, 0.90, false, 12);
    std::mt19937 rng(13);
    std::normal_distribution<double> noise(0, 2.0);
    for (int y = 0; y < noisy.rows; ++y)
        for (int x = 0; x < noisy.cols; ++x)
            if (noisy.at<float>(y, x) > 0)
                noisy.at<float>(y, x) = std::max(0.01f, noisy.at<float>(y, x) + static_cast<float>(noise(rng)));
    cv::Mat sampled;
    cv::compare(noisy, 0, sampled, cv::CMP_GT);
    const double e_noisy = mse(noisy, p.gt, sampled, nullptr);
    estimation.run(noisy, regions, dense);
    const double e_est = mse(dense, p.gt, cv::Mat(), nullptr);
    filtering.run(noisy, regions, dense);
    const double e_filt = mse(dense, p.gt, cv::Mat(), nullptr);
    std::printf("%-8s noisy (90 %% removed, sigma 2 px): samples MSE %.3f -> estimation %.3f -> filtering %.3f px^2\n",
                p.name.c_str(), e_noisy, e_est, e_filt);
}

void pipeline(const app::Config& cfg, const fs::path& dir, int& wins) {
    roomsense::testing::MiddleburyPair p;
    if (!roomsense::testing::load_middlebury(dir, p)) return;
    roomsense::testing::PipelineRun run;
    roomsense::testing::run_pipeline(cfg, p, run);
    const app::FrameContext& r = *run.result;
    const cv::Mat dense16 = roomsense::testing::to_x16(r.disparity_dense);
    const cv::Mat peer =
        roomsense::testing::sgbm_sample_disparity(p.left_gray, p.right_gray, cfg.stereo.num_disparities);
    const auto f_no = roomsense::testing::score_disparity(r.disparity_filtered, p.gt16, p.nonocc);
    const auto d_no = roomsense::testing::score_disparity(dense16, p.gt16, p.nonocc);
    const auto s_no = roomsense::testing::score_disparity(peer, p.gt16, p.nonocc);
    const auto d_all = roomsense::testing::score_disparity(dense16, p.gt16, p.all);
    const auto s_all = roomsense::testing::score_disparity(peer, p.gt16, p.all);
    const auto& st = r.diffusion_stats;
    std::printf(
        "%-8s regions %5d  filtered bad2-all %6.2f %% (dens %5.1f)  dense bad2-all %6.2f %% (dens %5.1f, bad2 kept "
        "%5.2f)"
        "  SGBM bad2-all %6.2f %% (dens %5.1f)  | all-mask: dense %6.2f vs SGBM %6.2f  residual %.4f%s\n",
        p.name.c_str(), r.region_stats.regions, f_no.bad2_all, f_no.density, d_no.bad2_all, d_no.density, d_no.bad2,
        s_no.bad2_all, s_no.density, d_all.bad2_all, s_all.bad2_all, st.max_residual_px,
        st.converged ? "" : " (not converged)");
    wins += d_no.bad2_all < s_no.bad2_all;
    // What stopping at the residual tolerance leaves: the same system solved to 1e-5 px, compared.
    algo::DiffusionConfig tight = cfg.diffusion;
    tight.abs_err_tol_px = 1e-5;
    tight.max_iterations = 100000;
    tight.visit_change_factor = 1;
    algo::Arena arena(std::size_t{64} << 20, "tight solve");  // 53 bytes per pixel: a Middlebury pair takes 9 MiB
    algo::Diffusion solver(tight, r.disparity_dense.size(), arena);
    cv::Mat sparse, exact(r.disparity_dense.size(), CV_32FC1);
    r.disparity_filtered.convertTo(sparse, CV_32F, 1.0 / 16.0);
    const auto tight_stats = solver.run(sparse, r.diffusion_regions, exact);
    const cv::Mat difference = cv::abs(exact - r.disparity_dense);
    double largest = 0;
    cv::minMaxLoc(difference, nullptr, &largest);
    const auto t_no = roomsense::testing::score_disparity(roomsense::testing::to_x16(exact), p.gt16, p.nonocc);
    std::printf(
        "%-8s   vs the same system solved to %.0e px (reached %.1e): mean |difference| %.3f px, largest %.2f px, "
        "%.2f %% of pixels over 0.5 px; its bad2-all %.2f %%\n",
        p.name.c_str(), tight.abs_err_tol_px, tight_stats.max_residual_px, cv::mean(difference)[0], largest,
        100.0 * cv::countNonZero(difference > 0.5) / static_cast<double>(difference.total()), t_no.bad2_all);
}

// The rendered rooms of DATA_DIR/dev: depth error |Z - Z_gt| in mm over the pixels with a depth, and
// the share of the image with one, for the filtered and the dense depth of the pipeline and StereoSGBM.
void dev(const app::Config& cfg_in, const fs::path& root) {
    app::Config cfg = cfg_in;
    cfg.stereo.num_disparities = std::max(cfg.stereo.num_disparities, 128);  // surfaces from 0.5 m
    std::vector<fs::path> scenes;
    for (const auto& e : fs::directory_iterator(root))
        if (e.is_directory()) scenes.push_back(e.path());
    std::sort(scenes.begin(), scenes.end());
    std::printf(
        "\n3. dev scenes (num_disparities %d): median |Z - Z_gt| mm / density %% of filtered, dense, StereoSGBM\n",
        cfg.stereo.num_disparities);
    roomsense::testing::SceneSummary summary[3];
    summary[0].method = "filtered", summary[1].method = "dense", summary[2].method = "sgbm";
    for (const auto& dir : scenes) {
        roomsense::testing::MiddleburyPair p;  // same files: left, right, calib.yaml
        p.dir = dir;
        p.name = dir.filename().string();
        p.left = cv::imread((dir / "left.png").string(), cv::IMREAD_COLOR);
        p.right = cv::imread((dir / "right.png").string(), cv::IMREAD_COLOR);
        const cv::Mat gt = cv::imread((dir / "depth.png").string(), cv::IMREAD_UNCHANGED);
        if (p.left.empty() || p.right.empty() || gt.empty()) continue;
        cv::cvtColor(p.left, p.left_gray, cv::COLOR_BGR2GRAY);
        cv::cvtColor(p.right, p.right_gray, cv::COLOR_BGR2GRAY);
        roomsense::testing::PipelineRun run;
        roomsense::testing::run_pipeline(cfg, p, run);
        const app::FrameContext& r = *run.result;
        const cv::Mat peer =
            roomsense::testing::sgbm_sample_disparity(p.left_gray, p.right_gray, cfg.stereo.num_disparities);
        cv::Mat peer_mm(gt.size(), CV_16UC1);
        const auto& g = run.pipeline->geometry();
        algo::disparity_to_depth_mm(peer, g.fx, g.baseline_m, peer_mm);
        const cv::Mat* maps[3] = {&r.depth_mm, &r.depth_dense_mm, &peer_mm};
        std::printf("%-5s", p.name.c_str());
        for (int k = 0; k < 3; ++k) {
            const auto sc = roomsense::testing::score_depth(*maps[k], gt);
            summary[k].add(sc);
            std::printf("   %6.0f mm / %5.1f %%", sc.median_mm, sc.density);
        }
        std::printf("\n");
    }
    for (auto& sm : summary) sm.print();
}

}  // namespace

int main(int argc, char** argv) {
    cv::setNumThreads(0);
    if (argc < 2) {
        std::fprintf(stderr, "usage: roomsense_diffusion_eval DATA_DIR [--set KEY=VALUE ...]\n");
        return 2;
    }
    try {
        app::ConfigStore store;
        for (int i = 2; i + 1 < argc; i += 2)
            if (std::string(argv[i]) == "--set") store.apply_set(argv[i + 1]);
        const app::Config cfg = store.typed();
        const fs::path root = fs::path(argv[1]) / "middlebury";
        std::vector<Pair> pairs;
        for (const char* name : {"tsukuba", "venus", "teddy", "cones"}) {
            Pair p;
            if (load(root / name, p)) pairs.push_back(std::move(p));
            else
                std::printf("%-8s missing files\n", name);
        }
        std::printf("1. Removal (region map from the truth's discontinuities; MSE over the truth's pixels)\n");
        for (const auto& p : pairs) removal(cfg, p);
        std::printf(
            "\n2. Pipeline: dense disparity vs StereoSGBM, bad-2 with missing pixels counted as bad (non-occluded "
            "mask)\n");
        int wins = 0;
        for (const auto& p : pairs) pipeline(cfg, root / p.name, wins);
        std::printf("dense beats StereoSGBM on %d of %zu pairs\n", wins, pairs.size());
        if (fs::is_directory(fs::path(argv[1]) / "dev")) dev(cfg, fs::path(argv[1]) / "dev");
    } catch (const std::exception& e) {
        std::fprintf(stderr, "roomsense_diffusion_eval: %s\n", e.what());
        return 2;
    }
    return 0;
}
