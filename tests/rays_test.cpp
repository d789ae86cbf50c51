// Ray extraction: profiles at the physical step on anisotropic grids, SOI runs, the KB
// grid (192 non-empty rays), co-planar images, and oblique query rays.
#include <gtest/gtest.h>

#include "core/error.h"
#include "phantom/phantom.h"
#include "rays/coplanar_images.h"
#include "rays/oblique_ray.h"
#include "rays/profile_sampling.h"
#include "rays/ray_grid.h"
#include "test_support.h"

using namespace cbr;
using namespace cbr::test;

TEST(ProfileSampling, FixedPhysicalStepOnAnisotropicGrid) {
    const Geometry g = makeGeometry({40, 30, 12}, {0.7, 1.3, 3.1}, {5, -7, 11});
    const Vec3 grad{2, -3, 5};
    const CtVolume ramp = rampVolume(g, grad, 100);
    for (int axis = 0; axis < 3; ++axis) {
        Vec3 a{3, 4, 5}, b = a;
        a[axis] = 0;
        b[axis] = g.dims[axis] - 1;
        const Vec3 pa = g.indexToPhysical(a), pb = g.indexToPhysical(b);
        const RayProfile p = sampleSegment(ramp, nullptr, pa, pb, 1.0);
        const double length = (g.dims[axis] - 1) * g.spacing[axis];
        EXPECT_EQ(int(p.intensity.size()), int(std::floor(length)) + 1) << "axis " << axis;
        const Vec3 dir = normalized(pb - pa);
        for (std::size_t s = 0; s < p.intensity.size(); ++s) {
            const Vec3 x = pa + double(s) * dir;  // exactly s mm from the entry
            EXPECT_NEAR(p.intensity[s], 100 + dot(grad, x), 1e-3) << "axis " << axis << " sample " << s;
        }
        EXPECT_NEAR(norm(p.exitMm - p.entryMm), double(p.intensity.size() - 1), 1e-9);
    }
    const RayProfile half = sampleSegment(ramp, nullptr, g.indexToPhysical({0, 0, 0}), g.indexToPhysical({0, 0, 11}), 0.5);
    EXPECT_EQ(half.intensity.size(), std::size_t(std::floor(11 * 3.1 / 0.5)) + 1);
}

TEST(ProfileSampling, SoiNeedsMinimumRun) {
    const SoiVocabulary vocab = SoiVocabulary::defaults();
    const std::uint8_t liver = *vocab.find("liver"), bone = *vocab.find("bone");
    const std::vector<std::uint8_t> labels{0, 1, liver, liver, 1, bone, bone, bone, 1, liver, liver, liver, 0};
    EXPECT_EQ(soisAlong(labels, vocab, 3), (std::vector<std::uint8_t>{bone, liver}));
    EXPECT_EQ(soisAlong(labels, vocab, 4), (std::vector<std::uint8_t>{}));
    EXPECT_EQ(soisAlong({liver, liver}, vocab, 2), (std::vector<std::uint8_t>{liver}));
}

TEST(ProfileSampling, TrimKeepsTheBody) {
    RayProfile p;
    p.stepMm = 1;
    p.entryMm = {0, 0, 0};
    p.exitMm = {9, 0, 0};
    p.entryVoxel = {0, 0, 0};
    p.exitVoxel = {9, 0, 0};
    p.labels = {0, 1, 0, 1, 1, 1, 2, 1, 0, 0};
    p.intensity = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
    ASSERT_TRUE(trimToBody(p, 3));
    EXPECT_EQ(p.intensity, (std::vector<float>{3, 4, 5, 6, 7}));
    EXPECT_NEAR(p.entryMm.x, 3, 1e-12);
    EXPECT_NEAR(p.exitMm.x, 7, 1e-12);
    RayProfile air = p;
    air.labels.assign(air.labels.size(), 0);
    EXPECT_FALSE(trimToBody(air, 3));
}

