// Camera construction, pixel rays and clipping to the volume box (in index space, where the
// box is axis-aligned whatever the direction cosines).
#include "render/camera.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "core/error.h"

namespace cbr {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

void require(bool ok, const char* reason, const char* field) {
    if (!ok) throw Error(reason, field);
}

// Rodrigues rotation of v about unit axis k by angle a.
Vec3 rotate(Vec3 v, Vec3 k, double a) {
    const double c = std::cos(a), s = std::sin(a);
    return c * v + s * cross(k, v) + ((1 - c) * dot(k, v)) * k;
}

void checkVolume(const Geometry& g) {
    for (int a = 0; a < 3; ++a) {
        require(g.dims[a] >= 2, "the volume needs at least 2 voxels along every axis", "volume");
        require(std::isfinite(g.spacing[a]) && g.spacing[a] > 0, "voxel spacing must be positive", "volume");
        require(std::isfinite(g.origin[a]), "the volume origin must be finite", "volume");
    }
}

void checkSpec(const CameraSpec& s) {
    require(s.width >= 16 && s.width <= 4096, "image width must be 16..4096 pixels", "width");
    require(s.height >= 16 && s.height <= 4096, "image height must be 16..4096 pixels", "height");
    require(std::isfinite(s.azimuthDeg), "azimuth must be a finite number of degrees", "azimuth");
    require(std::isfinite(s.elevationDeg) && std::abs(s.elevationDeg) <= 90, "elevation must be -90..90 degrees",
            "elevation");
    require(std::isfinite(s.rollDeg), "roll must be a finite number of degrees", "roll");
    require(std::isfinite(s.zoom) && s.zoom > 0, "zoom must be a positive number", "zoom");
    require(std::isfinite(s.fieldOfViewDeg) && s.fieldOfViewDeg >= 1 && s.fieldOfViewDeg <= 170,
            "field of view must be 1..170 degrees", "fieldOfView");
}


// The 8 corners of an index-space box, in physical mm.
std::array<Vec3, 8> corners(const Geometry& g, const ViewBox& b) {
    std::array<Vec3, 8> c;
    for (int k = 0; k < 8; ++k)
        c[std::size_t(k)] = g.indexToPhysical({k & 1 ? b.hi.x : b.lo.x, k & 2 ? b.hi.y : b.lo.y, k & 4 ? b.hi.z : b.lo.z});
    return c;
}

ViewBox wholeVolume(const Geometry& g) {
    return {{0, 0, 0}, {double(g.dims[0] - 1), double(g.dims[1] - 1), double(g.dims[2] - 1)}};
}

void checkFrame(const ViewBox& b) {
    for (int a = 0; a < 3; ++a)
        require(std::isfinite(b.lo[a]) && std::isfinite(b.hi[a]) && b.lo[a] <= b.hi[a],
                "the framed box needs finite corners with lo <= hi", "frame");
}

}  // namespace

CameraSpec defaultDirection(const Geometry& volume, const ViewBox& frame, CameraSpec spec) {
    checkVolume(volume);
    checkFrame(frame);
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (const Vec3& c : corners(volume, frame))
        for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], c[a]), hi[a] = std::max(hi[a], c[a]);
    const Vec3 extent = hi - lo;  // LPS: x left-right, y anterior-posterior, z superior-inferior
    const bool slab = extent.z < std::min(extent.x, extent.y) / 3;
    spec.azimuthDeg = 0;
    spec.rollDeg = 0;
    spec.elevationDeg = slab ? -90 : 0;
    return spec;
}

