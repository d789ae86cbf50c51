// The query lines of the retrieval benchmarks (query_bench, scale_probe): in-plane lines
// through the volume's centre at `count` angles and five heights, 240 x 180 mm ellipse wide.
#pragma once

#include <cmath>
#include <utility>
#include <vector>

#include "volume/volume.h"

namespace cbr::bench {

inline std::vector<std::pair<Vec3, Vec3>> queryLines(const Geometry& g, int count) {
    std::vector<std::pair<Vec3, Vec3>> lines;
    const Vec3 c = g.indexToPhysical({g.dims[0] / 2.0, g.dims[1] / 2.0, g.dims[2] / 2.0});
    for (int i = 0; i < count; ++i) {
        const double a = i * 3.14159265358979 / count, dz = ((i % 5) - 2) * 0.15 * g.dims[2] * g.spacing.z;
        const Vec3 d{120 * std::cos(a), 90 * std::sin(a), 0};
        lines.push_back({c - d + Vec3{0, 0, dz}, c + d + Vec3{0, 0, dz}});
    }
    return lines;
}

}  // namespace cbr::bench
