#include "app/room_tally.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace roomsense::app {

void RoomTally::record(const algo::RoomModel& room, const algo::DoorList& doors, const algo::RoomFunction* function) {
    ++frames_;
    if (function != nullptr) {
        ++types_[static_cast<std::size_t>(function->type) % types_.size()];
        last_function_ = *function;
    }
    for (int i = 0; i < doors.count; ++i) {
        const algo::DoorState s = doors.doors[i].state;
        open_ += s == algo::DoorState::open, closed_ += s == algo::DoorState::closed, boundaries_ += s == algo::DoorState::boundary;
    }
    door_frames_ += doors.count > 0;
    rooms_ += room.found;
    ceilings_ += room.has_ceiling;
    walls_ += static_cast<std::uint64_t>(room.wall_count);
    if (!room.has_floor) return;
    ++floors_;
    if (samples_ == kSamples) return;
    normals_[samples_] = cv::Vec3f(room.floor.plane.n);
    heights_m_[samples_] = static_cast<float>(room.camera_height_m);
    pitches_deg_[samples_] = static_cast<float>(room.pitch_deg);
    rolls_deg_[samples_] = static_cast<float>(room.roll_deg);
    ++samples_;
}

namespace {
double median_of(const float* values, int n) {
    std::vector<float> v(values, values + n);
    std::nth_element(v.begin(), v.begin() + n / 2, v.end());
    return v[static_cast<std::size_t>(n / 2)];
}
}  // namespace

std::string RoomTally::summary() const {
    if (frames_ == 0) return {};
    char line[320];
    std::snprintf(line, sizeof line,
                  "roomsense: room: found in %llu of %llu frames; floor in %llu, ceiling in %llu; %.1f walls per frame\n",
                  static_cast<unsigned long long>(rooms_), static_cast<unsigned long long>(frames_),
                  static_cast<unsigned long long>(floors_), static_cast<unsigned long long>(ceilings_),
                  static_cast<double>(walls_) / static_cast<double>(frames_));
    std::string out = line;
    std::snprintf(line, sizeof line,
                  "roomsense: doors: %llu open, %llu closed, %llu open boundaries found, in %llu of %llu frames\n",
                  static_cast<unsigned long long>(open_), static_cast<unsigned long long>(closed_),
                  static_cast<unsigned long long>(boundaries_), static_cast<unsigned long long>(door_frames_),
                  static_cast<unsigned long long>(frames_));
    out += line;
    // The function: each type said, most frames first, and the last frame's.
    std::uint64_t typed = 0;
    for (std::uint64_t n : types_) typed += n;
    if (typed > 0) {
        std::string list;
        std::array<bool, 7> said{};
        for (std::size_t round = 0; round < types_.size(); ++round) {
            std::size_t best = types_.size();
            for (std::size_t t = 0; t < types_.size(); ++t)
                if (!said[t] && types_[t] > 0 && (best == types_.size() || types_[t] > types_[best])) best = t;
            if (best == types_.size()) break;
            said[best] = true;
            if (!list.empty()) list += ", ";
            list += algo::room_type_name(static_cast<algo::RoomType>(best));
            list += " in " + std::to_string(types_[best]);
        }
        std::snprintf(line, sizeof line, "roomsense: function: %s of %llu frames; the last frame's: %s (%.2f, rule %s)\n",
                      list.c_str(), static_cast<unsigned long long>(typed), algo::room_type_name(last_function_.type),
                      last_function_.confidence, algo::function_rule_name(last_function_.rule));
        out += line;
    }
    if (samples_ == 0) return out;
    // The floor's stability: each frame's normal against their mean, the largest and the median angle.
    cv::Vec3d mean(0, 0, 0);
    for (int i = 0; i < samples_; ++i) mean += cv::Vec3d(normals_[i]);
    mean /= cv::norm(mean);
    std::vector<float> angles(static_cast<std::size_t>(samples_));
    for (int i = 0; i < samples_; ++i)
        angles[static_cast<std::size_t>(i)] = static_cast<float>(
            std::acos(std::clamp(cv::Vec3d(normals_[i]).dot(mean) / cv::norm(cv::Vec3d(normals_[i])), -1.0, 1.0)) *
            180.0 / 3.14159265358979323846);
    const double largest = *std::max_element(angles.begin(), angles.end());
    std::snprintf(line, sizeof line,
                  "roomsense: room: floor normal within %.2f deg of its mean (median %.2f) over %d frames; camera %.3f m "
                  "above the floor, pitch %.1f deg, roll %.1f deg (medians)\n",
                  largest, median_of(angles.data(), samples_), samples_, median_of(heights_m_.data(), samples_),
                  median_of(pitches_deg_.data(), samples_), median_of(rolls_deg_.data(), samples_));
    out += line;
    return out;
}

}  // namespace roomsense::app
