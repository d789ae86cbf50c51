// The phantom population: CT-like abdominal volumes with voxel labels, standing in for
// 3D-IRCADb-01 (../shared/PHANTOM.md). Pure generation in memory; writing the NIfTI or
// 3D-IRCADb layouts is design/phantom_population.h's job.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "volume/contrast_phase.h"
#include "volume/volume.h"

namespace cbr {

// Fine anatomical structures, as a 3D-IRCADb patient's MASKS_DICOM folders would name them.
// Each maps to one label of SoiVocabulary::defaults() (background, other or an SOI).
struct PhantomStructure {
    std::string name;       // e.g. "aorta" is written as "artery", "leftkidney", "portalvein", "stomach"
    std::uint8_t soiLabel;  // value in SoiVocabulary::defaults()
};

struct PhantomInfo {
    std::uint64_t seed = 0;          // this patient's own seed
    ContrastPhase phase = ContrastPhase::PortalVenous;
    double noiseSigmaHu = 0;
    std::string description;         // one line: size, phase, scan range, lesions...
};

struct PhantomCase {
    std::string id;                  // "phantom_000"
    CtVolume ct;                     // HU
    LabelVolume labels;              // SoiVocabulary::defaults() values
    LabelVolume structures;          // index into `structureTable`; 0 = air outside the body
    std::vector<PhantomStructure> structureTable;  // structureTable[structures value]
    PhantomInfo info;
};

// Patient `index` of the population with seed `populationSeed`. Deterministic: the same
// (populationSeed, index) gives the same bytes on every machine and any thread count.
PhantomCase generatePhantom(std::uint64_t populationSeed, int index);

}  // namespace cbr
