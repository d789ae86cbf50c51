// Shared test helpers: the ../shared folder (skip visibly where absent, fail under CI),
// scratch folders, running the cbrtf binary, and small synthetic volumes.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "tf/transfer_lut.h"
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

// The resident kB of this process's mapping that starts at `start` (/proc/self/smaps);
// -1 when no mapping starts there.
long residentKb(const void* start);

// The message of the cbr::Error that `f` throws, or "" if it throws none.
std::string errorOf(const std::function<void()>& f);

// A volume whose value is a linear function of the physical position, so trilinear
// interpolation reproduces it exactly.
CtVolume rampVolume(const Geometry& g, Vec3 gradient, double offset);
Geometry makeGeometry(std::array<int, 3> dims, Vec3 spacing, Vec3 origin = {0, 0, 0});

// A 2D LUT of 16 gradient rows from 1D ones of the same grid: `low` in rows 0..split-1,
// `high` in the rest (split 16: `low` in every row, a 2D LUT that ignores the gradient).
TransferLut gradientRowsLut(const TransferLut& low, const TransferLut& high, std::size_t split);


}  // namespace cbr::test