Camera makeCamera(const Geometry& volume, const CameraSpec& spec, const std::optional<ViewBox>& frame) {
    checkVolume(volume);
    checkSpec(spec);
    const ViewBox box = frame.value_or(wholeVolume(volume));
    checkFrame(box);
    const std::array<Vec3, 8> boxCorners = corners(volume, box), volumeCorners = corners(volume, wholeVolume(volume));
    const Vec3 lo = boxCorners[0], hi = boxCorners[7];
    const double radius = std::max(0.5 * norm(hi - lo), 1e-6);

    // Anterior view in LPS: looking from the patient's front (-y) toward +y, superior (+z) up.
    Vec3 forward{0, 1, 0}, up{0, 0, 1}, right{1, 0, 0};
    const double el = spec.elevationDeg * kDeg, az = spec.azimuthDeg * kDeg, roll = spec.rollDeg * kDeg;
    // Raising the eye turns forward down about the screen's right axis.
    forward = rotate(forward, right, -el);
    up = rotate(up, right, -el);
    // Positive azimuth carries the eye toward the patient's left (+x), about superior.
    const Vec3 superior{0, 0, 1};
    forward = rotate(forward, superior, az);
    up = rotate(up, superior, az);
    right = rotate(right, superior, az);
    up = rotate(up, forward, roll);
    right = rotate(right, forward, roll);

    Camera c;
    c.projection = spec.projection;
    c.width = spec.width;
    c.height = spec.height;
    c.target = 0.5 * (lo + hi);
    c.forward = normalized(forward);
    c.up = normalized(up);
    c.right = normalized(right);
    // Far enough back that every ray starts outside the whole volume.
    double reach = 0;
    for (const Vec3& v : volumeCorners) reach = std::max(reach, norm(v - c.target));
    const double side = std::min(spec.width, spec.height);
    if (spec.projection == Projection::orthographic) {
        double across = 1e-6, along = 1e-6;  // half extents of the box's projection
        for (const Vec3& v : boxCorners) {
            across = std::max(across, std::abs(dot(v - c.target, c.right)));
            along = std::max(along, std::abs(dot(v - c.target, c.up)));
        }
        constexpr double kMargin = 1.03;
        c.pixelSize = kMargin * std::max(2 * across / spec.width, 2 * along / spec.height) / spec.zoom;
        c.eye = c.target - (reach * 1.01 + 1) * c.forward;
    } else {
        // At zoom 1 the bounding sphere touches the view cone; zooming narrows the cone, so
        // the eye never enters the volume.
        const double half = 0.5 * spec.fieldOfViewDeg * kDeg;
        c.pixelSize = 2 * std::tan(half) / (spec.zoom * side);
        c.eye = c.target - std::max(radius / std::sin(half), reach * 1.01 + 1) * c.forward;
    }
    return c;
}

Ray pixelRay(const Camera& c, double x, double y) {
    const double u = (x - 0.5 * c.width) * c.pixelSize, v = (0.5 * c.height - y) * c.pixelSize;
    if (c.projection == Projection::orthographic) return {c.eye + u * c.right + v * c.up, c.forward};
    return {c.eye, normalized(c.forward + u * c.right + v * c.up)};
}

Vec3 indexDirection(const Geometry& g, Vec3 v) {
    return {dot(v, g.axisDirection(0)) / g.spacing.x, dot(v, g.axisDirection(1)) / g.spacing.y,
            dot(v, g.axisDirection(2)) / g.spacing.z};
}

std::optional<std::array<double, 2>> clipInIndexSpace(Vec3 o, Vec3 d, const std::array<int, 3>& dims) {
    double t0 = 0, t1 = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
        const double hiIdx = dims[a] - 1;
        if (std::abs(d[a]) < 1e-15) {
            if (o[a] < 0 || o[a] > hiIdx) return std::nullopt;
            continue;
        }
        double ta = (0 - o[a]) / d[a], tb = (hiIdx - o[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
    }
    if (!(t1 > t0)) return std::nullopt;
    return std::array<double, 2>{t0, t1};
}

std::optional<PickedRay> clipToVolume(const Ray& ray, const Geometry& g) {
    const auto t = clipInIndexSpace(g.physicalToIndex(ray.origin), indexDirection(g, ray.direction), g.dims);
    if (!t) return std::nullopt;
    return PickedRay{ray, (*t)[0], (*t)[1]};
}

std::optional<PickedRay> pickRay(const Camera& camera, const Geometry& volume, double x, double y) {
    require(std::isfinite(x) && x >= 0 && x <= camera.width, "the picked point is outside the image", "x");
    require(std::isfinite(y) && y >= 0 && y <= camera.height, "the picked point is outside the image", "y");
    return clipToVolume(pixelRay(camera, x, y), volume);
}

}  // namespace cbr
