// The colour legend of a TF on a rendering or a quarter view: one entry per component, in
// its apex colour (report/legend.h draws it); a TF of one component is named as the TF is,
// where it has a name (an imported preset).
#pragma once

#include "render/png_image.h"
#include "tf/transfer_function.h"

namespace cbr {

void drawTfLegend(RgbImage& image, const TransferFunction& tf);

}  // namespace cbr
