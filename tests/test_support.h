// Shared test helpers: the ../shared folder (skip visibly where absent, fail under CI),
// scratch folders, running the cbrtf binary, and small synthetic volumes.
#pragma once

#include <cmath>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "volume/volume.h"

namespace cbr::test {

// The shared folder, or empty when it is absent (then the caller skips or fails).
std::filesystem::path sharedDir();
bool underCi();

#define REQUIRE_SHARED()                                                                                   \
    do {                                                                                                   \
        if (::cbr::test::sharedDir().empty()) {                                                            \
            if (::cbr::test::underCi()) FAIL() << "../shared is missing, and CI=true requires it";         \
            GTEST_SKIP() << "../shared is missing beside the repository: skipping a test that needs its data"; \
        }                                                                                                  \
    } while (0)

class ScratchDir {
public:
    ScratchDir();
    ~ScratchDir();
    const std::filesystem::path& path() const { return path_; }
    std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

private:
    std::filesystem::path path_;
};

struct RunResult {
    int exitCode = -1;
    std::string out, err;
};
// Runs the cbrtf executable with `args` (a shell-quoted string), capturing both streams.
RunResult runCbrtf(const std::string& args);
std::string cbrtfBinary();
// A failed run that printed exactly one line, `cbrtf: error: ...`, mentioning `mention`.
void expectOneErrorLine(const RunResult& r, const std::string& mention);

// The message of the cbr::Error that `f` throws, or "" if it throws none.
std::string errorOf(const std::function<void()>& f);

// A volume whose value is a linear function of the physical position, so trilinear
// interpolation reproduces it exactly.
CtVolume rampVolume(const Geometry& g, Vec3 gradient, double offset);
Geometry makeGeometry(std::array<int, 3> dims, Vec3 spacing, Vec3 origin = {0, 0, 0});

// The same voxels at the same physical positions, stored in another order: `order` names
// where each index axis increases towards ("RAS", "PIL", ...). `v` must be stored LPS
// with an identity direction (as phantoms are). Written from the geometry alone, not
// through the reader's own re-storing, so the two check each other.
template <class T>
Volume<T> storedAs(const Volume<T>& v, const std::string& order) {
    Geometry g;
    Vec3 corner{0, 0, 0};
    for (int a = 0; a < 3; ++a) {
        const std::size_t pos = std::string("LPS").find(order.at(a)), neg = std::string("RAI").find(order.at(a));
        if (pos == std::string::npos && neg == std::string::npos) throw std::invalid_argument("storage order " + order);
        const bool negative = neg != std::string::npos;
        const int p = int(negative ? neg : pos) % 3;
        g.dims[a] = v.geom.dims[p];
        g.spacing[a] = v.geom.spacing[p];
        for (int r = 0; r < 3; ++r) g.direction[r * 3 + a] = r == p ? (negative ? -1 : 1) : 0;
        if (negative) corner[p] = v.geom.dims[p] - 1;
    }
    g.origin = v.geom.indexToPhysical(corner);
    Volume<T> out(g);
    for (int k = 0; k < g.dims[2]; ++k)
        for (int j = 0; j < g.dims[1]; ++j)
            for (int i = 0; i < g.dims[0]; ++i) {
                const Vec3 src = v.geom.physicalToIndex(g.indexToPhysical({double(i), double(j), double(k)}));
                out.at(i, j, k) = v.at(int(std::lround(src.x)), int(std::lround(src.y)), int(std::lround(src.z)));
            }
    return out;
}

}  // namespace cbr::test
