// Image + label-volume pairs with a JSON name map, the form of ../shared/data/realct/:
//   {"soi": {"0": "background_or_other", "1": "artery", ...},
//    "cases": {"<name>": {"files": {"ct": "<image>", "soi": "<labels>"}}}}
// ("ct_dicom_folder" may stand for "ct"). Names are SOIs, "background", "other",
// "background_or_other", or structure names the StructureTable knows.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "volume/soi.h"
#include "volume/structures.h"
#include "volume/volume.h"

namespace cbr {

// Where a label says only "background or other", voxels below this are air (background).
inline constexpr float kAirThresholdHu = -500.0f;

struct LabelMapCase {
    std::string name;
    std::filesystem::path image;   // file or DICOM folder
    std::filesystem::path labels;
};

struct LabelMapFile {
    std::filesystem::path path;
    std::map<int, std::string> valueNames;
    std::vector<LabelMapCase> cases;
};

LabelMapFile readLabelMapFile(const std::filesystem::path& path);

// Raw label values -> vocabulary labels. Throws on values absent from the map and on
// names that are neither SOIs nor known structures.
LabelVolume mapLabels(const LabelVolume& raw, const CtVolume& ct, const LabelMapFile& map,
                      const SoiVocabulary& vocab, const StructureTable& table);

// Brings labels onto the image's grid when both describe the same voxel centres with the
// axes flipped or permuted (e.g. a LAS label map for an LPS DICOM series); throws if the
// grids differ otherwise.
LabelVolume alignToImageGrid(const LabelVolume& labels, const Geometry& image,
                             const std::filesystem::path& labelsPath);

}  // namespace cbr
