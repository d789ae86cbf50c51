// MPR previews: radiological orientation (patient right on the viewer's left, anterior
// and superior up) and PNG output.
#include <fstream>

#include <gtest/gtest.h>

#include "render/mpr.h"
#include "test_support.h"

using namespace cbr;
using namespace cbr::test;

namespace {

// Brightest pixel of an image, as (x, y).
std::pair<int, int> brightest(const RgbImage& im) {
    int best = -1, bx = 0, by = 0;
    for (int y = 0; y < im.height; ++y)
        for (int x = 0; x < im.width; ++x)
            if (im.pixel(x, y)[0] > best) best = im.pixel(x, y)[0], bx = x, by = y;
    return {bx, by};
}

}  // namespace

TEST(Mpr, RadiologicalOrientation) {
    const Geometry g = makeGeometry({20, 20, 20}, {1, 1, 2});
    CtVolume ct(g, -1000);
    ct.at(16, 3, 17) = 1000;  // patient's left (+x), anterior (-y), superior (+z) in LPS
    const RgbImage axial = mprSlice(ct, nullptr, 2, 17, {0, 400}, 1.0);
    EXPECT_EQ(axial.width, 20);
    auto [ax, ay] = brightest(axial);
    EXPECT_GT(ax, 10) << "patient left shows on the viewer's right";
    EXPECT_LT(ay, 10) << "anterior is up";
    const RgbImage coronal = mprSlice(ct, nullptr, 1, 3, {0, 400}, 1.0);
    EXPECT_EQ(coronal.height, 39) << "slices keep their physical aspect (19 x 2 mm)";
    auto [cx, cy] = brightest(coronal);
    EXPECT_GT(cx, 10);
    EXPECT_LT(cy, 10) << "superior is up";
    const RgbImage sagittal = mprSlice(ct, nullptr, 0, 16, {0, 400}, 1.0);
    auto [sx, sy] = brightest(sagittal);
    EXPECT_LT(sx, 10) << "anterior on the left";
    EXPECT_LT(sy, 10);
}

TEST(Mpr, OverlayColoursSoisAndPngIsWritten) {
    ScratchDir tmp;
    const Geometry g = makeGeometry({10, 10, 10}, {1, 1, 1});
    CtVolume ct(g, 40);
    LabelVolume labels(g, 1);
    labels.at(5, 5, 5) = 2;
    const RgbImage im = mprSlice(ct, &labels, 2, 5, {40, 400}, 1.0);
    const auto* p = im.pixel(5, 5);
    EXPECT_GT(p[0], p[1]) << "artery is red in Set1";
    EXPECT_EQ(im.pixel(0, 0)[0], im.pixel(0, 0)[1]) << "`other` is not coloured";
    writePng(mprStrip(ct, &labels, {40, 400}, 64), tmp / "s.png");
    std::ifstream f(tmp / "s.png", std::ios::binary);
    char magic[8] = {};
    f.read(magic, 8);
    EXPECT_EQ(std::string(magic + 1, 3), "PNG");
}

TEST(Mpr, PixelOfAPhysicalPointMatchesTheImage) {
    const Geometry g = makeGeometry({20, 20, 20}, {1, 1, 2});
    CtVolume ct(g, -1000);
    ct.at(16, 3, 17) = 1000;
    const RgbImage axial = mprSlice(ct, nullptr, 2, 17, {0, 400}, 0.5);
    const auto [px, py] = mprPixel(g, 2, 0.5, g.indexToPhysical({16, 3, 17}));
    EXPECT_EQ(axial.pixel(int(std::lround(px)), int(std::lround(py)))[0], 255);
}
