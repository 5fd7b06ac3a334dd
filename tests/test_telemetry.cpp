#include "app/json_line.hpp"
#include "app/telemetry.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

using roomsense::app::LatencyHistogram;

TEST(LatencyHistogram, QuantilesWithinTwoPercentOfExact) {
    std::mt19937_64 rng(42);
    std::lognormal_distribution<double> dist(std::log(3e6), 0.8);  // around 3 ms, long tail
    LatencyHistogram h;
    std::vector<std::int64_t> values;
    for (int i = 0; i < 20000; ++i) {
        const auto v = static_cast<std::int64_t>(dist(rng));
        values.push_back(v);
        h.record(v);
    }
    std::sort(values.begin(), values.end());
    for (double q : {0.5, 0.9, 0.99}) {
        const auto exact = static_cast<double>(
            values[static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size()))) - 1]);
        EXPECT_NEAR(static_cast<double>(h.quantile_ns(q)), exact, 0.02 * exact) << "q " << q;
    }
    EXPECT_EQ(h.max_ns(), values.back());
    EXPECT_EQ(h.count(), values.size());
}

TEST(LatencyHistogram, SmallValuesAreExactAndEmptyIsZero) {
    LatencyHistogram h;
    EXPECT_EQ(h.quantile_ns(0.5), 0);
    for (int us : {10, 20, 30}) h.record(us * 1000);
    EXPECT_NEAR(static_cast<double>(h.quantile_ns(0.5)), 20000.0, 1000.0);
    EXPECT_EQ(h.max_ns(), 30000);
}

TEST(JsonLine, WritesValidJsonWithEscapes) {
    roomsense::app::JsonLine line;
    line.clear();
    line.begin_object();
    line.field("frame", std::uint64_t{3});
    line.field("valid", false);
    line.field("reason", "left image \"a\\b\".png:\n bad");
    line.begin_object("timing_ms");
    line.field("acquire", 1.23456, 3);
    line.field("nan", std::nan(""), 3);
    line.end_object();
    line.end_object();
    EXPECT_FALSE(line.overflow());
    EXPECT_STREQ(line.data(),
                 "{\"frame\": 3, \"valid\": false, \"reason\": \"left image \\\"a\\\\b\\\".png:\\n bad\", "
                 "\"timing_ms\": {\"acquire\": 1.235, \"nan\": null}}");
}

TEST(JsonLine, OverflowIsReportedNotCut) {
    roomsense::app::JsonLine line;
    line.clear();
    line.begin_object();
    std::string big(10000, 'x');
    line.field("reason", big.c_str());
    EXPECT_TRUE(line.overflow());
}
