#include "design/tf_legend.h"

#include <cmath>

#include "report/legend.h"

namespace cbr {

void drawTfLegend(RgbImage& image, const TransferFunction& tf) {
    std::vector<LegendEntry> entries;
    for (const TfComponent& c : tf.components) {
        // An imported curve is one component named "imported": the file's own name says more.
        LegendEntry e{tf.components.size() == 1 && !tf.name.empty() ? tf.name : c.name, {}};
        for (int k = 0; k < 3; ++k) e.colour[std::size_t(k)] = std::uint8_t(std::lround(255 * c.colour[std::size_t(k)]));
        entries.push_back(std::move(e));
    }
    drawLegend(image.rgb.data(), image.width, image.height, entries);
}

}  // namespace cbr
