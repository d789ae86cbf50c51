// MPR previews: axis slices in radiological display orientation.
#include "render/mpr.h"

#include <algorithm>
#include <cmath>

namespace cbr {
namespace {

int nearestWorldAxis(Vec3 d) {
    const double ax = std::abs(d.x), ay = std::abs(d.y), az = std::abs(d.z);
    return ax >= ay && ax >= az ? 0 : (ay >= az ? 1 : 2);
}

// Screen-right and screen-down as LPS directions for a slice whose normal is near world axis w.
void displayFrame(int w, Vec3& right, Vec3& down) {
    if (w == 2) {
        right = {1, 0, 0};  // patient left to the right: the patient's right on the viewer's left
        down = {0, 1, 0};   // posterior down
    } else if (w == 1) {
        right = {1, 0, 0};
        down = {0, 0, -1};  // superior up
    } else {
        right = {0, 1, 0};  // anterior on the left
        down = {0, 0, -1};
    }
}

// How a slice of `normalAxis` is laid out on screen: which volume axis runs along screen x
// and y, and whether each is flipped.
struct MprFrame {
    int ax, ay;
    bool flipX, flipY;
};

MprFrame mprFrame(const Geometry& g, int normalAxis) {
    Vec3 right, down;
    displayFrame(nearestWorldAxis(g.axisDirection(normalAxis)), right, down);
    const int a0 = normalAxis == 0 ? 1 : 0, a1 = normalAxis == 2 ? 1 : 2;
    const bool swap = std::abs(dot(g.axisDirection(a1), right)) > std::abs(dot(g.axisDirection(a0), right));
    MprFrame f{swap ? a1 : a0, swap ? a0 : a1, false, false};
    f.flipX = dot(g.axisDirection(f.ax), right) < 0;
    f.flipY = dot(g.axisDirection(f.ay), down) < 0;
    return f;
}

}  // namespace

std::pair<double, double> mprPixel(const Geometry& g, int normalAxis, double mmPerPixel, Vec3 physical) {
    const MprFrame f = mprFrame(g, normalAxis);
    const Vec3 idx = g.physicalToIndex(physical);
    const double ix = f.flipX ? g.dims[f.ax] - 1 - idx[f.ax] : idx[f.ax];
    const double iy = f.flipY ? g.dims[f.ay] - 1 - idx[f.ay] : idx[f.ay];
    return {ix * g.spacing[f.ax] / mmPerPixel, iy * g.spacing[f.ay] / mmPerPixel};
}

RgbImage mprSlice(const CtVolume& ct, const LabelVolume* labels, int normalAxis, int sliceIndex, Window window,
                  double mmPerPixel, double overlayAlpha) {
    const Geometry& g = ct.geom;
    const MprFrame f = mprFrame(g, normalAxis);
    const int ax = f.ax, ay = f.ay;
    const bool flipX = f.flipX, flipY = f.flipY;
    const double wmm = (g.dims[ax] - 1) * g.spacing[ax], hmm = (g.dims[ay] - 1) * g.spacing[ay];
    RgbImage img(int(std::lround(wmm / mmPerPixel)) + 1, int(std::lround(hmm / mmPerPixel)) + 1);
    const double lo = window.level - window.width / 2;
    for (int r = 0; r < img.height; ++r)
        for (int c = 0; c < img.width; ++c) {
            int idx[3];
            idx[normalAxis] = sliceIndex;
            const int ix = std::min(g.dims[ax] - 1, int(std::lround(c * mmPerPixel / g.spacing[ax])));
            const int iy = std::min(g.dims[ay] - 1, int(std::lround(r * mmPerPixel / g.spacing[ay])));
            idx[ax] = flipX ? g.dims[ax] - 1 - ix : ix;
            idx[ay] = flipY ? g.dims[ay] - 1 - iy : iy;
            const double grey = std::clamp((ct.at(idx[0], idx[1], idx[2]) - lo) / window.width, 0.0, 1.0) * 255;
            std::uint8_t* p = img.pixel(c, r);
            p[0] = p[1] = p[2] = std::uint8_t(grey);
            if (!labels) continue;
            const std::uint8_t l = labels->at(idx[0], idx[1], idx[2]);
            if (l < 2) continue;
            const auto col = soiColour(l);
            for (int ch = 0; ch < 3; ++ch) p[ch] = std::uint8_t((1 - overlayAlpha) * p[ch] + overlayAlpha * col[ch]);
        }
    return img;
}

RgbImage mprStrip(const CtVolume& ct, const LabelVolume* labels, Window window, int height) {
    std::vector<RgbImage> views;
    const Geometry& g = ct.geom;
    int byWorld[3];
    for (int a = 0; a < 3; ++a) byWorld[nearestWorldAxis(g.axisDirection(a))] = a;
    for (int w : {2, 1, 0}) {  // axial, coronal, sagittal
        const int axis = byWorld[w];
        const int a0 = axis == 0 ? 1 : 0, a1 = axis == 2 ? 1 : 2;
        const double extent = std::max((g.dims[a0] - 1) * g.spacing[a0], (g.dims[a1] - 1) * g.spacing[a1]);
        views.push_back(mprSlice(ct, labels, axis, g.dims[axis] / 2, window, extent / (height - 1)));
    }
    int width = 0;
    for (const auto& v : views) width += v.width + 4;
    RgbImage strip(width - 4, height, {0, 0, 0});
    int x = 0;
    for (const auto& v : views) {
        strip.paste(v, x, (height - v.height) / 2);
        x += v.width + 4;
    }
    return strip;
}

}  // namespace cbr
