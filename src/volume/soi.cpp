// SOI vocabulary parsing and look-up.
#include "volume/soi.h"

#include <algorithm>
#include <cctype>
#include <sstream>

#include "core/error.h"

namespace cbr {

SoiVocabulary SoiVocabulary::defaults() {
    return {{"background", "other", "artery", "bone", "kidney", "liver", "lung", "spleen"}};
}

std::optional<std::uint8_t> SoiVocabulary::find(const std::string& name) const {
    for (std::size_t v = 0; v < names.size(); ++v)
        if (names[v] == name) return std::uint8_t(v);
    return std::nullopt;
}

SoiVocabulary SoiVocabulary::fromSoiList(const std::string& csv) {
    SoiVocabulary voc{{"background", "other"}};
    std::stringstream ss(csv);
    std::string name;
    while (std::getline(ss, name, ',')) {
        const bool valid = !name.empty() && std::all_of(name.begin(), name.end(), [](unsigned char c) {
            return std::islower(c) || std::isdigit(c) || c == '_';
        });
        if (!valid) throw Error("SOI name '" + name + "' must be lower-case letters, digits or '_'", "sois");
        if (voc.find(name)) throw Error("SOI '" + name + "' is listed twice or is reserved", "sois");
        voc.names.push_back(name);
    }
    if (voc.names.size() < 3) throw Error("the SOI list is empty", "sois");
    if (voc.names.size() > 64) throw Error("at most 62 SOIs are supported", "sois");
    return voc;
}

}  // namespace cbr
