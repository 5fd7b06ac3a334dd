// Numbers from cv::FileStorage nodes, for the key source of the FileStorage readers (calibration_internal.hpp).
#include "hal/calibration/calibration_internal.hpp"

#include <string_view>

namespace roomsense::hal::calibration_detail {
namespace {

// cv::read sizes an !!opencv-matrix from rows and cols (or an n-d "sizes" list) before it counts the
// data: a header is handed to it only when the data fills rows x cols x the channels of dt exactly, so
// that a typo ("cols: u" reads as INT_MAX) cannot make it ask for gigabytes.
bool matrix_header_fits(const cv::FileNode& node) {
    const cv::FileNode rows = node["rows"], cols = node["cols"], dt = node["dt"], data = node["data"];
    if (!rows.isInt() || !cols.isInt() || !dt.isString() || !data.isSeq()) return false;
    const std::string type = static_cast<std::string>(dt);  // "d", "f", "3d": channels, then the element type
    std::size_t i = 0;
    long long channels = 0;
    while (i < type.size() && type[i] >= '0' && type[i] <= '9' && channels <= CV_CN_MAX)
        channels = channels * 10 + (type[i++] - '0');
    if (i == 0) channels = 1;
    if (channels < 1 || channels > CV_CN_MAX || i + 1 != type.size() ||
        std::string_view("ucwsifdh").find(type[i]) == std::string_view::npos)
        return false;
    const long long r = static_cast<int>(rows), c = static_cast<int>(cols);
    const auto n = static_cast<long long>(data.size());
    return r > 0 && c > 0 && r * c <= n && r * c * channels == n;
}

}  // namespace

// Reading numbers from cv::FileStorage nodes in the three shapes real files use: an
// !!opencv-matrix, a plain YAML sequence (thaytan's T), or a {rows, cols, data} map without a
// type tag (ASL's T_BS).
std::optional<cv::Mat> node_matrix(const cv::FileNode& node) {
    if (node.empty() || node.isNone()) return std::nullopt;
    cv::Mat m;
    if (node.isMap()) {
        if (!node["dt"].empty()) {
            if (!matrix_header_fits(node)) return std::nullopt;
            try {
                node >> m;  // throws on a malformed !!opencv-matrix (missing data, wrong count, ...)
            } catch (const cv::Exception&) {
                return std::nullopt;
            }
            if (m.empty()) return std::nullopt;
            m.convertTo(m, CV_64F);
            return m;
        }
        const cv::FileNode data = node["data"];
        if (data.empty() || !data.isSeq()) return std::nullopt;
        std::vector<double> values;
        for (const auto& v : data) {
            if (!v.isReal() && !v.isInt()) return std::nullopt;
            values.push_back(static_cast<double>(v));
        }
        const int rows = node["rows"].empty() ? 1 : static_cast<int>(node["rows"]);
        const int cols = node["cols"].empty() ? static_cast<int>(values.size()) : static_cast<int>(node["cols"]);
        if (rows <= 0 || cols <= 0 || static_cast<std::size_t>(rows) * cols != values.size()) return std::nullopt;
        return cv::Mat(values, true).reshape(1, rows);
    }
    if (node.isSeq()) {
        std::vector<double> values;
        for (const auto& v : node) {
            if (!v.isReal() && !v.isInt()) return std::nullopt;
            values.push_back(static_cast<double>(v));
        }
        if (values.empty()) return std::nullopt;
        return cv::Mat(values, true).reshape(1, 1);
    }
    if (node.isReal() || node.isInt()) return cv::Mat(1, 1, CV_64F, cv::Scalar(static_cast<double>(node)));
    return std::nullopt;
}

}  // namespace roomsense::hal::calibration_detail
