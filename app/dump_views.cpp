#include "app/dump_views.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <iterator>

namespace roomsense::app {

cv::Mat scaled_view(const cv::Mat& values, const cv::Mat& invalid, double lo, double hi, const char* unit) {
    constexpr int kBarPx = 28;
    cv::Mat as_float, grey, colour;
    values.convertTo(as_float, CV_32F);
    const double span = hi > lo ? hi - lo : 1.0;
    as_float.convertTo(grey, CV_8U, 255.0 / span, -lo * 255.0 / span);
    cv::applyColorMap(grey, colour, cv::COLORMAP_TURBO);
    colour.setTo(cv::Scalar::all(0), invalid);

    cv::Mat view(colour.rows + kBarPx, colour.cols, CV_8UC3, cv::Scalar::all(0));
    colour.copyTo(view(cv::Rect(0, 0, colour.cols, colour.rows)));
    cv::Mat ramp(1, colour.cols, CV_8U), ramp_colour;
    for (int x = 0; x < colour.cols; ++x)
        ramp.at<std::uint8_t>(0, x) = static_cast<std::uint8_t>(255 * x / std::max(1, colour.cols - 1));
    cv::applyColorMap(ramp, ramp_colour, cv::COLORMAP_TURBO);
    cv::resize(ramp_colour, view(cv::Rect(0, colour.rows, colour.cols, kBarPx / 2)), cv::Size(colour.cols, kBarPx / 2),
               0, 0, cv::INTER_NEAREST);
    char text[64];
    const int baseline_y = colour.rows + kBarPx - 3;
    std::snprintf(text, sizeof text, "%.3g %s", lo, unit);
    cv::putText(view, text, cv::Point(2, baseline_y), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar::all(255), 1,
                cv::LINE_AA);
    std::snprintf(text, sizeof text, "%.3g %s (black: none)", hi, unit);
    int text_base = 0;
    const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, 0.4, 1, &text_base);
    cv::putText(view, text, cv::Point(std::max(0, colour.cols - size.width - 2), baseline_y), cv::FONT_HERSHEY_SIMPLEX,
                0.4, cv::Scalar::all(255), 1, cv::LINE_AA);
    return view;
}

double view_top(const cv::Mat& values, const cv::Mat& invalid, double min_hi) {
    double top = 0;
    cv::minMaxLoc(values, nullptr, &top, nullptr, nullptr, invalid == 0);
    return std::max(top, min_hi);
}

cv::Mat label_view(const cv::Mat& ids) {
    cv::Mat view(ids.size(), CV_8UC3);
    for (int y = 0; y < ids.rows; ++y) {
        const auto* id = ids.ptr<std::uint16_t>(y);
        auto* out = view.ptr<cv::Vec3b>(y);
        for (int x = 0; x < ids.cols; ++x) {
            // A multiplicative hash spreads neighbouring ids over distant colours; 0 (none) stays black.
            const std::uint32_t h = id[x] == 0 ? 0u : (static_cast<std::uint32_t>(id[x]) * 2654435761u) | 0x404040u;
            out[x] = cv::Vec3b(static_cast<std::uint8_t>(h), static_cast<std::uint8_t>(h >> 8),
                               static_cast<std::uint8_t>(h >> 16));
        }
    }
    return view;
}

cv::Scalar class_colour(int label) {
    // BGR: unknown black, wall blue, floor brown, ceiling light grey, beyond an opening magenta, door
    // orange, clutter green, window cyan.
    static const cv::Scalar kColours[8] = {{0, 0, 0},     {200, 120, 40}, {40, 90, 160}, {210, 210, 210},
                                           {200, 60, 200}, {0, 140, 255},  {60, 180, 60}, {230, 230, 0}};
    return label >= 0 && label < 8 ? kColours[label] : cv::Scalar(255, 255, 255);
}

cv::Mat class_view(const cv::Mat& labels) {
    static const char* kNames[8] = {"unknown", "wall", "floor", "ceiling", "beyond", "door", "clutter", "window"};
    const int bar = 22;
    cv::Mat view(labels.rows + bar, labels.cols, CV_8UC3, cv::Scalar(0, 0, 0));
    for (int y = 0; y < labels.rows; ++y) {
        const auto* l = labels.ptr<std::uint8_t>(y);
        auto* out = view.ptr<cv::Vec3b>(y);
        for (int x = 0; x < labels.cols; ++x) {
            const cv::Scalar c = class_colour(l[x]);
            out[x] = cv::Vec3b(static_cast<std::uint8_t>(c[0]), static_cast<std::uint8_t>(c[1]),
                               static_cast<std::uint8_t>(c[2]));
        }
    }
    const int step = std::max(1, labels.cols / 8);
    for (int i = 0; i < 8; ++i) {
        const cv::Point at(i * step + 2, labels.rows + 4);
        cv::rectangle(view, at, at + cv::Point(12, 12), class_colour(i), cv::FILLED);
        cv::putText(view, kNames[i], at + cv::Point(15, 11), cv::FONT_HERSHEY_PLAIN, 0.8, cv::Scalar(255, 255, 255));
    }
    return view;
}

cv::Mat edge_class_view(const cv::Mat& classes) {
    static const cv::Vec3b kColours[] = {{0, 0, 0}, {0, 0, 255}, {0, 0, 128}, {255, 96, 0}, {0, 230, 255}};
    cv::Mat view(classes.size(), CV_8UC3);
    for (int y = 0; y < classes.rows; ++y) {
        const auto* c = classes.ptr<std::uint8_t>(y);
        auto* out = view.ptr<cv::Vec3b>(y);
        for (int x = 0; x < classes.cols; ++x) out[x] = c[x] < std::size(kColours) ? kColours[c[x]] : cv::Vec3b(255, 255, 255);
    }
    return view;
}

}  // namespace roomsense::app
