// Input discovery and case loading.
#include "volume/dataset.h"

#include <algorithm>

#include "core/error.h"
#include "volume/ircadb.h"
#include "volume/volume_io.h"

namespace fs = std::filesystem;

namespace cbr {
namespace {

std::vector<CaseSpec> labelMapCases(const fs::path& jsonPath) {
    const auto map = std::make_shared<const LabelMapFile>(readLabelMapFile(jsonPath));
    if (map->cases.empty()) throw Error("label map lists no cases", jsonPath.string());
    std::vector<CaseSpec> out;
    for (const LabelMapCase& c : map->cases) out.push_back({c.name, CaseSpec::Layout::LabelMap, c.image, c.labels, map});
    return out;
}

}  // namespace

std::vector<CaseSpec> discoverCases(const fs::path& input) {
    std::error_code ec;
    if (!fs::exists(input, ec)) throw Error("no such file or folder", input.string());
    if (fs::is_regular_file(input, ec)) {
        if (input.extension() == ".json") return labelMapCases(input);
        throw Error("expected a label-map .json, a 3D-IRCADb patient folder or a folder of them", input.string());
    }
    if (fs::exists(input / "labels.json", ec)) return labelMapCases(input / "labels.json");
    const std::string stem = fs::absolute(input).lexically_normal().filename().string();
    if (isIrcadbPatient(input)) return {{stem.empty() ? input.string() : stem, CaseSpec::Layout::Ircadb, input, {}, {}}};
    std::vector<fs::path> patients;
    for (const auto& entry : fs::directory_iterator(input, ec))
        if (entry.is_directory() && isIrcadbPatient(entry.path())) patients.push_back(entry.path());
    if (patients.empty())
        throw Error("no volumes found: expected labels.json, PATIENT_DICOM/ or 3D-IRCADb patient folders", input.string());
    std::sort(patients.begin(), patients.end());
    std::vector<CaseSpec> out;
    for (const fs::path& p : patients) out.push_back({p.filename().string(), CaseSpec::Layout::Ircadb, p, {}, {}});
    return out;
}

LabelledVolume loadCase(const CaseSpec& spec, const SoiVocabulary& vocab, const StructureTable& table) {
    LabelledVolume v;
    v.name = spec.name;
    v.source = spec.image.string();
    if (spec.layout == CaseSpec::Layout::Ircadb) {
        IrcadbPatient p = readIrcadbPatient(spec.image, vocab, table);
        v.ct = std::move(p.ct);
        v.labels = std::move(p.labels);
        for (const auto& s : p.unknownStructures)
            v.warnings.push_back("unknown structure '" + s + "' in " + spec.image.string() + " counted as other");
        return v;
    }
    v.ct = readCtVolume(spec.image);
    const LabelVolume raw = alignToImageGrid(readLabelVolume(spec.labels), v.ct.geom, spec.labels);
    v.labels = mapLabels(raw, v.ct, *spec.map, vocab, table);
    return v;
}

}  // namespace cbr
