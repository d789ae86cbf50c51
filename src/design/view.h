// The views cbrtf shows by default: framed on the body (the voxels above air), from the
// default direction for its shape (render/camera.h, defaultDirection). Used by `cbrtf
// render`, the demo's quarter views, the optimiser's view and the web app.
#pragma once

#include "render/camera.h"
#include "retrieval/ray_location.h"
#include "volume/volume.h"

namespace cbr {

// The body's box (retrieval/ray_location.h, above -500 HU); the whole volume when nothing
// in it is above air.
ViewBox bodyViewBox(const CtVolume& ct);
ViewBox viewBoxOf(const BodyBox& body);

// makeCamera framed on the body, with `spec`'s direction or, when `defaultDirectionToo`,
// the default direction for the body's shape. `body`: the volume's body box where the
// caller has it (bodyViewBox otherwise).
Camera bodyCamera(const CtVolume& ct, const CameraSpec& spec, bool defaultDirectionToo, const BodyBox* body = nullptr);

}  // namespace cbr
