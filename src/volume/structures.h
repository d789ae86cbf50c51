// Structure names -> labels: which anatomical structure (a 3D-IRCADb mask folder, a
// TotalSegmentator class) counts as which SOI, as `other`, or as the body outline.
// The table is data: rules are glob patterns, first match wins.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace cbr {

// Target names besides SOI names: "other", "background", and these two.
inline constexpr const char* kBodyOutline = "body";                  // 3D-IRCADb `skin`: inside = not background
inline constexpr const char* kBackgroundOrOther = "background_or_other";  // split by intensity (see label_map.h)

struct StructureTable {
    std::vector<std::pair<std::string, std::string>> rules;  // (glob pattern, target)

    static StructureTable defaults();
    // Case-insensitive; nullopt for a name no rule matches.
    std::optional<std::string> lookup(const std::string& structure) const;
};

}  // namespace cbr
