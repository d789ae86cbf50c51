// The DVR camera: plain view data built from azimuth/elevation around the volume centre,
// the viewing ray through any pixel, and picking (that ray clipped to the volume box, the
// "click on the DVR" query). Everything is in physical LPS mm, so direction cosines and
// anisotropic spacing need no special case. No sampling or rendering here.
#pragma once

#include <array>
#include <optional>

#include "core/vec3.h"
#include "volume/volume.h"

namespace cbr {

enum class Projection { orthographic, perspective };

// What a user sets. The default is the anterior view: the patient's front toward the
// viewer, superior up, so the patient's left is on the viewer's right.
struct CameraSpec {
    Projection projection = Projection::orthographic;
    double azimuthDeg = 0;    // about the superior axis; +90 views the patient's left side
    double elevationDeg = 0;  // -90..90; +90 looks down from above the head
    double rollDeg = 0;       // about the viewing direction: +90 turns the camera's up to its right
    double zoom = 1;          // 1: the framed box just fits the image (see makeCamera)
    double fieldOfViewDeg = 30;  // perspective: full angle across the smaller image side at zoom 1
    int width = 512, height = 512;
};

// The view as the ray caster uses it. Pixel (i, j) covers [i, i+1) x [j, j+1) in continuous
// image coordinates (x right, y down), so its centre is (i + 0.5, j + 0.5).
struct Camera {
    Projection projection = Projection::orthographic;
    int width = 0, height = 0;
    Vec3 target;                // volume centre, the point the view is aimed at
    Vec3 right, up, forward;    // orthonormal screen axes; forward points into the scene
    Vec3 eye;                   // perspective: centre of projection; orthographic: centre of the
                                // plane all rays start on, outside the volume
    double pixelSize = 1;       // orthographic: mm per pixel; perspective: tangent per pixel
};

struct Ray {
    Vec3 origin, direction;  // direction has unit length
    Vec3 at(double t) const { return origin + t * direction; }
};

// A viewing ray clipped to the volume box (the box of voxel centres, where trilinear
// sampling is defined): the ray enters at t = tEntry and leaves at t = tExit (mm).
struct PickedRay {
    Ray ray;
    double tEntry = 0, tExit = 0;
    Vec3 entry() const { return ray.at(tEntry); }
    Vec3 exit() const { return ray.at(tExit); }
};

// The part of a volume a view frames, in continuous voxel indices (lo <= hi per axis): the
// body's box (voxels above air), so the body, not the air around it, fills the view.
struct ViewBox {
    Vec3 lo, hi;
};

// The view aimed at the centre of `frame` (default: the whole volume). Orthographic: at
// zoom 1 the box's projection fills the image to within a 3% margin on its tighter side.
// Perspective: the box's bounding sphere touches the view cone. Rays start outside the
// whole volume either way. Throws Error(reason, field) for a volume under 2 voxels along an
// axis, a size outside 16..4096, elevation outside -90..90, zoom <= 0, field of view outside
// 1..170 degrees, a frame with lo > hi, or any non-finite number.
Camera makeCamera(const Geometry& volume, const CameraSpec& spec, const std::optional<ViewBox>& frame = {});

// `spec` turned to the default direction for `frame`: the anterior view, or, for a slab
// thin along the patient's superior-inferior axis (less than a third of its smaller other
// extent, as a few-slice axial series is), the view from below, anterior up, as axial
// slices are displayed, so the slab is seen face-on. Size, zoom and projection are kept.
CameraSpec defaultDirection(const Geometry& volume, const ViewBox& frame, CameraSpec spec);

// The unclipped viewing ray through continuous image point (x, y).
Ray pixelRay(const Camera& camera, double x, double y);

// The ray clipped to the volume box, or nothing when the ray misses the volume.
std::optional<PickedRay> clipToVolume(const Ray& ray, const Geometry& volume);

// Direction v (mm) in index units per mm along each axis of the volume.
Vec3 indexDirection(const Geometry& volume, Vec3 v);
// clipToVolume's clipping in index space: the ray from index point o along d (index units
// per mm) inside the box of voxel centres for t in [tEntry, tExit], tEntry >= 0; nothing
// when it misses.
std::optional<std::array<double, 2>> clipInIndexSpace(Vec3 o, Vec3 d, const std::array<int, 3>& dims);

// The click on the DVR: the ray through image point (x, y) clipped to the volume. Throws
// Error for a point outside the image; returns nothing when the ray misses the volume.
std::optional<PickedRay> pickRay(const Camera& camera, const Geometry& volume, double x, double y);

}  // namespace cbr
