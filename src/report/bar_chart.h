// Grouped bar charts as PNG (drawn with OpenCV, whose headers stay in the .cpp): one group
// per category (an SOI, "All"), one bar per series (a method), values in [0, 1].
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace cbr {

struct BarChart {
    std::string title;
    std::string yLabel;
    std::vector<std::string> categories;
    std::vector<std::string> series;
    std::vector<std::vector<double>> values;  // values[series][category], in [0, 1]
};

void writeBarChart(const BarChart& chart, const std::filesystem::path& path);

}  // namespace cbr
