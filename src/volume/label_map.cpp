// The JSON name-map adapter and grid alignment of label volumes.
#include "volume/label_map.h"

#include <array>
#include <cmath>
#include <fstream>

#include <nlohmann/json.hpp>

#include "core/error.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace cbr {

LabelMapFile readLabelMapFile(const fs::path& path) {
    std::ifstream in(path);
    if (!in) throw Error("cannot open label map", path.string());
    json j;
    try {
        j = json::parse(in);
    } catch (const json::exception& e) {
        throw Error("label map is not valid JSON: " + std::string(e.what()), path.string());
    }
    LabelMapFile m;
    m.path = path;
    if (!j.is_object() || !j.contains("soi") || !j["soi"].is_object())
        throw Error("label map has no \"soi\" object (value -> name)", path.string());
    for (const auto& [key, name] : j["soi"].items()) {
        int value = -1;
        try {
            std::size_t used = 0;
            value = std::stoi(key, &used);
            if (used != key.size()) value = -1;
        } catch (const std::exception&) {
        }
        if (value < 0 || value > 255 || !name.is_string())
            throw Error("label map entry \"" + key + "\" must map a value 0..255 to a name", path.string());
        m.valueNames[value] = name.get<std::string>();
    }
    const fs::path dir = path.parent_path();
    if (j.contains("cases")) {
        if (!j["cases"].is_object()) throw Error("label map's \"cases\" must be an object (name -> case)", path.string());
        for (const auto& item : j["cases"].items()) {
            const std::string& name = item.key();
            const json& c = item.value();
            const json files = c.is_object() ? c.value("files", json::object()) : json();
            if (!files.is_object()) throw Error("case '" + name + "' needs a \"files\" object", path.string());
            auto file = [&](const char* key) {
                if (!files.contains(key)) return std::string();
                if (!files[key].is_string())
                    throw Error("case '" + name + "': files." + key + " must be a file name", path.string());
                return files[key].get<std::string>();
            };
            const std::string ct = file("ct"), folder = file("ct_dicom_folder");
            const std::string image = ct.empty() ? folder : ct;
            const std::string labels = file("soi");
            if (image.empty() || labels.empty())
                throw Error("case '" + name + "' needs files.ct (or files.ct_dicom_folder) and files.soi", path.string());
            m.cases.push_back({name, dir / image, dir / labels});
        }
    }
    return m;
}

LabelVolume mapLabels(const LabelVolume& raw, const CtVolume& ct, const LabelMapFile& map, const SoiVocabulary& vocab,
                      const StructureTable& table) {
    constexpr int kSplit = 256;  // marker for "background_or_other"
    std::array<int, 256> lut;
    lut.fill(-1);
    for (const auto& [value, name] : map.valueNames) {
        if (auto v = vocab.find(name)) {
            lut[value] = *v;
            continue;
        }
        const std::string target = name == kBackgroundOrOther ? name : table.lookup(name).value_or("");
        if (target == kBackgroundOrOther)
            lut[value] = kSplit;
        else if (auto v = vocab.find(target))
            lut[value] = *v;
        else
            throw Error("unknown structure name '" + name + "' for label value " + std::to_string(value) +
                            " (not an SOI of this KB, nor a known structure)",
                        map.path.string());
    }
    LabelVolume out(raw.geom);
    for (std::size_t i = 0; i < raw.voxels.size(); ++i) {
        const int l = lut[raw.voxels[i]];
        if (l < 0)
            throw Error("label value " + std::to_string(raw.voxels[i]) + " occurs in the labels but not in the map",
                        map.path.string());
        out.voxels[i] = l == kSplit ? (ct.voxels[i] < kAirThresholdHu ? SoiVocabulary::kBackground : SoiVocabulary::kOther)
                                    : std::uint8_t(l);
    }
    return out;
}

LabelVolume alignToImageGrid(const LabelVolume& labels, const Geometry& image, const fs::path& labelsPath) {
    if (labels.geom.sameGrid(image)) return labels;
    // Label index = A * image index + t; accept only a signed permutation A and integer t.
    const Vec3 t = labels.geom.physicalToIndex(image.indexToPhysical({0, 0, 0}));
    std::array<Vec3, 3> col;
    for (int a = 0; a < 3; ++a) {
        Vec3 e{0, 0, 0};
        e[a] = 1;
        col[a] = labels.geom.physicalToIndex(image.indexToPhysical(e)) - t;
    }
    auto nearInt = [](double x) { return std::abs(x - std::round(x)) < 1e-3; };
    bool ok = nearInt(t.x) && nearInt(t.y) && nearInt(t.z);
    std::array<int, 3> axisOf{}, sign{};
    for (int a = 0; a < 3 && ok; ++a) {
        int hits = 0;
        for (int b = 0; b < 3; ++b) {
            const double c = col[a][b];
            if (std::abs(std::abs(c) - 1) < 1e-3) {
                axisOf[a] = b;
                sign[a] = c > 0 ? 1 : -1;
                ++hits;
            } else if (std::abs(c) > 1e-3) {
                ok = false;
            }
        }
        ok = ok && hits == 1;
    }
    std::array<int, 3> off{int(std::lround(t.x)), int(std::lround(t.y)), int(std::lround(t.z))};
    for (int a = 0; a < 3 && ok; ++a) {
        const int b = axisOf[a];
        const int lo = off[b], hi = off[b] + sign[a] * (image.dims[a] - 1);
        ok = std::min(lo, hi) >= 0 && std::max(lo, hi) < labels.geom.dims[b] && labels.geom.dims[b] == image.dims[a];
    }
    if (!ok) throw Error("label volume geometry differs from its image (size, spacing, origin or direction)", labelsPath.string());
    LabelVolume out(image);
    for (int k = 0; k < image.dims[2]; ++k)
        for (int j = 0; j < image.dims[1]; ++j)
            for (int i = 0; i < image.dims[0]; ++i) {
                std::array<int, 3> src = off;
                const int idx[3] = {i, j, k};
                for (int a = 0; a < 3; ++a) src[axisOf[a]] += sign[a] * idx[a];
                out.at(i, j, k) = labels.at(src[0], src[1], src[2]);
            }
    return out;
}

}  // namespace cbr
