// roomsense_segment_eval: the wall-like mask of the colour-image stages against labelled rooms.
// usage: roomsense_segment_eval DATA_DIR [--set KEY=VALUE ...] [--out DIR] [--fh-k K] [--drop-class CODE ...]
//   DATA_DIR/dev/d*: mislabelled pixels (mask XOR ground truth wall|floor|ceiling) of ours with
//   reflectance-only gradients, ours with full gradients, and OpenCV ximgproc's Felzenszwalb-Huttenlocher
//   segmentation followed by the same texture step (seed 000's comparison); then the totals if each
//   method's regions were labelled by the truth (what any texture step could reach with them), over all
//   regions and over those above the texture step's span only; where the mislabelled pixels are, by
//   the truth's class (ours and FH). RS_DEBUG=1 prints every candidate region's
//   features, score and share of truth.
//   DATA_DIR/rgbd/nyuv2_labeled_samples/vainf_train_idx0003: the same figures on a real office frame
//   (NYU40: 1 wall, 2 floor, 22 ceiling). --out DIR writes each frame's masks and regions as PNGs to look at,
//   and NAME_errors.png: ours right (green), marked wrongly (red), missed (blue). --fh-k sets FH's k (300).
//   --drop-class CODE (4..7, repeatable) takes the dev truth's pixels of that class out of every mask
//   before counting: what a later stage that found them (doors, openings) would buy. Last, the whole
//   pipeline on each dev frame: its wall-like mask as the texture stage leaves it and as the doors stage
//   leaves it (the doors' and openings' pixels taken out), against the same FH total.
#include "algo/core/arena.hpp"
#include "algo/image/reflectance.hpp"
#include "algo/image/segmenter.hpp"
#include "algo/image/texture.hpp"
#include "app/config.hpp"
#include "app/reflectance_image.hpp"
#include "app/session.hpp"

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/segmentation.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

using namespace roomsense;
namespace fs = std::filesystem;

