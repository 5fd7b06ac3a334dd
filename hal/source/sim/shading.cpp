#include "hal/source/sim/shading.hpp"

#include "hal/source/sim/noise.hpp"

#include <algorithm>
#include <cmath>

namespace roomsense::hal::sim {
namespace {

V3 mix(const V3& a, const V3& b, double t) { return a * (1 - t) + b * t; }

double smooth_pulse(double x, double width) {
    // 1 inside a line of `width` (in units of the period) around integer x, 0 elsewhere, soft edges.
    const double f = x - std::floor(x);
    const double d = std::min(f, 1 - f);
    return std::clamp(1.0 - (d - width * 0.5) / (width * 0.5 + 1e-9), 0.0, 1.0);
}

V3 paint(const Surface& s, double u, double v, double mottling) {
    // Low-contrast mottling plus a faint stipple: nearly texture-free, as real painted walls are.
    const double m = value_noise(u * 2.2, v * 2.2, s.seed) - 0.5;
    const double st = value_noise(u * 45.0, v * 45.0, s.seed + 7u) - 0.5;
    return s.albedo * (1.0 + mottling * m + 0.4 * mottling * st);
}

V3 tiles(const V3& base, const V3& grout, double size, std::uint32_t seed, double u, double v, double gloss_var) {
    const double gu = u / size, gv = v / size;
    const auto iu = static_cast<std::int32_t>(std::floor(gu)), iv = static_cast<std::int32_t>(std::floor(gv));
    const double tone =
        1.0 + 0.08 * (lattice(iu, iv, seed) - 0.5) + gloss_var * (value_noise(u * 9, v * 9, seed) - 0.5);
    const double line = std::max(smooth_pulse(gu, 0.004 / size * 2), smooth_pulse(gv, 0.004 / size * 2));
    return mix(base * tone, grout, line);
}

V3 wood_planks(const Surface& s, double u, double v) {
    const double plank_w = s.scale, plank_len = 1.4;
    const double row = v / plank_w;
    const auto ir = static_cast<std::int32_t>(std::floor(row));
    const double offset = lattice(ir, 3, s.seed) * plank_len;
    const double along = (u + offset) / plank_len;
    const auto ia = static_cast<std::int32_t>(std::floor(along));
    const double tone = 1.0 + 0.22 * (lattice(ir, ia, s.seed + 11u) - 0.5);
    const double grain = value_noise(u * 2.5, v * 70.0, s.seed + 3u) - 0.5;
    const double fine = value_noise(u * 30.0, v * 120.0, s.seed + 5u) - 0.5;
    V3 c = mix(s.albedo, s.albedo2, 0.5 + 0.8 * grain) * (tone + 0.08 * fine);
    const double joint = std::max(smooth_pulse(row, 0.003 / plank_w * 2), smooth_pulse(along, 0.003 / plank_len * 2));
    return c * (1.0 - 0.55 * joint);
}

V3 wallpaper(const Surface& s, double u, double v) {
    const double p = s.scale;
    double t = 0;
    switch (s.variant % 4) {
        case 0:
            t = 0.5 + 0.5 * std::sin(2 * kPi * u / p);
            t = t > 0.5 ? 1.0 : 0.0;
            break;                                     // stripes
        case 1: t = smooth_pulse(u / p, 0.08); break;  // pinstripes
        case 2: {                                      // dots
            const double fu = u / p - std::floor(u / p) - 0.5, fv = v / p - std::floor(v / p) - 0.5;
            t = fu * fu + fv * fv < 0.04 ? 1.0 : 0.0;
            break;
        }
        default: {  // diamonds
            const double a = std::abs(u / p - std::floor(u / p) - 0.5) + std::abs(v / p - std::floor(v / p) - 0.5);
            t = a < 0.22 ? 1.0 : 0.0;
            break;
        }
    }
    return mix(s.albedo, s.albedo2, t) * (1.0 + 0.03 * (value_noise(u * 20, v * 20, s.seed) - 0.5));
}

V3 panels(const Surface& s, double u, double v) {
    // Door-like panels: grooves every `scale` across and every 0.7 m up (variant 0: flat, no grooves).
    if (s.variant == 0) return s.albedo * (1.0 + 0.02 * (value_noise(u * 8, v * 8, s.seed) - 0.5));
    const double w = s.scale;
    const double groove = std::max(smooth_pulse(u / w, 0.008 / w * 2), smooth_pulse(v / 0.7, 0.008 / 0.7 * 2));
    return s.albedo * (1.0 - 0.35 * groove) * (1.0 + 0.02 * (value_noise(u * 8, v * 8, s.seed) - 0.5));
}

V3 books(const Surface& s, double u, double v) {
    const double spine = u / 0.035;
    const auto i = static_cast<std::int32_t>(std::floor(spine));
    const std::int32_t shelf = static_cast<std::int32_t>(std::floor(v / 0.33));
    const double r = lattice(i, shelf, s.seed), g = lattice(i, shelf, s.seed + 1u), b = lattice(i, shelf, s.seed + 2u);
    const double gap = smooth_pulse(spine, 0.08);
    return V3(0.1 + 0.6 * r, 0.1 + 0.5 * g, 0.1 + 0.5 * b) * (1.0 - 0.6 * gap);
}

}  // namespace

V3 albedo(const Surface& s, double u, double v) {
    switch (s.material) {
        case Material::Paint: return paint(s, u, v, 0.05);
        case Material::CeilingPaint: return paint(s, u, v, 0.025);
        case Material::Wallpaper: return wallpaper(s, u, v);
        case Material::WallTile:
            if (s.tile_height > 0 && v > s.tile_height) {
                Surface above = s;
                above.albedo = s.albedo2;
                return paint(above, u, v, 0.05);
            }
            return tiles(s.albedo, s.albedo * 0.75, s.scale, s.seed, u, v, 0.04);
        case Material::TileFloor: return tiles(s.albedo, s.albedo2, s.scale, s.seed, u, v, 0.15);
        case Material::WoodFloor: return wood_planks(s, u, v);
        case Material::Carpet: return s.albedo * (1.0 + 0.25 * (fbm(u * 60, v * 60, s.seed, 2) - 0.5));
        case Material::Wood: {
            const double grain = value_noise(u * 3.0, v * 50.0, s.seed) - 0.5;
            return mix(s.albedo, s.albedo2, 0.5 + grain);
        }
        case Material::Fabric: return s.albedo * (1.0 + 0.2 * (fbm(u * 80, v * 80, s.seed, 2) - 0.5));
        case Material::Panel: return panels(s, u, v);
        case Material::Metal: return s.albedo;
        case Material::Books: return books(s, u, v);
        case Material::Picture: {
            const double a = fbm(u * 4, v * 4, s.seed, 3), b = fbm(u * 4, v * 4, s.seed + 9u, 3);
            return V3(0.2 + 0.7 * a, 0.2 + 0.6 * b, 0.2 + 0.6 * (1 - a));
        }
        case Material::Plant: return V3(0.06, 0.25, 0.05) * (0.6 + 0.8 * fbm(u * 25, v * 25, s.seed, 3));
        case Material::Glass:
        case Material::LampShade: return s.albedo;
    }
    return s.albedo;
}

V3 emission(const Surface& s, double u, double v, bool daylight) {
    if (s.material == Material::LampShade) return V3(1.6, 1.45, 1.2);
    if (s.material == Material::Glass) {
        // The outdoor backdrop: brighter by day, a dark blue dusk otherwise, with soft clouds.
        const double c = fbm(u * 1.5, v * 1.5, s.seed, 3);
        return daylight ? V3(1.5 + 0.6 * c, 1.7 + 0.5 * c, 2.0) : V3(0.05, 0.06, 0.1) * (1 + c);
    }
    return {0, 0, 0};
}

}  // namespace roomsense::hal::sim
