#include "app/room_tally.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace roomsense::app {

void RoomTally::record(const algo::RoomModel& room, const algo::DoorList& doors) {
    ++frames_;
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
