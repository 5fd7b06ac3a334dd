// roomsense_edges_eval: the edges stage's classes (seed 002: occluding front / back, convex, concave)
// against the rendered dev rooms' truth.
// usage: roomsense_edges_eval DATA_DIR [--set KEY=VALUE ...] [--out DIR]
// Truth edges, per DATA_DIR/dev/d* frame: every pixel of a 4-neighbour pair of different instances
// (instances.png) with a truth depth; occluding where the depth jumps by more than 5 % of Z and 3 cm
// (the nearer pixel front, the farther back), else a crease, concave where the true disparity
// (fx B / Z) has a positive second difference across the pair at 4 px, convex where negative, none
// where it is under 0.005 px/px (a planar boundary: not a depth edge). A pixel labelled class c is
// right (precision) when a truth pixel of class c is within 2 px (Chebyshev); a truth pixel is found
// (recall) when a labelled pixel of its class is within 2 px. Per room and pooled over the rooms, for
// the pipeline's edges (our depth) and for the same DepthEdges on the true disparity (the method's
// bound with perfect depth). --out DIR writes each room's class views (ours, on truth, the truth).
#include "algo/core/arena.hpp"
#include "algo/geometry/depth_edges.hpp"
#include "app/config.hpp"
#include "app/dump_views.hpp"
#include "tests/support/middlebury.hpp"

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

using namespace roomsense;
namespace fs = std::filesystem;

namespace {

// The scored classes: occluding (front or back), front, back, convex, concave.
constexpr int kScored = 5;
const char* const kNames[kScored] = {"occluding", "occ_front", "occ_back", "convex", "concave"};

cv::Mat class_mask(const cv::Mat& labels, int scored) {
    switch (scored) {
        case 0: return (labels == algo::kEdgeOccludingFront) | (labels == algo::kEdgeOccludingBack);
        case 1: return labels == algo::kEdgeOccludingFront;
        case 2: return labels == algo::kEdgeOccludingBack;
        case 3: return labels == algo::kEdgeConvex;
        default: return labels == algo::kEdgeConcave;
    }
}

struct Counts {
    std::array<long, kScored> labelled{}, right{}, truth{}, found{};
    void add(const Counts& o) {
        for (int c = 0; c < kScored; ++c)
            labelled[c] += o.labelled[c], right[c] += o.right[c], truth[c] += o.truth[c], found[c] += o.found[c];
    }
};

Counts score(const cv::Mat& ours, const cv::Mat& truth) {
    Counts n;
    const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5));  // 2 px tolerance
    for (int c = 0; c < kScored; ++c) {
        const cv::Mat o = class_mask(ours, c), t = class_mask(truth, c);
        cv::Mat o_near, t_near;
        cv::dilate(o, o_near, kernel);
        cv::dilate(t, t_near, kernel);
        n.labelled[c] = cv::countNonZero(o);
        n.right[c] = cv::countNonZero(o & t_near);
        n.truth[c] = cv::countNonZero(t);
        n.found[c] = cv::countNonZero(t & o_near);
    }
    return n;
}

// Truth classes from instances, depth (mm) and the true disparity (px).
cv::Mat truth_edges(const cv::Mat& instances, const cv::Mat& depth_mm, const cv::Mat& disparity) {
    constexpr int kScale = 4;
    constexpr double kPlanarSlopeChange = 0.005;  // px/px
    cv::Mat labels(instances.size(), CV_8UC1, cv::Scalar(0));
    const int W = instances.cols, H = instances.rows;
    auto d = [&](int x, int y) { return disparity.at<float>(y, x); };
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{0, 1}}) {
                const int qx = x + dx, qy = y + dy;
                if (qx >= W || qy >= H) continue;
                if (instances.at<std::uint16_t>(y, x) == instances.at<std::uint16_t>(qy, qx)) continue;
                const double zp = depth_mm.at<std::uint16_t>(y, x), zq = depth_mm.at<std::uint16_t>(qy, qx);
                if (zp <= 0 || zq <= 0) continue;
                auto& lp = labels.at<std::uint8_t>(y, x);
                auto& lq = labels.at<std::uint8_t>(qy, qx);
                if (std::fabs(zp - zq) > 0.05 * std::min(zp, zq) && std::fabs(zp - zq) > 30.0) {
                    const bool p_front = zp < zq;
                    auto set = [](std::uint8_t& l, bool front) {
                        if (front) l = algo::kEdgeOccludingFront;
                        else if (l != algo::kEdgeOccludingFront)
                            l = algo::kEdgeOccludingBack;
                    };
                    set(lp, p_front);
                    set(lq, !p_front);
                    continue;
                }
                const int ax = x - kScale * dx, ay = y - kScale * dy, bx = qx + kScale * dx, by = qy + kScale * dy;
                if (ax < 0 || ay < 0 || bx >= W || by >= H) continue;
                if (d(ax, ay) <= 0 || d(bx, by) <= 0) continue;
                const double second = d(ax, ay) + d(bx, by) - d(x, y) - d(qx, qy);
                if (std::fabs(second) < kPlanarSlopeChange * kScale) continue;
                const std::uint8_t c = second > 0 ? algo::kEdgeConcave : algo::kEdgeConvex;
                for (std::uint8_t* l : {&lp, &lq})
                    if (*l == 0) *l = c;
            }
    return labels;
}