class PhantomRays : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        phantom_ = new PhantomCase(generatePhantom(7, 3));
        rays_ = new VolumeRays(extractRays(phantom_->ct, phantom_->labels, SoiVocabulary::defaults(), RayParams{}));
    }
    static void TearDownTestSuite() {
        delete rays_;
        delete phantom_;
    }
    static PhantomCase* phantom_;
    static VolumeRays* rays_;
};
PhantomCase* PhantomRays::phantom_ = nullptr;
VolumeRays* PhantomRays::rays_ = nullptr;

TEST_F(PhantomRays, Has192NonEmptyRaysInTheirImages) {
    ASSERT_EQ(rays_->rays.size(), 192u);
    int perAxis[3] = {0, 0, 0};
    for (const RayRecord& r : rays_->rays) {
        ++perAxis[r.axis];
        ASSERT_GE(r.profile.labels.size(), 3u);
        EXPECT_NE(r.profile.labels.front(), SoiVocabulary::kBackground);
        EXPECT_NE(r.profile.labels.back(), SoiVocabulary::kBackground);
        EXPECT_EQ(r.profile.labels.size(), r.profile.intensity.size());
        EXPECT_NEAR(norm(r.profile.exitMm - r.profile.entryMm), (r.profile.intensity.size() - 1) * 1.0, 1e-6);
        EXPECT_EQ(r.sois, soisAlong(r.profile.labels, SoiVocabulary::defaults(), 3));
        for (int which : {r.imageA, r.imageB}) {
            const SliceImage& im = rays_->images.at(which);
            EXPECT_NE(im.normalAxis, r.axis);
            for (const Vec3& p : {r.profile.entryMm, r.profile.exitMm})
                EXPECT_NEAR(dot(p - im.origin, im.normal()), 0.0, 1e-6) << "ray point off its image plane";
        }
        EXPECT_LT(rays_->images[r.imageA].normalAxis, rays_->images[r.imageB].normalAxis);
    }
    EXPECT_EQ(perAxis[0], 64);
    EXPECT_EQ(perAxis[1], 64);
    EXPECT_EQ(perAxis[2], 64);
    EXPECT_LT(rays_->images.size(), 192u * 2) << "images are shared between rays";
}

TEST_F(PhantomRays, RaysDifferAndCoverSeveralSois) {
    std::set<std::uint8_t> seen;
    std::set<std::tuple<int, int, int>> positions;
    for (const RayRecord& r : rays_->rays) {
        seen.insert(r.sois.begin(), r.sois.end());
        positions.insert({r.axis, r.gridU, r.gridV});
    }
    EXPECT_EQ(positions.size(), 192u);
    EXPECT_GE(seen.size(), 3u);
}

TEST_F(PhantomRays, AxisSliceMatchesVoxels) {
    const SliceImage s = axisSlice(phantom_->ct, 1, 17);
    EXPECT_EQ(s.width, phantom_->ct.geom.dims[0]);
    EXPECT_EQ(s.height, phantom_->ct.geom.dims[2]);
    // Coronal, seen from the front: row 0 is the most superior slice.
    const int top = phantom_->ct.geom.dims[2] - 1;
    EXPECT_EQ(s.pixels[std::size_t(5) * s.width + 9], phantom_->ct.at(9, 17, top - 5));
    EXPECT_NEAR(s.v.z, -1, 1e-12);
    EXPECT_NEAR(s.pixelToPhysical(9, 5).z, phantom_->ct.geom.indexToPhysical({9, 17, double(top - 5)}).z, 1e-9);
}

TEST(ObliqueRay, LineOnAnAxialSliceHasThatSliceAsItsFirstImage) {
    const Geometry g = makeGeometry({30, 20, 10}, {1.5, 1.5, 3});
    const CtVolume ct = rampVolume(g, {1, 10, 100}, 0);
    const Vec3 a = g.indexToPhysical({2, 3, 4}), b = g.indexToPhysical({25, 15, 4});
    const QueryRay q = obliqueQuery(ct, nullptr, a, b);
    EXPECT_EQ(q.primaryAxis, 0);
    const SliceImage axial = axisSlice(ct, 2, 4);
    const SliceImage& im = q.images[1];  // normal z pairs with the KB's axial images
    EXPECT_EQ(im.normalAxis, 2);
    ASSERT_EQ(im.width, axial.width);
    ASSERT_EQ(im.height, axial.height);
    for (std::size_t i = 0; i < im.pixels.size(); ++i) ASSERT_NEAR(im.pixels[i], axial.pixels[i], 1e-2);
    // The other plane is perpendicular and also holds the ray.
    EXPECT_NEAR(dot(q.images[0].normal(), im.normal()), 0.0, 1e-9);
    for (const auto& plane : q.images)
        for (const Vec3& p : {q.profile.entryMm, q.profile.exitMm}) EXPECT_NEAR(dot(p - plane.origin, plane.normal()), 0, 1e-6);
}

