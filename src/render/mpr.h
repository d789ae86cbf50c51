// Multi-planar reconstruction previews: an axis slice as a window/levelled grey image at
// its physical aspect ratio, optionally with an SOI colour overlay, and the three-slice
// strip (axial, coronal, sagittal) used for phantom and KB previews.
#pragma once

#include <array>
#include <cstdint>
#include <utility>

#include "render/png_image.h"
#include "volume/soi_colours.h"
#include "volume/soi.h"
#include "volume/volume.h"

namespace cbr {

struct Window {
    double level = 40, width = 400;  // soft-tissue window
};


// Radiological display: axial with patient right on the left and anterior up; coronal and
// sagittal with superior up. Pixels are resampled (nearest) to `mmPerPixel`.
RgbImage mprSlice(const CtVolume& ct, const LabelVolume* labels, int normalAxis, int sliceIndex, Window window,
                  double mmPerPixel, double overlayAlpha = 0.45);

// Where a physical point lands in mprSlice(ct, ..., normalAxis, ..., mmPerPixel): its
// projection onto the slice, in pixel coordinates of that image.
std::pair<double, double> mprPixel(const Geometry& g, int normalAxis, double mmPerPixel, Vec3 physical);

// The three central slices side by side, each scaled to `height` pixels.
RgbImage mprStrip(const CtVolume& ct, const LabelVolume* labels, Window window, int height = 256);

}  // namespace cbr
