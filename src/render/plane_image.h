// A ray's co-planar plane (a KB slice image or a query's resampled plane) as a grey
// picture with the ray drawn on it in its per-sample SOI colours: the image pairs of the
// paper's match figures (Figs 6-8).
#pragma once

#include "rays/ray_types.h"
#include "render/mpr.h"
#include "render/png_image.h"
#include "render/quarter_view.h"

namespace cbr {

// Square pixels, the longer side at most `maxSide`; the plane's rows run down the picture.
RgbImage planeImage(const SliceImage& plane, Window window, int maxSide, const QueryLine& ray);

}  // namespace cbr
