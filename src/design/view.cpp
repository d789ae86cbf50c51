#include "design/view.h"

#include "core/error.h"

namespace cbr {

ViewBox viewBoxOf(const BodyBox& body) { return {body.lo, body.hi}; }

ViewBox bodyViewBox(const CtVolume& ct) {
    try {
        return viewBoxOf(bodyBoxOfVolume(ct));
    } catch (const Error&) {  // all air: there is no body to frame, so frame everything
        const auto& d = ct.geom.dims;
        return {{0, 0, 0}, {double(d[0] - 1), double(d[1] - 1), double(d[2] - 1)}};
    }
}

Camera bodyCamera(const CtVolume& ct, const CameraSpec& spec, bool defaultDirectionToo, const BodyBox* body) {
    const ViewBox box = body ? viewBoxOf(*body) : bodyViewBox(ct);
    return makeCamera(ct.geom, defaultDirectionToo ? defaultDirection(ct.geom, box, spec) : spec, box);
}

}  // namespace cbr
