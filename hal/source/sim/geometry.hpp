// Small vector maths for the simulated camera's ray caster (room frame: x width, y depth, z up).
#pragma once

#include <cmath>

namespace roomsense::hal::sim {

struct V3 {
    double x = 0, y = 0, z = 0;
    constexpr V3() = default;
    constexpr V3(double a, double b, double c) : x(a), y(b), z(c) {}
    constexpr V3 operator+(const V3& o) const { return {x + o.x, y + o.y, z + o.z}; }
    constexpr V3 operator-(const V3& o) const { return {x - o.x, y - o.y, z - o.z}; }
    constexpr V3 operator*(double s) const { return {x * s, y * s, z * s}; }
    constexpr V3 operator-() const { return {-x, -y, -z}; }
    constexpr double operator[](int i) const { return i == 0 ? x : i == 1 ? y : z; }
    double& at(int i) { return i == 0 ? x : i == 1 ? y : z; }
};

constexpr double dot(const V3& a, const V3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr V3 cross(const V3& a, const V3& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
constexpr V3 mul(const V3& a, const V3& b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
inline double norm(const V3& a) { return std::sqrt(dot(a, a)); }
inline V3 normalized(const V3& a) {
    const double n = norm(a);
    return n > 0 ? a * (1.0 / n) : a;
}

// Row-major 3x3 rotation.
struct M3 {
    double m[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    constexpr V3 operator*(const V3& v) const {
        return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z, m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
                m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
    }
    constexpr M3 operator*(const M3& o) const {
        M3 r;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) r.m[i][j] = m[i][0] * o.m[0][j] + m[i][1] * o.m[1][j] + m[i][2] * o.m[2][j];
        return r;
    }
    constexpr M3 transposed() const {
        M3 r;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) r.m[i][j] = m[j][i];
        return r;
    }
    constexpr V3 column(int j) const { return {m[0][j], m[1][j], m[2][j]}; }
};

inline M3 rot_x(double a) {
    const double c = std::cos(a), s = std::sin(a);
    M3 r;
    r.m[1][1] = c, r.m[1][2] = -s, r.m[2][1] = s, r.m[2][2] = c;
    return r;
}
inline M3 rot_z(double a) {
    const double c = std::cos(a), s = std::sin(a);
    M3 r;
    r.m[0][0] = c, r.m[0][1] = -s, r.m[1][0] = s, r.m[1][1] = c;
    return r;
}

constexpr double kPi = 3.14159265358979323846;
constexpr double deg(double d) { return d * kPi / 180.0; }

}  // namespace roomsense::hal::sim