namespace {

struct Masks {
    cv::Mat reflectance, full, fh, regions_reflectance, regions_fh, reflectance_image;
    int regions_r = 0, regions_full = 0, regions_f = 0;
    cv::Mat regions_full_map;
};

static cv::Mat g_truth;
Masks run_all(const app::Config& cfg, const cv::Mat& bgr, float fh_k) {
    algo::Arena arena(256u << 20, "eval");
    Masks m;
    for (const bool reflectance_only : {true, false}) {
        algo::ReflectanceConfig rc = cfg.reflectance;
        rc.reflectance_only = reflectance_only;
        algo::ReflectanceGradients gradients(rc, bgr.size(), arena);
        algo::Segmenter segmenter(cfg.segment, bgr.size(), arena);
        algo::WallTexture texture(cfg.texture, bgr.size(), arena);
        cv::Mat regions(bgr.size(), CV_16UC1), mask(bgr.size(), CV_8UC1);
        gradients.run(bgr);
        const auto st = segmenter.run(gradients.gradient_x(), gradients.gradient_y(), gradients.chroma_r(),
                                      gradients.chroma_g(), regions);
        const int nc = texture.run(gradients.smoothed_gray(), regions, st.regions, mask);
        if (std::getenv("RS_DEBUG"))
            for (int k = 0; k < nc; ++k) {
                const auto& c = texture.candidates()[k];
                int in_truth = 0;
                if (!g_truth.empty()) in_truth = cv::countNonZero(g_truth & (regions == c.label));
                std::printf(
                    "   truth %.2f %s region %d area %d grey %.0f H %.3f C %.4f R %.3f%s U %.3f E %.2f score %.2f %s\n",
                    static_cast<double>(in_truth) / c.area, reflectance_only ? "refl" : "full", c.label, c.area,
                    c.mean_grey, c.homogeneity, c.contrast, c.correlation, c.correlation_defined ? "" : "(undef)",
                    c.energy, c.entropy, c.score, c.wall_like ? "WALL" : "");
            }
        if (reflectance_only) {
            m.reflectance = mask, m.regions_reflectance = regions, m.regions_r = st.regions;
            app::reconstruct_reflectance(gradients.gradient_x(), gradients.gradient_y(), m.reflectance_image);
        } else
            m.full = mask, m.regions_full = st.regions, m.regions_full_map = regions;
    }
    // Felzenszwalb-Huttenlocher on the same bilateral-filtered image, then the same texture step.
    algo::ReflectanceGradients gradients(cfg.reflectance, bgr.size(), arena);
    gradients.run(bgr);
    cv::Mat smoothed_bgr;
    cv::cvtColor(gradients.smoothed_gray(), smoothed_bgr, cv::COLOR_GRAY2BGR);
    auto fh = cv::ximgproc::segmentation::createGraphSegmentation(
        0.5, fh_k, static_cast<int>(0.0005 * static_cast<double>(bgr.total())) + 1);
    cv::Mat labels32;
    fh->processImage(bgr, labels32);
    double max_label = 0;
    cv::minMaxLoc(labels32, nullptr, &max_label);
    cv::Mat regions(bgr.size(), CV_16UC1);
    labels32.convertTo(regions, CV_16U, 1, 1);  // FH labels from 0; ours from 1
    m.regions_f = static_cast<int>(max_label) + 1;
    algo::WallTexture texture(cfg.texture, bgr.size(), arena);
    m.fh.create(bgr.size(), CV_8UC1);
    texture.run(gradients.smoothed_gray(), regions, std::min(m.regions_f, 65535), m.fh);
    m.regions_fh = regions;
    return m;
}

int mislabelled(const cv::Mat& mask, const cv::Mat& truth, const cv::Mat& evaluated) {
    int n = 0;
    for (int y = 0; y < mask.rows; ++y)
        for (int x = 0; x < mask.cols; ++x)
            if (evaluated.at<std::uint8_t>(y, x))
                n += (mask.at<std::uint8_t>(y, x) != 0) != (truth.at<std::uint8_t>(y, x) != 0);
    return n;
}

// Where a mask's mislabelled pixels are, by the truth's class: [1..3] wall, floor, ceiling missed;
// [4..7] seen through an opening, closed door, furniture, window marked; [0] void marked.
void add_breakdown(const cv::Mat& mask, const cv::Mat& labels, long* by_class) {
    for (int y = 0; y < mask.rows; ++y)
        for (int x = 0; x < mask.cols; ++x) {
            const int c = labels.at<std::uint8_t>(y, x);
            const bool wall_like = c >= 1 && c <= 3, marked = mask.at<std::uint8_t>(y, x) != 0;
            if (wall_like != marked && c < 8) ++by_class[c];
        }
}

// The fewest mislabelled pixels any labelling of whole regions could reach (each region labelled as
// most of its pixels are): how well the regions themselves follow the truth, whatever the texture step.
// With min_span, the truth pixels in regions at or below it (which the span rule rejects) are added to
// *below_span.
long best_possible(const cv::Mat& regions, const cv::Mat& truth, const cv::Mat& evaluated, double min_span = 0,
                   long* below_span = nullptr) {
    std::vector<long> in(65536, 0), all(65536, 0);
    for (int y = 0; y < regions.rows; ++y)
        for (int x = 0; x < regions.cols; ++x) {
            if (!evaluated.at<std::uint8_t>(y, x)) continue;
            const auto r = regions.at<std::uint16_t>(y, x);
            ++all[r];
            in[r] += truth.at<std::uint8_t>(y, x) != 0;
        }
    long n = 0;
    for (std::size_t r = 0; r < in.size(); ++r) {
        const bool above = static_cast<double>(all[r]) > min_span;
        n += above ? std::min(in[r], all[r] - in[r]) : in[r];
        if (!above && below_span != nullptr) *below_span += in[r];
    }
    return n;
}

void write_look(const fs::path& out, const std::string& name, const cv::Mat& bgr, const Masks& m,
                const cv::Mat& truth) {
    if (out.empty()) return;
    fs::create_directories(out);
    cv::imwrite((out / (name + "_mask_reflectance.png")).string(), m.reflectance);
    cv::imwrite((out / (name + "_mask_full.png")).string(), m.full);
    cv::imwrite((out / (name + "_mask_fh.png")).string(), m.fh);
    cv::imwrite((out / (name + "_reflectance.png")).string(), m.reflectance_image);
    cv::Mat overlay = bgr.clone();
    for (int y = 0; y < bgr.rows; ++y)
        for (int x = 0; x < bgr.cols; ++x) {
            const bool border = (x + 1 < bgr.cols && m.regions_reflectance.at<std::uint16_t>(y, x) !=
                                                         m.regions_reflectance.at<std::uint16_t>(y, x + 1)) ||
                                (y + 1 < bgr.rows && m.regions_reflectance.at<std::uint16_t>(y, x) !=
                                                         m.regions_reflectance.at<std::uint16_t>(y + 1, x));
            auto& px = overlay.at<cv::Vec3b>(y, x);
            if (border) px = cv::Vec3b(0, 0, 255);
            else if (m.reflectance.at<std::uint8_t>(y, x))
                px = cv::Vec3b(static_cast<std::uint8_t>(px[0] / 2), static_cast<std::uint8_t>(px[1] / 2 + 127),
                               static_cast<std::uint8_t>(px[2] / 2));
        }
    cv::imwrite((out / (name + "_overlay.png")).string(), overlay);
    // Errors of ours (reflectance-only): green = wall-like and right, red = marked but not wall, floor or
    // ceiling, blue = wall, floor or ceiling missed; the image dimmed elsewhere.
    if (truth.empty()) return;
    cv::Mat errors = bgr / 3;
    for (int y = 0; y < bgr.rows; ++y)
        for (int x = 0; x < bgr.cols; ++x) {
            const bool marked = m.reflectance.at<std::uint8_t>(y, x) != 0, wall = truth.at<std::uint8_t>(y, x) != 0;
            auto& px = errors.at<cv::Vec3b>(y, x);
            if (marked && wall) px[1] = static_cast<std::uint8_t>(px[1] + 128);
            else if (marked)
                px[2] = 255;
            else if (wall)
                px[0] = 255;
        }
    cv::imwrite((out / (name + "_errors.png")).string(), errors);
}

}  // namespace

