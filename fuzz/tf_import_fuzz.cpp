// Every TF reader on the same bytes: cbrtf JSON, Slicer .vp and .vp.json, Slicer's presets
// file (XML, through expat), ParaView JSON, and a re-export of whatever parses (which must
// parse again).
#include "fuzz_support.h"
#include "tf/tf_exchange.h"
#include "tf/tf_json.h"

#include <cstdlib>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    using cbr::TransferFunction;
    const auto roundTrip = [](const TransferFunction& tf) {
        if (cbr::parseTransferFunctionJson(cbr::formatTransferFunctionJson(tf), "re-export") != tf) std::abort();
    };
    cbr::fuzz::expectErrorsOnly([&] { roundTrip(cbr::parseTransferFunctionJson(text, "fuzz")); });
    cbr::fuzz::expectErrorsOnly([&] { cbr::fromSlicerVp(text, "fuzz"); });
    cbr::fuzz::expectErrorsOnly([&] { cbr::fromSlicerVpJson(text, "fuzz"); });
    cbr::fuzz::expectErrorsOnly([&] { cbr::fromParaViewJson(text, "fuzz"); });
    cbr::fuzz::expectErrorsOnly([&] { cbr::slicerPresetsFromXml(text, "fuzz"); });
    return 0;
}
