// Ray-band resampling.
#include "rays/ray_band.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace cbr {
namespace {

float bilinear(const SliceImage& s, double col, double row) {
    if (!(col >= 0 && row >= 0 && col <= s.width - 1 && row <= s.height - 1)) return kOutsideHu;
    const int c0 = std::min(int(col), std::max(0, s.width - 2));
    const int r0 = std::min(int(row), std::max(0, s.height - 2));
    const int c1 = std::min(c0 + 1, s.width - 1), r1 = std::min(r0 + 1, s.height - 1);
    const double fc = col - c0, fr = row - r0;
    auto p = [&](int c, int r) { return double(s.pixels[std::size_t(r) * s.width + c]); };
    return float((1 - fr) * ((1 - fc) * p(c0, r0) + fc * p(c1, r0)) + fr * ((1 - fc) * p(c0, r1) + fc * p(c1, r1)));
}

}  // namespace

SliceImage rayBand(const SliceImage& plane, Vec3 entryMm, Vec3 exitMm, const BandOptions& o) {
    if (!(o.halfWidthMm > 0 && o.marginMm >= 0 && o.stepMm > 0)) throw Error("ray band options must be positive");
    const double length = norm(exitMm - entryMm);
    if (!(length > 0)) throw Error("a ray band needs a ray of non-zero length");
    const Vec3 along = (1.0 / length) * (exitMm - entryMm);
    const Vec3 side = std::fabs(dot(plane.u, along)) <= std::fabs(dot(plane.v, along)) ? plane.u : plane.v;
    const Vec3 across = normalized(side - dot(side, along) * along);

    SliceImage band;
    band.width = std::max(2, int(std::lround((length + 2 * o.marginMm) / o.stepMm)) + 1);
    band.height = std::max(2, int(std::lround(2 * o.halfWidthMm / o.stepMm)) + 1);
    band.u = along;
    band.v = across;
    band.uSpacing = o.stepMm;
    band.vSpacing = o.stepMm * double(band.width - 1) / double(band.height - 1);
    band.origin = entryMm - o.marginMm * along - o.halfWidthMm * across;
    band.normalAxis = plane.normalAxis;
    band.pixels.resize(std::size_t(band.width) * band.height);
    for (int r = 0; r < band.height; ++r)
        for (int c = 0; c < band.width; ++c) {
            const Vec3 p = band.origin + (c * o.stepMm) * along + (r * o.stepMm) * across - plane.origin;
            band.pixels[std::size_t(r) * band.width + c] =
                bilinear(plane, dot(p, plane.u) / plane.uSpacing, dot(p, plane.v) / plane.vSpacing);
        }
    return band;
}

}  // namespace cbr