int main(int argc, char** argv) {
    cv::setNumThreads(0);
    if (argc < 2) {
        std::fprintf(stderr,
                     "usage: roomsense_segment_eval DATA_DIR [--set KEY=VALUE ...] [--out DIR] [--fh-k K] "
                     "[--drop-class CODE ...]\n");
        return 2;
    }
    try {
        app::ConfigStore store;
        fs::path out;
        float fh_k = 300.0f;  // OpenCV's and Felzenszwalb-Huttenlocher's usual k (colour differences x pixels)
        std::vector<int> drop_classes;
        for (int i = 2; i < argc; i += 2) {
            const std::string flag = argv[i];
            if (i + 1 >= argc || (flag != "--set" && flag != "--out" && flag != "--fh-k" && flag != "--drop-class"))
                throw std::invalid_argument("unknown or incomplete option '" + flag +
                                            "' (expected --set KEY=VALUE, --out DIR, --fh-k K or --drop-class CODE)");
            if (flag == "--set") store.apply_set(argv[i + 1]);
            else if (flag == "--drop-class") {
                const std::string v = argv[i + 1];
                if (v.size() != 1 || v[0] < '4' || v[0] > '7')
                    throw std::invalid_argument(
                        "--drop-class: value '" + v +
                        "' is not a class code 4..7 (4 seen through an opening, 5 closed door, 6 furniture, 7 window)");
                drop_classes.push_back(v[0] - '0');
            } else if (flag == "--out")
                out = argv[i + 1];
            else {
                char* end = nullptr;
                const double k = std::strtod(argv[i + 1], &end);
                if (end == argv[i + 1] || *end != '\0' || !(k > 0 && k < 1e7))
                    throw std::invalid_argument(std::string("--fh-k: value '") + argv[i + 1] +
                                                "' is not a number in (0, 1e7)");
                fh_k = static_cast<float>(k);
            }
        }
        const app::Config cfg = store.typed();
        const fs::path data(argv[1]);
        std::printf("mislabelled pixels (wall-like mask XOR truth wall|floor|ceiling), regions in brackets\n");
        std::printf("%-8s %9s %22s %22s %22s %8s\n", "frame", "pixels", "ours reflectance-only", "ours full gradients",
                    "FH + texture", "ours/FH");
        long where_r[8] = {}, where_fh[8] = {};
        long total_r = 0, total_full = 0, total_fh = 0, best_r = 0, best_full = 0, best_fh = 0, span_r = 0,
             span_full = 0, span_fh = 0, small_r = 0, small_fh = 0;
        std::vector<fs::path> scenes;
        if (fs::is_directory(data / "dev"))
            for (const auto& e : fs::directory_iterator(data / "dev"))
                if (e.is_directory()) scenes.push_back(e.path());
        std::sort(scenes.begin(), scenes.end());
        for (const auto& dir : scenes) {
            const cv::Mat bgr = cv::imread((dir / "left.png").string(), cv::IMREAD_COLOR);
            const cv::Mat labels = cv::imread((dir / "labels.png").string(), cv::IMREAD_UNCHANGED);
            if (bgr.empty() || labels.empty()) continue;
            cv::Mat truth = (labels == 1) | (labels == 2) | (labels == 3);
            const cv::Mat evaluated(labels.size(), CV_8UC1, cv::Scalar(1));
            g_truth = truth;
            Masks m = run_all(cfg, bgr, fh_k);
            // What a later stage that found these classes would buy: their pixels taken out of every mask.
            for (const int c : drop_classes)
                for (cv::Mat* mask : {&m.reflectance, &m.full, &m.fh}) mask->setTo(0, labels == c);
            const int a = mislabelled(m.reflectance, truth, evaluated), b = mislabelled(m.full, truth, evaluated),
                      c = mislabelled(m.fh, truth, evaluated);
            total_r += a, total_full += b, total_fh += c;
            add_breakdown(m.reflectance, labels, where_r);
            add_breakdown(m.fh, labels, where_fh);
            best_r += best_possible(m.regions_reflectance, truth, evaluated),
                best_full += best_possible(m.regions_full_map, truth, evaluated),
                best_fh += best_possible(m.regions_fh, truth, evaluated);
            const double span = cfg.texture.min_span_fraction * static_cast<double>(bgr.total());
            span_r += best_possible(m.regions_reflectance, truth, evaluated, span, &small_r),
                span_full += best_possible(m.regions_full_map, truth, evaluated, span);
            span_fh += best_possible(m.regions_fh, truth, evaluated, span, &small_fh);
            std::printf("%-8s %9zu %14d [%5d] %14d [%5d] %14d [%5d] %8.2f\n", dir.filename().string().c_str(),
                        bgr.total(), a, m.regions_r, b, m.regions_full, c, m.regions_f,
                        static_cast<double>(a) / std::max(c, 1));
            write_look(out, dir.filename().string(), bgr, m, truth);
        }
        if (!scenes.empty())
            std::printf(
                "dev total: ours %ld, full gradients %ld, FH %ld mislabelled: ours / FH = %.2f (target <= 0.50), "
                "reflectance-only / full = %.2f\n",
                total_r, total_full, total_fh,
                static_cast<double>(total_r) / static_cast<double>(std::max(total_fh, 1L)),
                static_cast<double>(total_r) / static_cast<double>(std::max(total_full, 1L)));
        if (!scenes.empty())
            std::printf(
                "dev total, the regions labelled by the truth (the best any texture step could do): ours %ld, full "
                "gradients %ld, FH %ld\n",
                best_r, best_full, best_fh);
        if (!scenes.empty())
            std::printf(
                "dev total, the regions labelled by the truth, only those above the texture step's span: ours %ld, "
                "full gradients %ld, FH %ld "
                "(of which wall, floor and ceiling pixels in regions below the span: ours %ld, FH %ld)\n",
                span_r, span_full, span_fh, small_r, small_fh);
        if (!scenes.empty())
            for (const auto& [name, w] : {std::pair{"ours", where_r}, std::pair{"FH", where_fh}})
                std::printf(
                    "dev total, %s, where: missed wall %ld, floor %ld, ceiling %ld; marked seen-through-opening %ld, "
                    "closed door %ld, furniture %ld, window %ld\n",
                    name, w[1], w[2], w[3], w[4], w[5], w[6], w[7]);
        // The pipeline itself: the texture stage's mask, and the doors stage's (less doors and openings).
        long total_stage = 0, total_doors = 0, removed_right = 0, removed_wrong = 0;
        for (const auto& dir : scenes) {
            const cv::Mat labels = cv::imread((dir / "labels.png").string(), cv::IMREAD_UNCHANGED);
            if (labels.empty()) continue;
            const cv::Mat truth = (labels == 1) | (labels == 2) | (labels == 3);
            const cv::Mat evaluated(labels.size(), CV_8UC1, cv::Scalar(1));
            app::Session session(cfg, dir.string());
            hal::StereoFrame frame;
            if (session.source().next(frame) != hal::NextResult::Frame) continue;
            const algo::FrameContext& r = session.pipeline().process(frame, session.telemetry());
            if (!r.valid || !r.segmented) continue;
            const cv::Mat after = r.wall_mask_doors.empty() ? r.wall_mask : r.wall_mask_doors;
            const int a = mislabelled(r.wall_mask, truth, evaluated), b = mislabelled(after, truth, evaluated);
            total_stage += a, total_doors += b;
            const cv::Mat removed = (r.wall_mask != 0) & (after == 0);
            removed_right += cv::countNonZero(removed & ~truth), removed_wrong += cv::countNonZero(removed & truth);
            std::printf("%-8s pipeline: texture stage %d, after the doors stage %d mislabelled\n",
                        dir.filename().string().c_str(), a, b);
        }
        if (!scenes.empty())
            std::printf(
                "dev total, the pipeline: texture stage %ld, after the doors stage %ld mislabelled: / FH = %.2f and "
                "%.2f (target <= 0.50); the doors stage took %ld pixels out of the mask rightly, %ld wrongly\n",
                total_stage, total_doors, static_cast<double>(total_stage) / static_cast<double>(std::max(total_fh, 1L)),
                static_cast<double>(total_doors) / static_cast<double>(std::max(total_fh, 1L)), removed_right,
                removed_wrong);
        const fs::path nyu = data / "rgbd" / "nyuv2_labeled_samples" / "vainf_train_idx0003";
        const cv::Mat nyu_bgr = cv::imread((nyu / "image.png").string(), cv::IMREAD_COLOR);
        const cv::Mat nyu_labels = cv::imread((nyu / "label40_ids_decoded.png").string(), cv::IMREAD_UNCHANGED);
        if (!nyu_bgr.empty() && !nyu_labels.empty()) {
            cv::Mat truth = (nyu_labels == 1) | (nyu_labels == 2) | (nyu_labels == 22);
            const cv::Mat evaluated = nyu_labels != 0;
            g_truth = truth;
            const Masks m = run_all(cfg, nyu_bgr, fh_k);
            const cv::Mat door = nyu_labels == 8;
            std::printf("nyu0003  %9zu %14d [%5d] %14d [%5d] %14d [%5d]   (labelled pixels only)\n", nyu_bgr.total(),
                        mislabelled(m.reflectance, truth, evaluated), m.regions_r,
                        mislabelled(m.full, truth, evaluated), m.regions_full, mislabelled(m.fh, truth, evaluated),
                        m.regions_f);
            std::printf(
                "nyu0003: wall pixels marked wall-like %.1f %%, door pixels marked wall-like %.1f %%, other objects "
                "marked %.1f %%\n",
                100.0 * cv::countNonZero(m.reflectance & (nyu_labels == 1)) /
                    std::max(1, cv::countNonZero(nyu_labels == 1)),
                100.0 * cv::countNonZero(m.reflectance & door) / std::max(1, cv::countNonZero(door)),
                100.0 * cv::countNonZero(m.reflectance & evaluated & ~truth & ~door) /
                    std::max(1, cv::countNonZero(evaluated & ~truth & ~door)));
            write_look(out, "nyu0003", nyu_bgr, m, truth);
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "roomsense_segment_eval: %s\n", e.what());
        return 2;
    }
    return 0;
}
