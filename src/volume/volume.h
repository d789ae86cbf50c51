// Volume<T>: voxels plus geometry (dims, spacing, origin, direction), as ITK keeps them.
// Physical points (mm, LPS) and continuous voxel indices convert only through Geometry.
// No I/O here: readers and writers are in volume_io.h.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/vec3.h"

namespace cbr {

struct Geometry {
    std::array<int, 3> dims{0, 0, 0};
    Vec3 spacing{1, 1, 1};
    Vec3 origin{0, 0, 0};
    // Row-major direction cosines: column a is the physical direction of index axis a.
    std::array<double, 9> direction{1, 0, 0, 0, 1, 0, 0, 0, 1};

    std::size_t voxelCount() const {
        return std::size_t(dims[0]) * std::size_t(dims[1]) * std::size_t(dims[2]);
    }
    Vec3 axisDirection(int a) const { return {direction[a], direction[3 + a], direction[6 + a]}; }
    Vec3 indexToPhysical(Vec3 ijk) const;
    Vec3 physicalToIndex(Vec3 p) const;
    bool containsIndex(Vec3 ijk) const;  // inside [0, dims-1] on every axis
    bool sameGrid(const Geometry& o, double tol = 1e-4) const;
    friend bool operator==(const Geometry&, const Geometry&) = default;
};

template <class T>
struct Volume {
    Geometry geom;
    std::vector<T> voxels;  // x fastest, then y, then z

    Volume() = default;
    explicit Volume(const Geometry& g, T fill = T{}) : geom(g), voxels(g.voxelCount(), fill) {}

    std::size_t index(int i, int j, int k) const {
        return (std::size_t(k) * geom.dims[1] + j) * geom.dims[0] + i;
    }
    T& at(int i, int j, int k) { return voxels[index(i, j, k)]; }
    const T& at(int i, int j, int k) const { return voxels[index(i, j, k)]; }
};

using CtVolume = Volume<float>;        // Hounsfield units
using LabelVolume = Volume<std::uint8_t>;  // values index an SoiVocabulary

}  // namespace cbr
