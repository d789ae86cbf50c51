// Test helpers.
#include "test_support.h"

#include "core/error.h"

#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace fs = std::filesystem;

namespace cbr::test {

fs::path sharedDir() {
    const fs::path p = CBRTF_SHARED_DIR;
    std::error_code ec;
    return fs::is_directory(p / "data" / "realct", ec) ? fs::canonical(p) : fs::path();
}

bool underCi() {
    const char* ci = std::getenv("CI");
    return ci && std::string(ci) == "true";
}

ScratchDir::ScratchDir() {
    std::string tmpl = (fs::temp_directory_path() / "cbrtf-test-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
}

ScratchDir::~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
}

long residentKb(const void* start) {
    std::ifstream smaps("/proc/self/smaps");
    const auto want = reinterpret_cast<std::uintptr_t>(start);
    bool in = false;
    for (std::string line; std::getline(smaps, line);) {
        const auto dash = line.find('-');
        if (dash != std::string::npos && dash > 0 && line.find_first_not_of("0123456789abcdef") == dash) {
            in = std::stoull(line.substr(0, dash), nullptr, 16) == want;
            continue;
        }
        if (in && line.rfind("Rss:", 0) == 0) return std::stol(line.substr(4));
    }
    return -1;
}

std::string errorOf(const std::function<void()>& f) {
    try {
        f();
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

std::string cbrtfBinary() { return CBRTF_BINARY; }

RunResult runCbrtf(const std::string& args) {
    ScratchDir tmp;
    const fs::path out = tmp / "out", err = tmp / "err";
    const std::string cmd = cbrtfBinary() + " " + args + " >" + out.string() + " 2>" + err.string() + " </dev/null";
    const int status = std::system(cmd.c_str());
    auto slurp = [](const fs::path& p) {
        std::ifstream in(p);
        std::stringstream ss;
        ss << in.rdbuf();
        return ss.str();
    };
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
}

Geometry makeGeometry(std::array<int, 3> dims, Vec3 spacing, Vec3 origin) {
    Geometry g;
    g.dims = dims;
    g.spacing = spacing;
    g.origin = origin;
    return g;
}

TransferLut gradientRowsLut(const TransferLut& low, const TransferLut& high, std::size_t split) {
    TransferLut out = low;
    out.gradientRows = 16;
    out.rgba.clear();
    out.component.clear();
    for (std::size_t r = 0; r < out.gradientRows; ++r) {
        const TransferLut& row = r < split ? low : high;
        out.rgba.insert(out.rgba.end(), row.rgba.begin(), row.rgba.end());
        out.component.insert(out.component.end(), row.component.begin(), row.component.end());
    }
    return out;
}

CtVolume rampVolume(const Geometry& g, Vec3 gradient, double offset) {
    CtVolume v(g);
    for (int k = 0; k < g.dims[2]; ++k)
        for (int j = 0; j < g.dims[1]; ++j)
            for (int i = 0; i < g.dims[0]; ++i)
                v.at(i, j, k) = float(offset + dot(gradient, g.indexToPhysical({double(i), double(j), double(k)})));
    return v;
}

void expectOneErrorLine(const RunResult& r, const std::string& mention) {
    EXPECT_NE(r.exitCode, 0);
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("cbrtf: error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(mention), std::string::npos) << r.err;
}

}  // namespace cbr::test
