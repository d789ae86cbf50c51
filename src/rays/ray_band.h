// The ray's neighbourhood in one of its co-planar images (beyond the paper): a band of the
// plane centred on the ray, columns along the ray from entry to exit (plus a margin), rows
// across it. Whole-slice features barely say where in the slice a ray runs, and rays of
// one slice share that slice's features; the band's features describe what lies along and
// beside this ray. The same function makes KB bands (from stored slices) and query bands
// (from the resampled query planes), so they compare like with like.
#pragma once

#include "rays/ray_types.h"

namespace cbr {

struct BandOptions {
    double halfWidthMm = 30;  // across the ray, each side
    double marginMm = 10;     // along the ray, before the entry and after the exit
    double stepMm = 1;        // sampling step, both directions
};

// Bilinear resampling of `plane` (which must contain the segment) at `step` spacing. Rows
// run along the plane axis that is the more perpendicular to the ray, made exactly
// perpendicular, with the sign of that plane axis. The result's vSpacing is declared so the
// band is physically square: extractors, which fit images into a square, see it stretched
// across the ray to fill their input rather than as a thin strip. Outside the plane:
// kOutsideHu. Throws Error for a zero-length segment or bad options.
SliceImage rayBand(const SliceImage& plane, Vec3 entryMm, Vec3 exitMm, const BandOptions& options = {});

}  // namespace cbr
