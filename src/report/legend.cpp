// The legend box, drawn with OpenCV on a Mat that wraps the caller's pixels.
#include "report/legend.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

namespace cbr {

void drawLegend(std::uint8_t* rgb, int width, int height, const std::vector<LegendEntry>& entries) {
    if (entries.empty() || width < 32 || height < 32) return;
    cv::Mat image(height, width, CV_8UC3, rgb);  // RGB order: colours below are given as RGB too
    const double scale = std::clamp(width / 700.0, 0.35, 0.8);
    const int row = int(std::lround(26 * scale)) + 4, swatch = row - 8, pad = 6;
    const auto font = cv::FONT_HERSHEY_SIMPLEX;
    int textWidth = 0, shown = 0;
    for (const LegendEntry& e : entries) {
        if (pad + (shown + 1) * row + pad > height) break;
        int base = 0;
        textWidth = std::max(textWidth, cv::getTextSize(e.name, font, scale, 1, &base).width);
        ++shown;
    }
    const cv::Rect box(0, 0, std::min(width, pad + swatch + pad + textWidth + pad), pad + shown * row);
    cv::Mat area = image(box);
    area.convertTo(area, -1, 0.35, 0);  // darken what lies under the box, keep it visible
    for (int i = 0; i < shown; ++i) {
        const LegendEntry& e = entries[std::size_t(i)];
        const int y = pad + i * row;
        const cv::Scalar colour(e.colour[0], e.colour[1], e.colour[2]);
        cv::rectangle(image, {pad, y + 2, swatch, swatch}, colour, cv::FILLED);
        cv::putText(image, e.name, {pad + swatch + pad, y + swatch}, font, scale, {255, 255, 255}, 1, cv::LINE_AA);
    }
}

}  // namespace cbr
