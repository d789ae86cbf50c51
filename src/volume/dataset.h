// What a user points cbrtf at: a label-map JSON (or a folder holding `labels.json`), a
// 3D-IRCADb patient folder, or a folder of 3D-IRCADb patients. Each becomes cases that
// load as a CT plus labels over the KB's vocabulary, on one grid.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "volume/label_map.h"
#include "volume/soi.h"
#include "volume/structures.h"
#include "volume/volume.h"

namespace cbr {

struct CaseSpec {
    enum class Layout { LabelMap, Ircadb };
    std::string name;
    Layout layout = Layout::LabelMap;
    std::filesystem::path image;   // LabelMap: image file or DICOM folder; Ircadb: patient folder
    std::filesystem::path labels;  // LabelMap only
    // LabelMap only: the file's value names, shared by all its cases (a copy per case would
    // grow with the square of the number of cases).
    std::shared_ptr<const LabelMapFile> map;
};

struct LabelledVolume {
    std::string name;
    std::string source;  // the path it was read from
    CtVolume ct;
    LabelVolume labels;
    std::vector<std::string> warnings;
};

std::vector<CaseSpec> discoverCases(const std::filesystem::path& input);
LabelledVolume loadCase(const CaseSpec& spec, const SoiVocabulary& vocab, const StructureTable& table);

}  // namespace cbr
