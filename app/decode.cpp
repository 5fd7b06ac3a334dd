#include "app/decode.hpp"

#include "app/link/protocol.hpp"

#include <nlohmann/json.hpp>

#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <stdexcept>

namespace roomsense::app {
namespace {

using nlohmann::json;

// An enum value by its proto name less the prefix, lower case ("STATUS_NO_ROOM" -> "no_room"); a value
// this build does not know (a newer sender) stays its number.
json enum_json(const char* name, const char* prefix, int value) {
    const std::string text(name);
    if (text == "unknown") return value;
    std::string out = text.rfind(prefix, 0) == 0 ? text.substr(std::string(prefix).size()) : text;
    for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return out;
}

// The status flags as the list of their names.
json flags_json(std::uint32_t flags) {
    json names = json::array();
    for (int bit = 0; bit < 32; ++bit) {
        const std::uint32_t flag = std::uint32_t{1} << bit;
        if ((flags & flag) == 0) continue;
        names.push_back(enum_json(roomsense_v1_StatusFlag_name(static_cast<roomsense_v1_StatusFlag>(flag)), "STATUS_",
                                  static_cast<int>(flag)));
    }
    return names;
}

json plane_json(const roomsense_v1_Plane& p) {
    return {{"normal_x_e4", p.normal_x_e4},
            {"normal_y_e4", p.normal_y_e4},
            {"normal_z_e4", p.normal_z_e4},
            {"distance_mm", p.distance_mm},
            {"confidence_pct", p.confidence_pct}};
}

json descriptor_json(const roomsense_v1_RoomDescriptor& d) {
    json j = {{"frame", d.frame},
              {"source_sequence", d.source_sequence},
              {"capture_t_ns", d.capture_t_ns},
              {"capture_clock", d.capture_clock == roomsense_v1_Clock_CLOCK_SOURCE      ? "source"
                                : d.capture_clock == roomsense_v1_Clock_CLOCK_MONOTONIC ? "monotonic"
                                                                                        : "unspecified"},
              {"emit_t_ns", d.emit_t_ns},
              {"valid", d.valid},
              {"status_flags", flags_json(d.status_flags)},
              {"total_us", d.total_us},
              {"dense_permille", d.dense_permille},
              {"wall_permille", d.wall_permille}};
    if (d.has_floor) j["floor"] = plane_json(d.floor);
    if (d.has_ceiling) j["ceiling"] = plane_json(d.ceiling);
    json walls = json::array();
    for (pb_size_t i = 0; i < d.walls_count; ++i) walls.push_back(plane_json(d.walls[i]));
    j["walls"] = walls;
    if (d.has_cuboid)
        j["cuboid"] = {{"width_mm", d.cuboid.width_mm},
                       {"depth_mm", d.cuboid.depth_mm},
                       {"height_mm", d.cuboid.height_mm},
                       {"yaw_cdeg", d.cuboid.yaw_cdeg}};
    json doors = json::array();
    for (pb_size_t i = 0; i < d.doors_count; ++i) {
        const auto& o = d.doors[i];
        doors.push_back({{"state", enum_json(roomsense_v1_DoorState_name(o.state), "DOOR_", o.state)},
                         {"centre_mm", {o.centre_x_mm, o.centre_y_mm, o.centre_z_mm}},
                         {"width_mm", o.width_mm},
                         {"height_mm", o.height_mm},
                         {"confidence_pct", o.confidence_pct},
                         {"wall", o.wall},
                         {"beyond", enum_json(roomsense_v1_RoomFunction_name(o.beyond), "FUNCTION_", o.beyond)},
                         {"beyond_confidence_pct", o.beyond_confidence_pct}});
    }
    j["doors"] = doors;
    j["function"] = enum_json(roomsense_v1_RoomFunction_name(d.function), "FUNCTION_", d.function);
    j["function_confidence_pct"] = d.function_confidence_pct;
    return j;
}

json status_json(const roomsense_v1_Status& s) {
    json stages = json::array();
    for (pb_size_t i = 0; i < s.stages_count; ++i)
        stages.push_back({{"stage", enum_json(roomsense_v1_Stage_name(s.stages[i].stage), "STAGE_", s.stages[i].stage)},
                          {"p50_us", s.stages[i].p50_us},
                          {"p99_us", s.stages[i].p99_us},
                          {"max_us", s.stages[i].max_us}});
    return {{"frames", s.frames},
            {"invalid_frames", s.invalid_frames},
            {"source_drops", s.source_drops},
            {"overruns", s.overruns},
            {"link_drops", s.link_drops},
            {"uptime_ms", s.uptime_ms},
            {"link_reopens", s.link_reopens},
            {"degrade_level", s.degrade_level},
            {"frames_skipped", s.frames_skipped},
            {"stages", stages}};
}

class Printer : public link::StreamDecoder::Sink {
public:
    explicit Printer(std::filesystem::path payload_dir) : payload_dir_(std::move(payload_dir)) {}

