// exp, log, sine and cosine, atan2 from IEEE-exact operations in a fixed order (det_math.h).
#include "phantom/det_math.h"

#include <cmath>

namespace cbr::phantom_detail {

double detExp(double x) {
    if (x < -700) return 0;
    const double k = std::floor(x * 1.4426950408889634 + 0.5);
    const double r = (x - k * kLn2Hi) - k * kLn2Lo;
    double term = 1, sum = 1;
    for (int n = 1; n <= 14; ++n) {
        term *= r / n;
        sum += term;
    }
    return std::ldexp(sum, int(k));
}

double detLog(double x) {
    int e = 0;
    double m = std::frexp(x, &e);
    if (m < 0.70710678118654752) {
        m *= 2;
        --e;
    }
    const double s = (m - 1) / (m + 1), s2 = s * s;
    double power = s, sum = 0;
    for (int n = 1; n <= 17; n += 2) {
        sum += power / n;
        power *= s2;
    }
    return 2 * sum + e * kLn2Hi + e * kLn2Lo;
}

SinCos detSinCos(double x) {
    const double k = std::floor(x / (kPi / 2) + 0.5);
    const double r = (x - k * kPio2Hi) - k * kPio2Lo;
    const double r2 = r * r;
    double ts = r, tc = 1, s = r, c = 1;
    for (int n = 1; n <= 8; ++n) {
        ts *= -r2 / double((2 * n) * (2 * n + 1));
        tc *= -r2 / double((2 * n - 1) * (2 * n));
        s += ts;
        c += tc;
    }
    switch (int(k - 4 * std::floor(k / 4))) {
        case 0: return {s, c};
        case 1: return {c, -s};
        case 2: return {-s, -c};
        default: return {-c, s};
    }
}

namespace {

double detAtan(double t) {
    const bool negative = t < 0;
    t = std::abs(t);
    const bool inverted = t > 1;
    if (inverted) t = 1 / t;
    // Two half-angle steps bring t below tan(pi/16), where the series converges fast.
    t = t / (1 + std::sqrt(1 + t * t));
    t = t / (1 + std::sqrt(1 + t * t));
    const double t2 = t * t;
    double power = t, sum = 0;
    for (int n = 0; n < 12; ++n) {
        sum += (n % 2 ? -power : power) / (2 * n + 1);
        power *= t2;
    }
    double a = 4 * sum;
    if (inverted) a = kPi / 2 - a;
    return negative ? -a : a;
}

}  // namespace

double detAtan2(double y, double x) {
    if (x > 0) return detAtan(y / x);
    if (x < 0) return y >= 0 ? detAtan(y / x) + kPi : detAtan(y / x) - kPi;
    return y > 0 ? kPi / 2 : (y < 0 ? -kPi / 2 : 0);
}

}  // namespace cbr::phantom_detail
