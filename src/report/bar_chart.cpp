// Bar chart rendering: axes with ticks every 0.1, ColorBrewer Set2 bars, a legend.
#include "report/bar_chart.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/paths.h"

namespace cbr {

void writeBarChart(const BarChart& c, const std::filesystem::path& path) {
    if (c.categories.empty() || c.series.empty() || c.values.size() != c.series.size())
        throw Error("a bar chart needs categories and one value row per series", path.string());
    static const cv::Scalar kSet2[] = {{165, 194, 102}, {98, 141, 252}, {203, 160, 141}, {195, 138, 231},
                                       {84, 216, 166},  {47, 217, 255}, {148, 196, 229}, {179, 179, 179}};  // BGR
    const int groupW = 40 + 22 * int(c.series.size()), left = 70, top = 50, plotH = 320;
    const int legendH = 22 * int(c.series.size()) + 10;
    const int width = left + groupW * int(c.categories.size()) + 30, height = top + plotH + 60 + legendH;
    cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
    const auto font = cv::FONT_HERSHEY_SIMPLEX;
    cv::putText(img, c.title, {left, 30}, font, 0.6, {0, 0, 0}, 1, cv::LINE_AA);
    for (int t = 0; t <= 10; ++t) {
        const int y = top + plotH - t * plotH / 10;
        cv::line(img, {left, y}, {width - 20, y}, t ? cv::Scalar(225, 225, 225) : cv::Scalar(0, 0, 0), 1);
        char label[8];
        std::snprintf(label, sizeof label, "%.1f", t / 10.0);
        cv::putText(img, label, {left - 40, y + 5}, font, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
    }
    cv::putText(img, c.yLabel, {8, top - 12}, font, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
    for (std::size_t g = 0; g < c.categories.size(); ++g) {
        const int x0 = left + int(g) * groupW + 20;
        for (std::size_t s = 0; s < c.series.size(); ++s) {
            if (c.values[s].size() != c.categories.size()) throw Error("a bar chart series has the wrong length", path.string());
            const double v = std::clamp(c.values[s][g], 0.0, 1.0);
            const int x = x0 + int(s) * 22, y = top + plotH - int(v * plotH);
            cv::rectangle(img, {x, y}, {x + 18, top + plotH}, kSet2[s % 8], cv::FILLED);
            cv::rectangle(img, {x, y}, {x + 18, top + plotH}, {80, 80, 80}, 1);
        }
        cv::putText(img, c.categories[g], {x0, top + plotH + 22}, font, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
    }
    for (std::size_t s = 0; s < c.series.size(); ++s) {
        const int y = top + plotH + 45 + 22 * int(s);
        cv::rectangle(img, {left, y - 12}, {left + 16, y + 2}, kSet2[s % 8], cv::FILLED);
        cv::putText(img, c.series[s], {left + 24, y}, font, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
    }
    const std::filesystem::path tmp = temporarySibling(path);
    if (!cv::imwrite(tmp.string(), img)) throw Error("cannot write chart", path.string());
    commitTemporary(tmp, path);
}

}  // namespace cbr
