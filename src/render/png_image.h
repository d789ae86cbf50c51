// RGB images in memory and their PNG output (libpng). Written atomically like every output.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace cbr {

struct RgbImage {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgb;  // row-major, 3 bytes per pixel

    RgbImage() = default;
    RgbImage(int w, int h, std::array<std::uint8_t, 3> fill = {0, 0, 0});
    std::uint8_t* pixel(int x, int y) { return &rgb[(std::size_t(y) * width + x) * 3]; }
    const std::uint8_t* pixel(int x, int y) const { return &rgb[(std::size_t(y) * width + x) * 3]; }
    // Copies `src` with its top-left corner at (x, y), clipped to this image.
    void paste(const RgbImage& src, int x, int y);
};

void writePng(const RgbImage& image, const std::filesystem::path& path);
// The PNG file's bytes, for HTTP answers and data URLs.
std::string encodePng(const RgbImage& image);
// `data:image/png;base64,...` of encodePng(image).
std::string pngDataUrl(const RgbImage& image);

}  // namespace cbr
