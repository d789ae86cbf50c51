// A query ray of any direction (the triplet input query's ray and images): from two
// physical points, clipped to the volume, sampled at the fixed step, with its two
// perpendicular co-planar planes resampled trilinearly.
#pragma once

#include <array>

#include "rays/ray_types.h"
#include "volume/volume.h"

namespace cbr {

// A line and its reverse are the same query: the profile runs in the canonical direction of
// its primary axis (towards L, P or S, as KB rays do), and `reversed` says the user drew it
// the other way.
struct QueryRay {
    int primaryAxis = 0;              // the volume (patient) axis closest to the ray direction
    bool reversed = false;            // drawn against the canonical direction
    RayProfile profile;               // labels filled only when a label volume was given
    std::array<SliceImage, 2> images;  // paired with KB images: [0] by the lower normal axis
};

struct QueryOptions {
    double stepMm = 1.0;
    bool extendToVolume = false;  // use the whole line through the volume, not just the segment
    int minSamples = 3;
    // Drop air before the first and after the last run of `minSamples` samples at or above
    // kAirThresholdHu, as KB rays are trimmed to the body.
    bool trimAir = true;
    bool withImages = true;       // the co-planar planes (only the image methods need them)
};

// Throws Error when the line misses the volume, has zero length, yields fewer than
// `minSamples` samples inside it, or crosses only air.
QueryRay obliqueQuery(const CtVolume& ct, const LabelVolume* labels, Vec3 fromMm, Vec3 toMm,
                      const QueryOptions& options = {});

}  // namespace cbr
