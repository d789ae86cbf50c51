// Quarter-view composition.
#include "render/quarter_view.h"

#include <algorithm>
#include <cmath>

namespace cbr {
namespace {

// Nearest-neighbour scaling of `src` to fit in `side` x `side`, centred on black.
RgbImage fitInto(const RgbImage& src, int side) {
    RgbImage out(side, side);
    if (src.width == 0 || src.height == 0) return out;
    const double s = std::min(double(side) / src.width, double(side) / src.height);
    const int w = std::max(1, int(src.width * s)), h = std::max(1, int(src.height * s));
    const int x0 = (side - w) / 2, y0 = (side - h) / 2;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::uint8_t* p = src.pixel(std::min(src.width - 1, int(x / s)), std::min(src.height - 1, int(y / s)));
            std::copy(p, p + 3, out.pixel(x0 + x, y0 + y));
        }
    return out;
}

}  // namespace

void drawQueryLine(RgbImage& image, const Geometry& g, int normalAxis, int sliceIndex, double mmPerPixel,
                   const QueryLine& line) {
    const double length = norm(line.exitMm - line.entryMm);
    const Vec3 dir = length > 0 ? (1.0 / length) * (line.exitMm - line.entryMm) : Vec3{};
    const std::size_t samples = line.labels.empty() ? std::size_t(length / line.stepMm) + 1 : line.labels.size();
    for (std::size_t s = 0; s < samples; ++s) {
        const Vec3 p = line.entryMm + (double(s) * line.stepMm) * dir;
        if (std::abs(g.physicalToIndex(p)[normalAxis] - sliceIndex) > 0.5) continue;
        std::array<std::uint8_t, 3> c{255, 221, 0};
        if (!line.labels.empty()) c = line.labels[s] >= 2 ? soiColour(line.labels[s]) : std::array<std::uint8_t, 3>{150, 150, 150};
        const auto [x, y] = mprPixel(g, normalAxis, mmPerPixel, p);
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                const int px = int(std::lround(x)) + dx, py = int(std::lround(y)) + dy;
                if (px >= 0 && py >= 0 && px < image.width && py < image.height) std::copy(c.begin(), c.end(), image.pixel(px, py));
            }
    }
}

RgbImage quarterView(const CtVolume& ct, const QueryLine& line, const RgbImage& dvr, Window window, int tile) {
    const Geometry& g = ct.geom;
    const Vec3 mid = g.physicalToIndex(0.5 * (line.entryMm + line.exitMm));
    RgbImage out(2 * tile, 2 * tile);
    const int slot[3][2] = {{0, 0}, {1, 0}, {0, 1}};  // axial (normal 2), coronal (1), sagittal (0)
    const int normals[3] = {2, 1, 0};
    for (int v = 0; v < 3; ++v) {
        const int n = normals[v];
        const int slice = std::clamp(int(std::lround(mid[n])), 0, g.dims[n] - 1);
        double extent = 0;
        for (int a = 0; a < 3; ++a)
            if (a != n) extent = std::max(extent, (g.dims[a] - 1) * g.spacing[a]);
        const double mm = std::max(extent / tile, 0.25);
        RgbImage img = mprSlice(ct, nullptr, n, slice, window, mm);
        drawQueryLine(img, g, n, slice, mm, line);
        out.paste(fitInto(img, tile), slot[v][0] * tile, slot[v][1] * tile);
    }
    out.paste(fitInto(dvr, tile), tile, tile);
    return out;
}

}  // namespace cbr
