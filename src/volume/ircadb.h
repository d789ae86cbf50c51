// The 3D-IRCADb-01 patient layout: PATIENT_DICOM/ (the CT) and MASKS_DICOM/<structure>/
// (binary mask series). Structure names map to labels through a StructureTable.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "volume/dicom_series.h"
#include "volume/soi.h"
#include "volume/structures.h"
#include "volume/volume.h"

namespace cbr {

bool isIrcadbPatient(const std::filesystem::path& dir);

struct IrcadbPatient {
    CtVolume ct;
    LabelVolume labels;
    std::vector<std::string> unknownStructures;  // mapped to `other`
};

// Where masks overlap, the smaller structure wins (a tumour or vessel inside an organ).
// Voxels outside every mask are `other` inside `skin` and background outside it; without
// a `skin` mask, voxels below kAirThresholdHu are background.
IrcadbPatient readIrcadbPatient(const std::filesystem::path& dir, const SoiVocabulary& vocab,
                                const StructureTable& table);

struct NamedMask {
    std::string name;
    Volume<std::uint8_t> mask;  // non-zero = inside
};

// Writes PATIENT_DICOM/ and MASKS_DICOM/<name>/ into `dir`, which must exist.
void writeIrcadbPatient(const std::filesystem::path& dir, const CtVolume& ct, const std::vector<NamedMask>& masks,
                        const DicomSeriesInfo& info);

}  // namespace cbr
