// Stage: one step of the pipeline, in one shape. Built once (its memory from the arena, in its
// constructor), then run on every valid frame: no allocation, no I/O, no throw. Each stage reports its
// own outputs: its per-frame JSON fields, its --dump images and its descriptor facts, through the sinks
// below (the app implements them), so the frame loop's output is a loop over the stages.
#pragma once

#include "algo/core/arena.hpp"
#include "algo/core/frame_context.hpp"
#include "algo/depth/stereo_rig.hpp"

#include <opencv2/core.hpp>

#include <cstdint>

namespace roomsense::algo {

// What the stages are built for. Filled as they are built: the rectify stage adds the rectified geometry
// that the later ones use.
struct StageSetup {
    cv::Size frame_size;  // the camera's; the stages after rectify work at geometry.image_size
    int left_type = 0, right_type = 0;  // CV_8UC1 or CV_8UC3
    StereoRig rig;
    RectifiedGeometry geometry;
};

// The per-frame JSON: fields go into the named object (created where it first appears).
class FieldSink {
public:
    virtual void object(const char* name) = 0;
    virtual void number(const char* key, double value, int decimals) = 0;
    virtual void count(const char* key, std::int64_t value) = 0;
    virtual void flag(const char* key, bool value) = 0;
    virtual void text(const char* key, const char* value) = 0;
    virtual void null(const char* key) = 0;
    virtual void numbers(const char* key, const double* values, int n, int decimals) = 0;  // an array
    // Nesting inside the current object: an object under `key`, an array under `key`, an object as the
    // next element of the array; end() closes the innermost one begun.
    virtual void begin_object(const char* key) = 0;
    virtual void begin_array(const char* key) = 0;
    virtual void begin_element() = 0;
    virtual void end() = 0;

protected:
    ~FieldSink() = default;
};

// The --dump images; what a file holds decides how it is written and whether it gets a colourised view.
enum class ImageKind { picture, disparity_x16, depth_mm, region_ids, mask, labels, classes };  // labels: CONTRACT classes; classes: EdgeClass
class ImageSink {
public:
    virtual void image(const char* file, const cv::Mat& image, ImageKind kind) = 0;

protected:
    ~ImageSink() = default;
};

// What a stage adds to the frame's room descriptor (the app puts it on the wire).
struct DescriptorFacts {
    bool depth = false;          // a depth stage found depth
    double dense_fraction = -1;  // share of the image with a dense estimate; < 0: no such stage ran
    double wall_fraction = -1;   // share of the image that is wall-like; < 0: no such stage ran
    const RoomModel* room = nullptr;  // the room stage's model, or none
    const DoorList* doors = nullptr;  // the doors stage's, or none
    const RoomFunction* function = nullptr;  // the function stage's, or none
    const RoomFunction* beyond = nullptr;    // per door of `doors`, with it
};

class Stage {
public:
    virtual ~Stage() = default;
    virtual void run(FrameContext& frame) = 0;
    virtual void fields(const FrameContext&, FieldSink&) const {}
    virtual void images(const FrameContext&, ImageSink&) const {}
    virtual void facts(const FrameContext&, DescriptorFacts&) const {}
};

}  // namespace roomsense::algo
