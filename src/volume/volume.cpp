// Geometry conversions: the only place index <-> physical happens.
#include "volume/volume.h"

#include <cmath>

namespace cbr {

Vec3 Geometry::indexToPhysical(Vec3 ijk) const {
    Vec3 p = origin;
    for (int a = 0; a < 3; ++a) p = p + (ijk[a] * spacing[a]) * axisDirection(a);
    return p;
}

Vec3 Geometry::physicalToIndex(Vec3 p) const {
    // Direction is orthonormal for every format we read, so its inverse is its transpose.
    const Vec3 d = p - origin;
    return {dot(d, axisDirection(0)) / spacing.x, dot(d, axisDirection(1)) / spacing.y,
            dot(d, axisDirection(2)) / spacing.z};
}

bool Geometry::containsIndex(Vec3 ijk) const {
    for (int a = 0; a < 3; ++a)
        if (ijk[a] < -1e-9 || ijk[a] > dims[a] - 1 + 1e-9) return false;
    return true;
}

bool Geometry::sameGrid(const Geometry& o, double tol) const {
    if (dims != o.dims) return false;
    for (int a = 0; a < 3; ++a) {
        if (std::abs(spacing[a] - o.spacing[a]) > tol * std::max(1.0, std::abs(spacing[a]))) return false;
        if (std::abs(origin[a] - o.origin[a]) > tol * std::max(1.0, std::abs(origin[a])) + 1e-3) return false;
    }
    for (int e = 0; e < 9; ++e)
        if (std::abs(direction[e] - o.direction[e]) > tol) return false;
    return true;
}

}  // namespace cbr
