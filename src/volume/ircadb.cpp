// 3D-IRCADb-01 reader and writer on top of the DICOM series functions.
#include "volume/ircadb.h"

#include <algorithm>

#include "core/error.h"
#include "volume/label_map.h"
#include "volume/volume_io.h"

namespace fs = std::filesystem;

namespace cbr {

bool isIrcadbPatient(const fs::path& dir) {
    std::error_code ec;
    return fs::is_directory(dir / "PATIENT_DICOM", ec) || fs::exists(dir / "PATIENT_DICOM.zip", ec);
}

IrcadbPatient readIrcadbPatient(const fs::path& dir, const SoiVocabulary& vocab, const StructureTable& table) {
    std::error_code ec;
    if (!fs::is_directory(dir / "PATIENT_DICOM", ec)) {
        if (fs::exists(dir / "PATIENT_DICOM.zip", ec))
            throw Error("PATIENT_DICOM is still zipped; unzip the patient's archives first", dir.string());
        throw Error("not a 3D-IRCADb patient folder (no PATIENT_DICOM/)", dir.string());
    }
    const fs::path masksDir = dir / "MASKS_DICOM";
    if (!fs::is_directory(masksDir, ec)) {
        if (fs::exists(dir / "MASKS_DICOM.zip", ec))
            throw Error("MASKS_DICOM is still zipped; unzip the patient's archives first", dir.string());
        throw Error("3D-IRCADb patient has no MASKS_DICOM/ folder", dir.string());
    }
    IrcadbPatient p;
    p.ct = readCtVolume(dir / "PATIENT_DICOM");

    struct Loaded {
        std::uint8_t label;
        std::size_t count;
        LabelVolume mask;
    };
    std::vector<Loaded> masks;
    const LabelVolume* skin = nullptr;
    LabelVolume skinMask;
    std::vector<fs::path> folders;
    for (const auto& entry : fs::directory_iterator(masksDir))
        if (entry.is_directory()) folders.push_back(entry.path());
    std::sort(folders.begin(), folders.end());
    for (const fs::path& folder : folders) {
        const std::string name = folder.filename().string();
        std::string target;
        if (auto t = vocab.find(name))
            target = name;
        else if (auto t2 = table.lookup(name))
            target = *t2;
        else {
            target = "other";
            p.unknownStructures.push_back(name);
        }
        const CtVolume raw = readCtVolume(folder);
        LabelVolume mask(raw.geom);
        for (std::size_t i = 0; i < raw.voxels.size(); ++i) mask.voxels[i] = raw.voxels[i] > 0;
        mask = alignToImageGrid(mask, p.ct.geom, folder);
        if (target == kBodyOutline) {
            skinMask = std::move(mask);
            skin = &skinMask;
            continue;
        }
        const auto label = vocab.find(target);
        if (!label) throw Error("structure maps to '" + target + "', which is not in this KB's vocabulary", folder.string());
        const std::size_t count = std::count(mask.voxels.begin(), mask.voxels.end(), 1);
        masks.push_back({*label, count, std::move(mask)});
    }
    p.labels = LabelVolume(p.ct.geom);
    for (std::size_t i = 0; i < p.ct.voxels.size(); ++i) {
        const bool body = skin ? skin->voxels[i] != 0 : p.ct.voxels[i] >= kAirThresholdHu;
        p.labels.voxels[i] = body ? SoiVocabulary::kOther : SoiVocabulary::kBackground;
    }
    std::stable_sort(masks.begin(), masks.end(), [](const Loaded& a, const Loaded& b) { return a.count > b.count; });
    for (const Loaded& m : masks)
        for (std::size_t i = 0; i < m.mask.voxels.size(); ++i)
            if (m.mask.voxels[i]) p.labels.voxels[i] = m.label;
    return p;
}

void writeIrcadbPatient(const fs::path& dir, const CtVolume& ct, const std::vector<NamedMask>& masks,
                        const DicomSeriesInfo& info) {
    fs::create_directories(dir / "PATIENT_DICOM");
    writeDicomSeries(ct, dir / "PATIENT_DICOM", info);
    std::uint64_t role = 1;
    for (const NamedMask& m : masks) {
        const fs::path folder = dir / "MASKS_DICOM" / m.name;
        fs::create_directories(folder);
        DicomSeriesInfo maskInfo = info;
        maskInfo.uidSeed = info.uidSeed + 7919 * role++;
        maskInfo.seriesDescription = m.name;
        writeDicomMask(m.mask, folder, maskInfo);
    }
}

}  // namespace cbr
