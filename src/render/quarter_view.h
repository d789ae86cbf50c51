// The paper's quarter view as one picture: axial, coronal and sagittal slices through the
// middle of the query line, with the line drawn on them (coloured by its per-sample SOI
// labels where given), and the DVR in the fourth quarter.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "render/mpr.h"
#include "render/png_image.h"
#include "volume/volume.h"

namespace cbr {

struct QueryLine {
    Vec3 entryMm, exitMm;
    double stepMm = 1;
    std::vector<std::uint8_t> labels;  // per sample from the entry; empty: drawn in one colour
};

// Draws the samples of `line` that lie within half a slice of slice `sliceIndex` (normal
// `normalAxis`) onto `image`, an mprSlice at `mmPerPixel`; SOI labels in their colour,
// other labels grey, unlabelled lines yellow.
void drawQueryLine(RgbImage& image, const Geometry& g, int normalAxis, int sliceIndex, double mmPerPixel,
                   const QueryLine& line);

// 2 x 2 tiles of `tile` pixels: axial | coronal over sagittal | DVR (scaled to fit).
RgbImage quarterView(const CtVolume& ct, const QueryLine& line, const RgbImage& dvr, Window window = {}, int tile = 256);

}  // namespace cbr