TEST(ObliqueRay, ClipsToTheVolumeAndRejectsBadRays) {
    const Geometry g = makeGeometry({20, 20, 20}, {1, 1, 1});
    const CtVolume ct = rampVolume(g, {1, 0, 0}, 0);
    const QueryRay q = obliqueQuery(ct, nullptr, {-10, 5, 5}, {40, 15, 12});
    EXPECT_TRUE(g.containsIndex(q.profile.entryVoxel));
    EXPECT_TRUE(g.containsIndex(q.profile.exitVoxel));
    EXPECT_NEAR(q.profile.entryVoxel.x, 0, 1e-9);
    const QueryRay whole = obliqueQuery(ct, nullptr, {5, 5, 5}, {6, 5, 5}, {1.0, true, 3});
    EXPECT_EQ(whole.profile.intensity.size(), 20u);
    auto err = [&](Vec3 a, Vec3 b) {
        try {
            obliqueQuery(ct, nullptr, a, b);
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    EXPECT_NE(err({-10, -10, -10}, {-5, -30, -2}).find("misses the volume"), std::string::npos);
    EXPECT_NE(err({3, 3, 3}, {3, 3, 3}).find("zero length"), std::string::npos);
    EXPECT_NE(err({3, 3, 3}, {4.5, 3, 3}).find("at least 3"), std::string::npos);
}

TEST(ObliqueRay, ObliqueLabelsFollowTheVolume) {
    const Geometry g = makeGeometry({20, 20, 20}, {1, 1, 1});
    const CtVolume ct = rampVolume(g, {1, 0, 0}, 0);
    LabelVolume labels(g, 1);
    for (int k = 0; k < 20; ++k)
        for (int j = 0; j < 20; ++j)
            for (int i = 10; i < 20; ++i) labels.at(i, j, k) = 5;
    const QueryRay q = obliqueQuery(ct, &labels, {0, 2, 3}, {19, 12, 15});
    ASSERT_EQ(q.profile.labels.size(), q.profile.intensity.size());
    EXPECT_EQ(q.profile.labels.front(), 1);
    EXPECT_EQ(q.profile.labels.back(), 5);
    for (std::size_t s = 0; s < q.profile.labels.size(); ++s)
        EXPECT_EQ(q.profile.labels[s] == 5, q.profile.intensity[s] >= 9.5) << s;
}

TEST(ObliqueRay, AirAtBothEndsIsTrimmedLikeKbRays) {
    const Geometry g = makeGeometry({40, 10, 10}, {1, 1, 1});
    CtVolume ct(g, -1000);
    for (int k = 0; k < 10; ++k)
        for (int j = 0; j < 10; ++j)
            for (int i = 10; i < 30; ++i) ct.at(i, j, k) = 50;
    const QueryRay q = obliqueQuery(ct, nullptr, {0, 5, 5}, {39, 5, 5});
    EXPECT_EQ(q.profile.intensity.size(), 20u);
    EXPECT_NEAR(q.profile.entryMm.x, 10, 1e-9);
    EXPECT_NEAR(q.profile.exitMm.x, 29, 1e-9);
    QueryOptions keep;
    keep.trimAir = false;
    EXPECT_EQ(obliqueQuery(ct, nullptr, {0, 5, 5}, {39, 5, 5}, keep).profile.intensity.size(), 40u);
    EXPECT_NE(errorOf([&] { obliqueQuery(ct, nullptr, {0, 5, 5}, {8, 5, 5}); }).find("crosses only air"), std::string::npos);
}
