// The patient: global draws (protocol and scan range, size, fat, contrast phase and
// injection, reconstruction kernel, slice thickness, noise, pose), each dealt or drawn from
// the patient's own streams. Owns no anatomy and no CT values (intensities.h).
// Internal to src/phantom/.
#pragma once

#include <cstdint>

#include "core/vec3.h"
#include "volume/contrast_phase.h"

namespace cbr::phantom_detail {

enum class Protocol { UpperAbdomen, AbdomenPelvis, ChestAbdomen, LowerAbdomen };

const char* protocolName(Protocol p);

// The scanner: reconstruction kernel and slice thickness. A sharp kernel keeps edges and
// doubles the noise; a thick slice averages tissues along z (the partial-volume effect).
enum class Kernel { Smooth, Standard, Sharp };

const char* kernelName(Kernel k);

struct Patient {
    std::uint64_t seed = 0;
    Protocol protocol = Protocol::UpperAbdomen;
    double ws = 1, hs = 1;          // body frame width and height scales
    double fat = 20, belly = 0, muscularity = 1;
    ContrastPhase phase = ContrastPhase::PortalVenous;
    bool oralContrast = false;
    double contrast = 1;            // injection strength
    Kernel kernel = Kernel::Standard;
    double sliceThickness = 2.5;    // mm, reconstructed (may exceed the slice spacing)
    double noiseSigma = 12, blurXY = 0.6, blurZ = 0.5;  // HU; voxels
    double zLo = 0, zHi = 250;      // anatomical scan range, mm
    double spacingZ = 2.5;          // in-plane spacing follows the body size in chooseGeometry
    Vec3 angles;                    // small rotations (rad) about x, y, z
};

Patient drawPatient(std::uint64_t populationSeed, int index, std::uint64_t seed);

}  // namespace cbr::phantom_detail
