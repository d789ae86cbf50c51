// Patient-frame storage: cbrtf keeps every volume with its index axes along the patient's
// L, P and S axes (LPS, as DICOM), whatever order the file stored it in (RAS, LPS, permuted
// axes, DICOM slices head- or feet-first). Rays, co-planar images and profiles are cut in
// voxel order everywhere else, so this one re-storing makes them patient-frame quantities
// and the storage order cannot change a result. Pure: no I/O.
#pragma once

#include <array>
#include <string>

#include "volume/volume.h"

namespace cbr {

// New index axis p (0 = L, 1 = P, 2 = S) is stored index axis `source[p]`, reversed when
// `flip[p]`. For oblique scans (a tilted gantry) the axes are the nearest ones; the small
// rotation that remains stays in the direction matrix.
struct PatientAxes {
    std::array<int, 3> source{0, 1, 2};
    std::array<bool, 3> flip{false, false, false};
    bool identity() const { return source == std::array<int, 3>{0, 1, 2} && !flip[0] && !flip[1] && !flip[2]; }
};

// Throws Error naming `where` when the direction matrix is degenerate (a zero, non-finite
// or repeated axis) or not orthonormal.
PatientAxes patientAxesOf(const Geometry& g, const std::string& where);

// The geometry after re-storing (physical positions of all voxels unchanged).
Geometry patientFrameGeometry(const Geometry& g, const PatientAxes& axes);

template <class T>
Volume<T> toPatientFrame(Volume<T> v, const std::string& where);

// The inverse, for writing: the same voxels at the same physical positions stored in
// `order` ("RAS", "PIL", ...: where each index axis increases towards). `v` must be in the
// patient frame with an identity direction; Error naming `where` otherwise, or for an
// order that does not name each patient axis once.
template <class T>
Volume<T> storedAs(const Volume<T>& v, const std::string& order, const std::string& where);

// Short storage-order name of a geometry, e.g. "RAS", "LPS", "PIL" (letters name where each
// index axis increases towards); for reports and messages.
std::string storageOrder(const Geometry& g);

}  // namespace cbr
