// The voxel classifier: which structure a point of the anatomy is, and its CT value before
// blur and noise, from the skin inwards (skeleton, body wall, vessels, thorax above the
// diaphragm, abdominal organs below it). Owns those tests and the voxel texture; the shapes
// are the anatomy files'. Internal to src/phantom/.
#pragma once

#include <cstdint>
#include <optional>

#include "core/vec3.h"
#include "phantom/body_wall.h"
#include "phantom/shapes.h"

namespace cbr::phantom_detail {

struct Anatomy;

struct Voxel {
    std::uint8_t structure;
    double hu;
};

// Everything the organ tests share about one point.
struct Probe {
    Vec3 q;
    Layers layers;
    double dome = 0;  // diaphragm height above (x, y)
    TubeHit vessel, muscle;
};

// The probe of point q (anatomical frame).
Probe probeAt(const Anatomy& a, Vec3 q);
double liverSdf(const Anatomy& a, const Probe& pr);
// The heart rests on the central tendon of the diaphragm.
double heartSdf(const Anatomy& a, const Probe& pr);
// Which lung holds the probe's point, if any; `heartSdf` is the heart's distance there.
std::optional<std::uint8_t> lungSide(const Anatomy& a, const Probe& pr, double heartSdf);
Voxel classify(const Anatomy& a, Vec3 q);
std::uint8_t structureAt(const Anatomy& a, Vec3 q);

}  // namespace cbr::phantom_detail
