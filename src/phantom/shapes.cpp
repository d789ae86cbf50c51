// Oriented frames and ellipsoids (shapes.h).
#include "phantom/shapes.h"

namespace cbr::phantom_detail {

Orient orientAlong(Vec3 c, Vec3 axis, Vec3 hint) {
    Orient o;
    o.c = c;
    o.ez = normalized(axis);
    o.ex = normalized(hint - dot(hint, o.ez) * o.ez);
    o.ey = cross(o.ez, o.ex);
    return o;
}

double ellipsoidSdf(Vec3 l, Vec3 r) {
    const Vec3 a{l.x / r.x, l.y / r.y, l.z / r.z};
    const Vec3 b{a.x / r.x, a.y / r.y, a.z / r.z};
    const double k0 = norm(a), k1 = norm(b);
    return k1 > 1e-12 ? k0 * (k0 - 1) / k1 : -std::min({r.x, r.y, r.z});
}

Ellipsoid ellipsoid(Vec3 c, Vec3 r, Vec3 axis, Vec3 hint) {
    return {orientAlong(c, axis, hint), r};
}

}  // namespace cbr::phantom_detail
