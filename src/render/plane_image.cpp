// Plane pictures for the match views.
#include "render/plane_image.h"

#include <algorithm>
#include <cmath>

#include "volume/soi_colours.h"

namespace cbr {

RgbImage planeImage(const SliceImage& plane, Window window, int maxSide, const QueryLine& ray) {
    const double wmm = plane.width * plane.uSpacing, hmm = plane.height * plane.vSpacing;
    const double mm = std::max(std::min(plane.uSpacing, plane.vSpacing), std::max(wmm, hmm) / maxSide);
    RgbImage img(std::max(1, int(wmm / mm)), std::max(1, int(hmm / mm)));
    const double lo = window.level - window.width / 2;
    for (int r = 0; r < img.height; ++r)
        for (int c = 0; c < img.width; ++c) {
            const int pc = std::min(plane.width - 1, int((c + 0.5) * mm / plane.uSpacing));
            const int pr = std::min(plane.height - 1, int((r + 0.5) * mm / plane.vSpacing));
            const float hu = plane.pixels[std::size_t(pr) * plane.width + pc];
            const auto grey = std::uint8_t(std::clamp((hu - lo) / window.width, 0.0, 1.0) * 255);
            std::fill_n(img.pixel(c, r), 3, grey);
        }
    const double length = norm(ray.exitMm - ray.entryMm);
    const Vec3 dir = length > 0 ? (1.0 / length) * (ray.exitMm - ray.entryMm) : Vec3{};
    const std::size_t samples = ray.labels.empty() ? std::size_t(length / ray.stepMm) + 1 : ray.labels.size();
    for (std::size_t s = 0; s < samples; ++s) {
        const Vec3 d = ray.entryMm + (double(s) * ray.stepMm) * dir - plane.origin;
        // Pixel centres sit at integer plane coordinates, so +0.5 maps onto the picture's grid.
        const double x = (dot(d, plane.u) / plane.uSpacing + 0.5) * plane.uSpacing / mm;
        const double y = (dot(d, plane.v) / plane.vSpacing + 0.5) * plane.vSpacing / mm;
        std::array<std::uint8_t, 3> colour{255, 221, 0};
        if (!ray.labels.empty())
            colour = ray.labels[s] >= 2 ? soiColour(ray.labels[s]) : std::array<std::uint8_t, 3>{150, 150, 150};
        const int px = int(std::floor(x)), py = int(std::floor(y));
        for (int dy = 0; dy <= 1; ++dy)
            for (int dx = 0; dx <= 1; ++dx)
                if (px + dx >= 0 && py + dy >= 0 && px + dx < img.width && py + dy < img.height)
                    std::copy(colour.begin(), colour.end(), img.pixel(px + dx, py + dy));
    }
    return img;
}

}  // namespace cbr
