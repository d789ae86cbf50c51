// Deterministic numerics for the phantom. libm's exp/log/sin/atan may differ in the last bit
// between platforms, and one flipped bit can move a voxel across an organ boundary, so the
// phantom uses only IEEE-exact operations (+ - * / sqrt floor frexp ldexp) in a fixed order.
// For the same reason CMakeLists.txt compiles src/phantom/ with -ffp-contract=off: fused
// multiply-adds round differently from a product and a sum. Owns the numerics only: random
// numbers are random_streams.h's, shapes shapes.h's. Internal to src/phantom/.
#pragma once

#include <algorithm>
#include <cmath>

namespace cbr::phantom_detail {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kFar = 1e9;

inline constexpr double kLn2Hi = 6.93147180369123816490e-01;
inline constexpr double kLn2Lo = 1.90821492927058770002e-10;
inline constexpr double kPio2Hi = 1.57079632673412561417e+00;
inline constexpr double kPio2Lo = 6.07710050650619224932e-11;

double detExp(double x);
double detLog(double x);

struct SinCos {
    double s, c;
};

SinCos detSinCos(double x);
double detAtan2(double y, double x);

inline double lerp(double a, double b, double t) { return a + (b - a) * t; }
inline double clamp01(double t) { return std::clamp(t, 0.0, 1.0); }
inline double smoothstep(double e0, double e1, double x) {
    const double t = clamp01((x - e0) / (e1 - e0));
    return t * t * (3 - 2 * t);
}
// 1 at 0, falling smoothly to 0 at |t| = 1.
inline double bump(double t) {
    const double u = std::max(0.0, 1 - t * t);
    return u * u;
}
inline double smin(double a, double b, double k) {
    const double h = std::max(k - std::abs(a - b), 0.0) / k;
    return std::min(a, b) - h * h * k * 0.25;
}
inline double smax(double a, double b, double k) { return -smin(-a, -b, k); }

}  // namespace cbr::phantom_detail
