// The web API's JSON bodies (app/server_api.h) against a one-phantom KB made once: every
// endpoint must answer with a status, whatever the body; a 500 is a bug.
#include <cstdlib>
#include <memory>

#include "app/server_api.h"
#include "design/kb_features.h"
#include "design/phantom_population.h"
#include "features/extractor.h"
#include "fuzz_support.h"
#include "kb/kb_build.h"

namespace fs = std::filesystem;

namespace {

cbr::ServerApi& api() {
    static std::unique_ptr<cbr::ServerApi> a = [] {
        const fs::path dir = fs::temp_directory_path() / ("cbrtf-api-fuzz-" + std::to_string(::getpid()));
        fs::remove_all(dir);
        fs::create_directories(dir);
        cbr::writePhantomPopulation(dir / "pop", {1, 5, cbr::PhantomLayout::Nifti, false, false, {}});
        cbr::KbBuildOptions o;
        o.progress = false;
        cbr::buildKb({dir / "pop"}, dir / "kb.sqlite", o);
        {
            cbr::KbStore kb = cbr::KbStore::open(dir / "kb.sqlite", true);
            auto extractor = cbr::makeExtractor(cbr::builtinExtractorSpec());
            cbr::computeKbFeatures(kb, *extractor, 16, false);
            cbr::computeKbBandFeatures(kb, false);
        }
        return std::make_unique<cbr::ServerApi>(dir / "kb.sqlite", std::vector<fs::path>{dir / "pop"});
    }();
    return *a;
}

void expectAnswered(const cbr::ApiResponse& r) {
    if (r.status >= 500) std::abort();
}

}  // namespace

// The KB is made here, outside the per-input timeout (it takes a minute under the sanitizers).
extern "C" int LLVMFuzzerInitialize(int*, char***) {
    api();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size == 0) return 0;
    // The first byte picks the endpoint, the rest is the body.
    const std::string body(reinterpret_cast<const char*>(data) + 1, size - 1);
    cbr::ServerApi& a = api();
    switch (data[0] % 7) {
        case 0: expectAnswered(a.query(body)); break;
        case 1: expectAnswered(a.pick(body)); break;
        case 2: expectAnswered(a.render(body)); break;
        case 3: expectAnswered(a.optimise(body)); break;
        case 4: expectAnswered(a.exportTf(body)); break;
        case 5: expectAnswered(a.importTf(body)); break;
        default: expectAnswered(a.volumeInfo(body)); break;
    }
    return 0;
}
