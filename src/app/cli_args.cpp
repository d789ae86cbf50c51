// Argument parsing shared by the commands.
#include "app/cli_args.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/error.h"

namespace cbr {

std::vector<std::string> splitList(const std::string& csv) {
    std::vector<std::string> out;
    std::stringstream ss(csv);
    for (std::string item; std::getline(ss, item, ',');)
        if (!item.empty()) out.push_back(item);
    return out;
}

Vec3 parsePoint(const std::string& text, const std::string& option) {
    Vec3 p;
    char tail = 0;
    if (std::sscanf(text.c_str(), "%lf,%lf,%lf%c", &p.x, &p.y, &p.z, &tail) != 3 || !std::isfinite(p.x) ||
        !std::isfinite(p.y) || !std::isfinite(p.z))
        throw Error("expected a physical point x,y,z in mm, got '" + text + "'", option);
    return p;
}

ExtractorInfo kbExtractor(const KbStore& kb, const std::string& wanted) {
    const auto all = kb.extractors();
    for (const auto& e : all)
        if (wanted.empty() || e.id == wanted) return e;
    throw Error(wanted.empty() ? "the KB has no image features; run `cbrtf kb features`"
                               : "the KB has no features for extractor '" + wanted + "'",
                kb.path().string());
}

}  // namespace cbr
