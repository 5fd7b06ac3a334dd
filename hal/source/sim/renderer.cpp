#include "hal/source/sim/renderer.hpp"

#include "hal/source/sim/noise.hpp"
#include "hal/source/sim/shading.hpp"

#include <algorithm>
#include <cmath>

namespace roomsense::hal::sim {
namespace {

// R0 of the dev set: at zero angles the optical axis is room +x, image right is room -y, image
// down is room -z.
constexpr M3 kR0{{{0, 0, 1}, {-1, 0, 0}, {0, -1, 0}}};

double luminance(const V3& c) { return 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z; }

// Tone curve: a soft shoulder instead of hard clipping, then sRGB-like gamma.
double tone(double x) { return std::pow(1.0 - std::exp(-std::max(0.0, x)), 1.0 / 2.2); }

}  // namespace

M3 Pose::rotation() const { return rot_z(deg(yaw_deg)) * kR0 * rot_x(deg(pitch_deg)) * rot_z(deg(roll_deg)); }

Renderer::Renderer(const Scene& scene, const Intrinsics& intrinsics) : scene_(scene), k_(intrinsics), caster_(scene) {}

V3 Renderer::radiance(const Hit& h, const V3& view_dir) const {
    const Surface& s = *h.surface;
    if (s.material == Material::LampShade || s.material == Material::Glass)
        return emission(s, h.u, h.v, scene_.daylight);
    const V3 a = albedo(s, h.u, h.v);
    V3 irradiance = h.space == 0 ? scene_.ambient : scene_.ambient * 0.5 + V3(0.03, 0.03, 0.03);
    V3 specular{0, 0, 0};
    const V3 lift = h.point + h.normal * 1e-4;
    for (const Light& light : scene_.lights) {
        if (light.space != h.space) continue;
        const V3 to_light = light.position - h.point;
        const double d2 = dot(to_light, to_light);
        const V3 l = to_light * (1.0 / std::sqrt(d2));
        const double ndl = dot(h.normal, l);
        if (ndl <= 0 || caster_.occluded(lift, light.position)) continue;
        irradiance = irradiance + light.power * (ndl / d2);
        if (s.gloss > 0) {
            const V3 half = normalized(l - view_dir);
            specular = specular + light.power * (s.gloss * std::pow(std::max(0.0, dot(h.normal, half)), 60.0) / d2);
        }
    }
    return mul(a, irradiance) + specular;
}

void Renderer::render(const V3& origin, const M3& R, const Exposure& exposure, std::uint32_t noise_seed, cv::Mat& bgr,
                      cv::Mat* labels, cv::Mat* depth_mm, cv::Mat* instances, cv::Mat* openings) const {
    const double half_diag2 = (k_.cx * k_.cx + k_.cy * k_.cy);
    for (int y = 0; y < k_.height; ++y) {
        auto* out = bgr.ptr<cv::Vec3b>(y);
        for (int x = 0; x < k_.width; ++x) {
            // Unnormalised camera ray (x, y, 1): the hit parameter is the Z depth.
            const V3 ray_cam((x - k_.cx) / k_.fx, (y - k_.cy) / k_.fy, 1.0);
            const V3 dir = R * ray_cam;
            const Hit h = caster_.cast(origin, dir);
            V3 colour{0, 0, 0};
            if (h.surface != nullptr) colour = radiance(h, normalized(dir));
            const double r2 = ((x - k_.cx) * (x - k_.cx) + (y - k_.cy) * (y - k_.cy)) / half_diag2;
            const double vignette = 1.0 - exposure.vignetting * r2;  // r2 = 1 at the corners
            for (int c = 0; c < 3; ++c) {
                // OpenCV order: channel 0 is blue.
                const double lin = c == 0 ? colour.z : c == 1 ? colour.y : colour.x;
                const double dn = 255.0 * tone(exposure.gain * lin) * vignette +
                                  exposure.noise_sigma_dn * gaussian(x * 3 + c, y, noise_seed);
                out[x][c] = static_cast<std::uint8_t>(std::clamp(std::lround(dn), 0L, 255L));
            }
            if (h.surface == nullptr) continue;
            if (labels != nullptr) labels->at<std::uint8_t>(y, x) = h.surface->label;
            if (depth_mm != nullptr)
                depth_mm->at<std::uint16_t>(y, x) =
                    h.t < 20.0 ? static_cast<std::uint16_t>(std::lround(h.t * 1000.0)) : std::uint16_t{0};
            if (instances != nullptr) instances->at<std::uint16_t>(y, x) = h.surface->instance;
            if (openings != nullptr) openings->at<std::int16_t>(y, x) = static_cast<std::int16_t>(h.opening);
        }
    }
}

void Renderer::label_histogram(const V3& origin, const M3& R, int step, std::vector<int>& per_label,
                               std::vector<int>& per_instance, int& near_count, int& total) const {
    per_label.assign(8, 0);
    per_instance.assign(scene_.instances.size(), 0);
    near_count = total = 0;
    for (int y = step / 2; y < k_.height; y += step)
        for (int x = step / 2; x < k_.width; x += step) {
            const V3 dir = R * V3((x - k_.cx) / k_.fx, (y - k_.cy) / k_.fy, 1.0);
            const Hit h = caster_.cast(origin, dir);
            ++total;
            if (h.surface == nullptr) continue;
            ++per_label[h.surface->label];
            if (h.surface->instance < per_instance.size()) ++per_instance[h.surface->instance];
            if (h.t < 0.5) ++near_count;
        }
}

double Renderer::mean_radiance(const V3& origin, const M3& R, int step) const {
    double sum = 0;
    int n = 0;
    for (int y = step / 2; y < k_.height; y += step)
        for (int x = step / 2; x < k_.width; x += step) {
            const V3 dir = R * V3((x - k_.cx) / k_.fx, (y - k_.cy) / k_.fy, 1.0);
            const Hit h = caster_.cast(origin, dir);
            if (h.surface != nullptr) sum += luminance(radiance(h, normalized(dir)));
            ++n;
        }
    return n > 0 ? sum / n : 0.0;
}

}  // namespace roomsense::hal::sim
