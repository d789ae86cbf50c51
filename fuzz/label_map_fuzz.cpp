// Label-map JSON files (volume/label_map.h) and the cases found through them.
#include "fuzz_support.h"
#include "volume/dataset.h"
#include "volume/label_map.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const auto path = cbr::fuzz::inputFile(data, size, ".json");
    cbr::fuzz::expectErrorsOnly([&] { cbr::readLabelMapFile(path); });
    cbr::fuzz::expectErrorsOnly([&] { cbr::discoverCases(path); });
    return 0;
}
