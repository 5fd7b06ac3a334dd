// The simulated camera's image formation: pinhole rays from a pose, the first surface hit, Lambert
// shading with hard shadows from point lights, a specular term for glossy surfaces, a tone curve,
// vignetting and Gaussian sensor noise. Writes into preallocated images: no allocation per frame.
#pragma once

#include "hal/source/sim/raycast.hpp"
#include "hal/source/sim/scene.hpp"

#include <opencv2/core.hpp>

#include <cstdint>

namespace roomsense::hal::sim {

struct Intrinsics {
    int width = 640, height = 480;
    double fx = 400, fy = 400, cx = 319.5, cy = 239.5;
};

// Camera pose in the room frame, in the convention of the dev set's scene.json:
// R = Rz(yaw) R0 Rx(pitch) Rz(roll) maps camera coordinates (x right, y down, z forward) to the room.
struct Pose {
    V3 position;
    double yaw_deg = 0, pitch_deg = 0, roll_deg = 0;
    M3 rotation() const;
};

struct Exposure {
    double gain = 1.0;            // linear radiance -> tone curve input
    double noise_sigma_dn = 1.0;  // Gaussian sensor noise, digital numbers
    double vignetting = 0.2;      // share of brightness lost at the image corners
};

class Renderer {
public:
    Renderer(const Scene& scene, const Intrinsics& intrinsics);

    // Renders one view from `origin` with camera-to-room rotation `R` into `bgr` (CV_8UC3, preallocated).
    // Optional ground truth of the same view: labels (CV_8UC1), Z depth in mm (CV_16UC1, 0 = none),
    // instance ids (CV_16UC1), and per pixel the opening its ray went through (CV_16SC1, -1 = none).
    void render(const V3& origin, const M3& R, const Exposure& exposure, std::uint32_t noise_seed, cv::Mat& bgr,
                cv::Mat* labels = nullptr, cv::Mat* depth_mm = nullptr, cv::Mat* instances = nullptr,
                cv::Mat* openings = nullptr) const;

    // Labels only, at a coarse grid of step px (pose checks); counts per class and per instance.
    void label_histogram(const V3& origin, const M3& R, int step, std::vector<int>& per_label,
                         std::vector<int>& per_instance, int& near_count, int& total) const;

    // Mean radiance seen from a pose, for auto exposure.
    double mean_radiance(const V3& origin, const M3& R, int step) const;

    const RayCaster& caster() const { return caster_; }
    const Intrinsics& intrinsics() const { return k_; }

private:
    V3 radiance(const Hit& h, const V3& view_dir) const;

    const Scene& scene_;
    Intrinsics k_;
    RayCaster caster_;
};

}  // namespace roomsense::hal::sim
