// The phantom's structures: what the label volume and the 3D-IRCADb masks are made of, and
// which SOI each one counts as. Owns the names and the mapping only; which voxel is which
// structure is tissue_classifier.h's. Internal to src/phantom/.
#pragma once

#include <cstdint>
#include <vector>

#include "phantom/phantom.h"

namespace cbr::phantom_detail {

enum Structure : std::uint8_t {
    kAir, kSkin, kFat, kMuscle, kPsoas, kDiaphragm, kBone, kDisc, kSpinalCanal, kCostalCartilage,
    kArtery, kVenous, kPortal, kLiver, kSpleen, kLeftKidney, kRightKidney, kLeftLung, kRightLung,
    kHeart, kEsophagus, kStomach, kDuodenum, kBowel, kColon, kPancreas, kGallbladder, kBladder,
    kStructureCount
};

std::vector<PhantomStructure> structureTable();

}  // namespace cbr::phantom_detail
