// Deterministic procedural noise for textures: hashed lattice values, smoothly interpolated.
#pragma once

#include <cmath>
#include <cstdint>

namespace roomsense::hal::sim {

inline std::uint32_t hash3(std::int32_t x, std::int32_t y, std::uint32_t seed) {
    std::uint32_t h =
        static_cast<std::uint32_t>(x) * 374761393u + static_cast<std::uint32_t>(y) * 668265263u + seed * 2246822519u;
    h = (h ^ (h >> 13)) * 1274126177u;
    return h ^ (h >> 16);
}

// Uniform in [0, 1] per lattice point.
inline double lattice(std::int32_t x, std::int32_t y, std::uint32_t seed) {
    return static_cast<double>(hash3(x, y, seed) & 0xffffu) / 65535.0;
}

// Standard normal per lattice point (Box-Muller on two hashed uniforms): deterministic noise.
inline double gaussian(std::int32_t x, std::int32_t y, std::uint32_t seed) {
    const double u1 = (static_cast<double>(hash3(x, y, seed) & 0xffffffu) + 1.0) / 16777217.0;
    const double u2 = static_cast<double>(hash3(x, y, seed ^ 0x9e3779b9u) & 0xffffffu) / 16777216.0;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
}

// Value noise in [0, 1], C1-smooth.
inline double value_noise(double x, double y, std::uint32_t seed) {
    const double fx = std::floor(x), fy = std::floor(y);
    const auto ix = static_cast<std::int32_t>(fx), iy = static_cast<std::int32_t>(fy);
    double tx = x - fx, ty = y - fy;
    tx = tx * tx * (3 - 2 * tx);
    ty = ty * ty * (3 - 2 * ty);
    const double a = lattice(ix, iy, seed), b = lattice(ix + 1, iy, seed);
    const double c = lattice(ix, iy + 1, seed), d = lattice(ix + 1, iy + 1, seed);
    return (a * (1 - tx) + b * tx) * (1 - ty) + (c * (1 - tx) + d * tx) * ty;
}

// Fractal sum of `octaves` value noises, roughly in [0, 1].
inline double fbm(double x, double y, std::uint32_t seed, int octaves) {
    double v = 0, amplitude = 0.5, total = 0;
    for (int o = 0; o < octaves; ++o) {
        v += amplitude * value_noise(x, y, seed + 101u * static_cast<std::uint32_t>(o));
        total += amplitude;
        amplitude *= 0.5;
        x *= 2.03;
        y *= 2.03;
    }
    return v / total;
}

}  // namespace roomsense::hal::sim