    void frame(const link::DecodedFrame& f) override {
        json line = {{"index", index_},
                     {"type", link::message_name(f.type)},
                     {"sequence", f.sequence},
                     {"payload_bytes", f.payload_bytes}};
        bool ok = false;
        if (f.type == link::MessageType::room_descriptor) {
            roomsense_v1_RoomDescriptor d = roomsense_v1_RoomDescriptor_init_zero;
            ok = link::decode_payload(f, &d);
            if (ok) line["message"] = descriptor_json(d);
        } else {
            roomsense_v1_Status s = roomsense_v1_Status_init_zero;
            ok = link::decode_payload(f, &s);
            if (ok) line["message"] = status_json(s);
        }
        if (!ok) {
            damaged("CRC intact but the payload does not decode", f.payload_bytes);
            return;
        }
        if (!payload_dir_.empty()) {
            char name[16];
            std::snprintf(name, sizeof name, "%06llu.", static_cast<unsigned long long>(index_));
            const auto path = payload_dir_ / (std::string(name) + link::message_name(f.type) + ".bin");
            std::ofstream out(path, std::ios::binary);
            out.write(reinterpret_cast<const char*>(f.payload), static_cast<std::streamsize>(f.payload_bytes));
            if (!out) throw std::runtime_error(path.string() + ": cannot write (--payloads)");
        }
        std::cout << line.dump() << '\n';
        ++index_;
        ++messages;
    }
    void damaged(const char* reason, std::size_t bytes) override {
        std::cout << json{{"index", index_}, {"damaged", true}, {"reason", reason}, {"bytes", bytes}}.dump() << '\n';
        ++index_;
        ++damaged_frames;
    }

    std::uint64_t messages = 0, damaged_frames = 0;

private:
    std::filesystem::path payload_dir_;
    std::uint64_t index_ = 0;
};

}  // namespace

int run_decode(const std::string& input, const std::string& payload_dir) {
    std::FILE* in = stdin;
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(nullptr, std::fclose);
    if (input != "-") {
        file.reset(std::fopen(input.c_str(), "rb"));
        if (!file) throw std::runtime_error(input + ": cannot open the link stream");
        in = file.get();
    }
    if (!payload_dir.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(payload_dir, ec);
        if (ec) throw std::runtime_error(payload_dir + ": cannot create (--payloads): " + ec.message());
    }
    Printer printer(payload_dir);
    auto decoder = std::make_unique<link::StreamDecoder>(printer);
    std::uint8_t chunk[4096];
    std::size_t n = 0;
    while ((n = std::fread(chunk, 1, sizeof chunk, in)) > 0) decoder->feed(chunk, n);
    decoder->finish();
    std::cout.flush();
    std::fprintf(stderr, "roomsense decode: %llu messages, %llu damaged frames\n",
                 static_cast<unsigned long long>(printer.messages),
                 static_cast<unsigned long long>(printer.damaged_frames));
    if (printer.messages == 0) {  // not a link stream at all, or an empty one: not a success
        std::fprintf(stderr, "roomsense decode: %s: no valid message in the stream\n",
                     input == "-" ? "stdin" : input.c_str());
        return 1;
    }
    return 0;
}

}  // namespace roomsense::app
