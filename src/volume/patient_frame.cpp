// Re-storing volumes in the patient frame.
#include "volume/patient_frame.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>

#include "core/error.h"

namespace cbr {

PatientAxes patientAxesOf(const Geometry& g, const std::string& where) {
    std::array<Vec3, 3> col;
    for (int a = 0; a < 3; ++a) {
        col[a] = g.axisDirection(a);
        const double n = norm(col[a]);
        if (!std::isfinite(n) || n < 1e-6)
            throw Error("direction matrix is degenerate (index axis " + std::to_string(a) + " has no direction)", where);
        if (std::abs(n - 1) > 1e-3)
            throw Error("direction matrix is not orthonormal (index axis " + std::to_string(a) + " has length " +
                            std::to_string(n) + ")",
                        where);
    }
    for (int a = 0; a < 3; ++a)
        for (int b = a + 1; b < 3; ++b)
            if (std::abs(dot(col[a], col[b])) > 1e-3)
                throw Error("direction matrix is not orthogonal (index axes " + std::to_string(a) + " and " + std::to_string(b) +
                                " are not perpendicular)",
                            where);
    // The assignment of index axes to patient axes that keeps the most of each direction;
    // for an orthonormal matrix some assignment always keeps more than cos(60 degrees) per axis.
    std::array<int, 3> perm{0, 1, 2}, best = perm;
    double bestScore = -1;
    do {
        double score = 0;
        for (int p = 0; p < 3; ++p) score += std::abs(col[perm[p]][p]);
        if (score > bestScore + 1e-12) bestScore = score, best = perm;
    } while (std::next_permutation(perm.begin(), perm.end()));
    PatientAxes axes;
    axes.source = best;
    for (int p = 0; p < 3; ++p) axes.flip[p] = col[best[p]][p] < 0;
    return axes;
}

Geometry patientFrameGeometry(const Geometry& g, const PatientAxes& axes) {
    Geometry out;
    Vec3 corner{0, 0, 0};  // old index of the new voxel (0, 0, 0)
    for (int p = 0; p < 3; ++p) {
        const int s = axes.source[p];
        out.dims[p] = g.dims[s];
        out.spacing[p] = g.spacing[s];
        const double sign = axes.flip[p] ? -1 : 1;
        for (int r = 0; r < 3; ++r) out.direction[r * 3 + p] = sign * g.direction[r * 3 + s];
        if (axes.flip[p]) corner[s] = g.dims[s] - 1;
    }
    out.origin = g.indexToPhysical(corner);
    return out;
}

template <class T>
Volume<T> toPatientFrame(Volume<T> v, const std::string& where) {
    const PatientAxes axes = patientAxesOf(v.geom, where);
    if (axes.identity()) return v;
    Volume<T> out(patientFrameGeometry(v.geom, axes));
    const std::array<std::ptrdiff_t, 3> oldStride{1, v.geom.dims[0], std::ptrdiff_t(v.geom.dims[0]) * v.geom.dims[1]};
    std::array<std::ptrdiff_t, 3> step{};
    std::ptrdiff_t base = 0;
    for (int p = 0; p < 3; ++p) {
        const std::ptrdiff_t s = oldStride[axes.source[p]];
        step[p] = axes.flip[p] ? -s : s;
        if (axes.flip[p]) base += (out.geom.dims[p] - 1) * s;
    }
    const auto& d = out.geom.dims;
    T* dst = out.voxels.data();
    for (int k = 0; k < d[2]; ++k)
        for (int j = 0; j < d[1]; ++j) {
            const T* src = v.voxels.data() + base + k * step[2] + j * step[1];
            for (int i = 0; i < d[0]; ++i) *dst++ = src[i * step[0]];
        }
    return out;
}

template CtVolume toPatientFrame(CtVolume, const std::string&);
template LabelVolume toPatientFrame(LabelVolume, const std::string&);

template <class T>
Volume<T> storedAs(const Volume<T>& v, const std::string& order, const std::string& where) {
    if (v.geom.direction != std::array<double, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1})
        throw Error("only a volume stored LPS with an identity direction can be re-stored", where);
    Geometry g;
    Vec3 corner{0, 0, 0};
    std::array<bool, 3> used{false, false, false};
    for (int a = 0; a < 3; ++a) {
        const char c = a < int(order.size()) ? char(std::toupper(static_cast<unsigned char>(order[a]))) : '?';
        const std::size_t pos = std::string("LPS").find(c), neg = std::string("RAI").find(c);
        const std::size_t p = pos != std::string::npos ? pos : neg;
        if (order.size() != 3 || p == std::string::npos || used[p])
            throw Error("storage order '" + order + "' must name each patient axis once (e.g. RAS, LPS, PIL)", where);
        used[p] = true;
        const bool negative = neg != std::string::npos;
        g.dims[a] = v.geom.dims[p];
        g.spacing[a] = v.geom.spacing[p];
        for (int r = 0; r < 3; ++r) g.direction[r * 3 + a] = r == int(p) ? (negative ? -1 : 1) : 0;
        if (negative) corner[p] = v.geom.dims[p] - 1;
    }
    g.origin = v.geom.indexToPhysical(corner);
    Volume<T> out(g);
    for (int k = 0; k < g.dims[2]; ++k)
        for (int j = 0; j < g.dims[1]; ++j)
            for (int i = 0; i < g.dims[0]; ++i) {
                const Vec3 src = v.geom.physicalToIndex(g.indexToPhysical({double(i), double(j), double(k)}));
                out.at(i, j, k) = v.at(int(std::lround(src.x)), int(std::lround(src.y)), int(std::lround(src.z)));
            }
    return out;
}

template CtVolume storedAs(const CtVolume&, const std::string&, const std::string&);
template LabelVolume storedAs(const LabelVolume&, const std::string&, const std::string&);

std::string storageOrder(const Geometry& g) {
    static const char kTowards[3][2] = {{'L', 'R'}, {'P', 'A'}, {'S', 'I'}};
    std::string name;
    for (int a = 0; a < 3; ++a) {
        const Vec3 c = g.axisDirection(a);
        int p = 0;
        for (int q = 1; q < 3; ++q)
            if (std::abs(c[q]) > std::abs(c[p])) p = q;
        name += kTowards[p][c[p] < 0 ? 1 : 0];
    }
    return name;
}

}  // namespace cbr
