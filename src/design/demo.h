// The README's main job: phantoms, the KB with image features, and one query on an unseen
// phantom with a line across several SOIs, written as Markdown and a picture.
#pragma once

#include <cstdint>
#include <filesystem>

namespace cbr {

struct DemoOptions {
    std::filesystem::path out = "cbrtf-demo";
    int count = 20;
    std::uint64_t seed = 1;
    bool force = false;
};

void runDemo(const DemoOptions& o);

}  // namespace cbr