void print_row(const char* room, const char* what, const Counts& n) {
    std::printf("%-6s %-6s", room, what);
    for (int c = 0; c < kScored; ++c) {
        const double p = n.labelled[c] ? static_cast<double>(n.right[c]) / static_cast<double>(n.labelled[c]) : 0;
        const double r = n.truth[c] ? static_cast<double>(n.found[c]) / static_cast<double>(n.truth[c]) : 0;
        std::printf(" | %5.3f %5.3f %6ld", p, r, n.truth[c]);
    }
    std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
    cv::setNumThreads(0);
    if (argc < 2) {
        std::fprintf(stderr, "usage: roomsense_edges_eval DATA_DIR [--set KEY=VALUE ...] [--out DIR]\n");
        return 2;
    }
    try {
        app::ConfigStore store;
        fs::path out;
        for (int i = 2; i < argc; i += 2) {
            const std::string flag = argv[i];
            if (i + 1 >= argc || (flag != "--set" && flag != "--out"))
                throw std::invalid_argument("unknown or incomplete option '" + flag +
                                            "' (expected --set KEY=VALUE or --out DIR)");
            if (flag == "--set") store.apply_set(argv[i + 1]);
            else
                out = argv[i + 1];
        }
        const app::Config cfg = store.typed();
        std::vector<fs::path> rooms;
        const fs::path dev = fs::path(argv[1]) / "dev";
        if (fs::is_directory(dev))
            for (const auto& e : fs::directory_iterator(dev))
                if (e.is_directory() && fs::exists(e.path() / "instances.png")) rooms.push_back(e.path());
        std::sort(rooms.begin(), rooms.end());
        std::printf("depth edges vs the truth (2 px tolerance): per class precision recall truth-pixels\n");
        std::printf("%-6s %-6s", "room", "depth");
        for (int c = 0; c < kScored; ++c) std::printf(" | %-19s", kNames[c]);
        std::printf("\n");
        Counts ours_all, truth_all;
        for (const auto& dir : rooms) {
            testing::MiddleburyPair p;
            p.dir = dir;
            p.name = dir.filename().string();
            p.left = cv::imread((dir / "left.png").string(), cv::IMREAD_COLOR);
            p.right = cv::imread((dir / "right.png").string(), cv::IMREAD_COLOR);
            const cv::Mat depth = cv::imread((dir / "depth.png").string(), cv::IMREAD_UNCHANGED);
            const cv::Mat instances = cv::imread((dir / "instances.png").string(), cv::IMREAD_UNCHANGED);
            if (p.left.empty() || p.right.empty() || depth.type() != CV_16UC1 || instances.type() != CV_16UC1) continue;
            testing::PipelineRun run;
            testing::run_pipeline(cfg, p, run);
            const app::FrameContext& r = *run.result;
            if (!r.edges_found) throw std::runtime_error("the pipeline did not run the edges stage (diffusion off?)");
            const auto& g = run.pipeline->geometry();
            cv::Mat true_px(depth.size(), CV_32FC1, cv::Scalar(0));
            for (int y = 0; y < depth.rows; ++y)
                for (int x = 0; x < depth.cols; ++x) {
                    const int z = depth.at<std::uint16_t>(y, x);
                    if (z > 0) true_px.at<float>(y, x) = static_cast<float>(g.fx * g.baseline_m * 1000.0 / z);
                }
            algo::Arena arena(std::size_t{64} << 20, "eval");
            algo::DepthEdges edges(cfg.edges, depth.size(), arena);
            cv::Mat on_truth(depth.size(), CV_8UC1), regions(depth.size(), CV_16UC1);
            edges.run(true_px, on_truth, regions);
            const cv::Mat truth = truth_edges(instances, depth, true_px);
            const Counts ours = score(r.edge_labels, truth), bound = score(on_truth, truth);
            ours_all.add(ours);
            truth_all.add(bound);
            print_row(p.name.c_str(), "ours", ours);
            print_row(p.name.c_str(), "true", bound);
            if (!out.empty()) {
                fs::create_directories(out);
                cv::imwrite((out / (p.name + "_ours.png")).string(), app::edge_class_view(r.edge_labels));
                cv::imwrite((out / (p.name + "_on_truth.png")).string(), app::edge_class_view(on_truth));
                cv::imwrite((out / (p.name + "_truth.png")).string(), app::edge_class_view(truth));
            }
        }
        print_row("all", "ours", ours_all);
        print_row("all", "true", truth_all);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "roomsense_edges_eval: %s\n", e.what());
        return 2;
    }
    return 0;
}
