// The SOI vocabulary: label value -> name. It is data (a KB may carry another set);
// value 0 is always `background` and value 1 `other`, the SOIs follow.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace cbr {

struct SoiVocabulary {
    std::vector<std::string> names;  // names[label value]

    static SoiVocabulary defaults();  // background, other, artery, bone, kidney, liver, lung, spleen
    static constexpr std::uint8_t kBackground = 0;
    static constexpr std::uint8_t kOther = 1;

    std::optional<std::uint8_t> find(const std::string& name) const;
    bool isSoi(std::uint8_t v) const { return v > kOther && v < names.size(); }
    std::size_t size() const { return names.size(); }
    // Parses "a,b,c" into background, other, a, b, c; throws Error on duplicates or bad names.
    static SoiVocabulary fromSoiList(const std::string& csv);
    friend bool operator==(const SoiVocabulary&, const SoiVocabulary&) = default;
};

}  // namespace cbr
