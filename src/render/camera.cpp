// Camera construction, pixel rays and clipping to the volume box (in index space, where the
// box is axis-aligned whatever the direction cosines).
#include "render/camera.h"

#include <algorithm>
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

}  // namespace

Camera makeCamera(const Geometry& volume, const CameraSpec& spec) {
    checkVolume(volume);
    checkSpec(spec);
    const Vec3 last{double(volume.dims[0] - 1), double(volume.dims[1] - 1), double(volume.dims[2] - 1)};
    const Vec3 lo = volume.indexToPhysical({0, 0, 0}), hi = volume.indexToPhysical(last);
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
    const double side = std::min(spec.width, spec.height);
    if (spec.projection == Projection::orthographic) {
        c.pixelSize = 2 * radius / (spec.zoom * side);
        c.eye = c.target - (radius * 1.01 + 1) * c.forward;
    } else {
        // At zoom 1 the bounding sphere touches the view cone; zooming narrows the cone, so
        // the eye never enters the volume.
        const double half = 0.5 * spec.fieldOfViewDeg * kDeg;
        c.pixelSize = 2 * std::tan(half) / (spec.zoom * side);
        c.eye = c.target - (radius / std::sin(half)) * c.forward;
    }
    return c;
}

Ray pixelRay(const Camera& c, double x, double y) {
    const double u = (x - 0.5 * c.width) * c.pixelSize, v = (0.5 * c.height - y) * c.pixelSize;
    if (c.projection == Projection::orthographic) return {c.eye + u * c.right + v * c.up, c.forward};
    return {c.eye, normalized(c.forward + u * c.right + v * c.up)};
}

std::optional<PickedRay> clipToVolume(const Ray& ray, const Geometry& g) {
    const Vec3 o = g.physicalToIndex(ray.origin);
    double t0 = -std::numeric_limits<double>::infinity(), t1 = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
        const double d = dot(ray.direction, g.axisDirection(a)) / g.spacing[a];
        const double hiIdx = g.dims[a] - 1;
        if (std::abs(d) < 1e-15) {
            if (o[a] < 0 || o[a] > hiIdx) return std::nullopt;
            continue;
        }
        double ta = (0 - o[a]) / d, tb = (hiIdx - o[a]) / d;
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
    }
    t0 = std::max(t0, 0.0);
    if (!(t1 > t0)) return std::nullopt;
    return PickedRay{ray, t0, t1};
}

std::optional<PickedRay> pickRay(const Camera& camera, const Geometry& volume, double x, double y) {
    require(std::isfinite(x) && x >= 0 && x <= camera.width, "the picked point is outside the image", "x");
    require(std::isfinite(y) && y >= 0 && y <= camera.height, "the picked point is outside the image", "y");
    return clipToVolume(pixelRay(camera, x, y), volume);
}

}  // namespace cbr
