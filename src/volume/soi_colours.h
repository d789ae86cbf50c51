// The one colour table of SOIs: ColorBrewer Set1 (qualitative, 8 classes), one colour per
// SOI label value (2 onwards, cycling). Slice overlays, TF apexes and charts all use it, so
// a structure has the same colour everywhere.
#pragma once

#include <array>
#include <cstdint>

namespace cbr {

inline std::array<std::uint8_t, 3> soiColour(std::uint8_t label) {
    static constexpr std::array<std::array<std::uint8_t, 3>, 8> kSet1{{{228, 26, 28}, {55, 126, 184}, {77, 175, 74},
                                                                        {152, 78, 163}, {255, 127, 0}, {255, 255, 51},
                                                                        {166, 86, 40}, {247, 129, 191}}};
    return kSet1[(label - 2u) % kSet1.size()];
}

}  // namespace cbr
