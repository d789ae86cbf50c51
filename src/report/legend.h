// A colour legend drawn into an RGB image (OpenCV's Hershey font, whose headers stay in the
// .cpp): one row per entry, a swatch in its colour and its name, on a translucent dark box
// in the image's top-left corner, so a rendering says which colour is which structure.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace cbr {

struct LegendEntry {
    std::string name;
    std::array<std::uint8_t, 3> colour{255, 255, 255};
};

// `rgb` holds width x height pixels, 3 bytes each, row-major. Text is scaled to the image
// (legible from 128 pixels up); entries that do not fit below each other are left out.
void drawLegend(std::uint8_t* rgb, int width, int height, const std::vector<LegendEntry>& entries);

}  // namespace cbr
