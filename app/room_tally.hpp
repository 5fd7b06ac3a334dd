// RoomTally: what the room stage found over a run, for its summary: frames with a room, a floor and a
// ceiling, walls per frame, doors and openings found, and the floor's stability (its normal's spread) and what it implies (the
// camera's height, pitch and roll; medians), and the room's function: frames per type, the last one.
// Fixed memory: the first kSamples frames' floors are kept.
#pragma once

#include "algo/room/doors.hpp"
#include "algo/room/room_function.hpp"
#include "algo/room/room_model.hpp"

#include <array>
#include <cstdint>
#include <string>

namespace roomsense::app {

class RoomTally {
public:
    // `function`: the function stage's, or null where it did not run.
    void record(const algo::RoomModel& room, const algo::DoorList& doors, const algo::RoomFunction* function);
    // Lines for the run's summary (allocates: at exit only); empty when no frame had a room stage.
    std::string summary() const;

private:
    static constexpr int kSamples = 4096;
    std::uint64_t frames_ = 0, rooms_ = 0, floors_ = 0, ceilings_ = 0, walls_ = 0;
    std::uint64_t open_ = 0, closed_ = 0, boundaries_ = 0, door_frames_ = 0;  // doors found, frames with one
    std::array<std::uint64_t, 7> types_{};  // frames per algo::RoomType
    algo::RoomFunction last_function_;
    int samples_ = 0;
    std::array<cv::Vec3f, kSamples> normals_{};
    std::array<float, kSamples> heights_m_{}, pitches_deg_{}, rolls_deg_{};
};

}  // namespace roomsense::app
