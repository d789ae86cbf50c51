// Ray bands and ray locations: the pieces the fused retrieval adds to the paper's method.
#include <gtest/gtest.h>

#include "rays/coplanar_images.h"
#include "rays/ray_band.h"
#include "retrieval/ray_location.h"
#include "test_support.h"

using namespace cbr;
using namespace cbr::test;

TEST(RayBand, SamplesThePlaneAlongAndAcrossTheRay) {
    // HU = 2x + 3y + 5z on an anisotropic grid: bilinear sampling reproduces it exactly.
    const Geometry g = makeGeometry({40, 30, 20}, {1.5, 2, 2.5}, {-10, -20, 5});
    const CtVolume ct = rampVolume(g, {2, 3, 5}, 7);
    const SliceImage axial = axisSlice(ct, 2, 8);
    const double z = g.indexToPhysical({0, 0, 8}).z;
    const Vec3 entry{0, 10, z}, exit{30, 10, z};  // along x through the slice
    const BandOptions o{8, 2, 1};
    const SliceImage b = rayBand(axial, entry, exit, o);
    EXPECT_EQ(b.width, 35);   // 30 mm + 2 x 2 mm margin, every 1 mm
    EXPECT_EQ(b.height, 17);  // +-8 mm every 1 mm
    EXPECT_NEAR(b.uSpacing * (b.width - 1), b.vSpacing * (b.height - 1), 1e-9) << "declared physically square";
    auto hu = [](Vec3 p) { return 2 * p.x + 3 * p.y + 5 * p.z + 7; };
    for (int r : {0, 8, 16})
        for (int c : {0, 2, 20, 34}) {
            const Vec3 p = entry + Vec3{c - 2.0, r - 8.0, 0};  // columns along +x, rows along +y (the plane's v)
            EXPECT_NEAR(b.pixels[std::size_t(r) * b.width + c], hu(p), 1e-3) << r << "," << c;
        }
    // A ray running along the plane's rows: rows then follow the plane's u axis.
    const SliceImage c = rayBand(axial, {5, -10, z}, {5, 20, z}, o);
    EXPECT_NEAR(c.pixels[0], hu({5 - 8, -12, z}), 1e-3);
    // Outside the plane: air.
    const SliceImage edge = rayBand(axial, {-10, -20, z}, {20, -20, z}, o);
    EXPECT_EQ(edge.pixels[0], kOutsideHu);
}

TEST(RayBand, RejectsAZeroLengthRayAndBadOptions) {
    const Geometry g = makeGeometry({8, 8, 8}, {1, 1, 1});
    const SliceImage s = axisSlice(rampVolume(g, {1, 0, 0}, 0), 2, 3);
    EXPECT_NE(errorOf([&] { rayBand(s, {1, 1, 3}, {1, 1, 3}); }).find("non-zero length"), std::string::npos);
    EXPECT_NE(errorOf([&] { rayBand(s, {1, 1, 3}, {5, 1, 3}, {0, 1, 1}); }).find("positive"), std::string::npos);
}

TEST(RayLocation, NormalisesToTheBodyBoxAndIgnoresTheRaysAxisAndZ) {
    const Geometry g = makeGeometry({20, 10, 6}, {1, 1, 1});
    CtVolume ct(g, -1000.0f);
    for (int k = 1; k < 5; ++k)
        for (int j = 2; j < 8; ++j)
            for (int i = 5; i < 15; ++i) ct.at(i, j, k) = 40;
    const BodyBox box = bodyBoxOfVolume(ct);
    EXPECT_EQ(box.lo, (Vec3{5, 2, 1}));
    EXPECT_EQ(box.hi, (Vec3{14, 7, 4}));
    RayProfile r;
    r.entryVoxel = {5, 4.5, 1};
    r.exitVoxel = {14, 4.5, 1};
    EXPECT_EQ(bodyBoxOfRays({&r}).lo, (Vec3{5, 4.5, 1}));
    const RayLocation x = locateRay(box, r.entryVoxel, r.exitVoxel);
    EXPECT_FLOAT_EQ(x[0], 0.5f);
    EXPECT_FLOAT_EQ(x[1], 0.5f);
    EXPECT_FLOAT_EQ(x[2], 0.0f);
    const RayLocation y{0.9f, 0.1f, 1.0f};
    EXPECT_NEAR(locationDistance(x, y, 0), 0.4, 1e-6) << "an x ray compares y only";
    EXPECT_NEAR(locationDistance(x, y, 1), 0.4, 1e-6) << "a y ray compares x only";
    EXPECT_NEAR(locationDistance(x, y, 2), std::sqrt(0.32), 1e-6) << "a z ray compares x and y";
    EXPECT_NE(errorOf([&] { bodyBoxOfVolume(CtVolume(g, -1000.0f)); }).find("no body"), std::string::npos);
}
