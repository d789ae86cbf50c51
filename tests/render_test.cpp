// The camera, picking, the min/max bricks and the DVR ray caster: view orientation in LPS,
// validation of every argument, silhouettes and colours of small synthetic volumes, and the
// speed features (empty-space skipping, early termination, threads) against the plain march.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "render/camera.h"
#include "render/normal_map.h"
#include "render/ray_march.h"
#include "render/raycaster.h"
#include "test_support.h"

using namespace cbr;
using namespace cbr::test;

namespace {

// 1 HU per bin over -1024..3071; opacity `alpha` and colour `rgb` on [lo, hi], clear elsewhere.
TransferLut boxLut(float lo, float hi, float alpha, std::array<float, 3> rgb) {
    TransferLut lut;
    lut.rgba.assign(4096, {0, 0, 0, 0});
    lut.component.assign(4096, -1);
    for (int b = 0; b < 4096; ++b) {
        const float hu = lut.huMin + float(b);
        if (hu >= lo && hu <= hi) lut.rgba[b] = {rgb[0], rgb[1], rgb[2], alpha}, lut.component[b] = 0;
    }
    return lut;
}

// Air with an axis-aligned box of `hu` over index range [lo, hi) on every axis.
CtVolume boxVolume(const Geometry& g, std::array<int, 3> lo, std::array<int, 3> hi, float hu) {
    CtVolume v(g, -1000);
    for (int k = lo[2]; k < hi[2]; ++k)
        for (int j = lo[1]; j < hi[1]; ++j)
            for (int i = lo[0]; i < hi[0]; ++i) v.at(i, j, k) = hu;
    return v;
}

// Soft blobs of several intensities plus noise: enough structure for skipping to matter.
CtVolume blobVolume(std::uint32_t seed) {
    const Geometry g = makeGeometry({40, 36, 30}, {1.0, 1.2, 1.5}, {-20, -21, -22});
    CtVolume v(g, -1000);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    struct Blob {
        Vec3 c;
        double r, hu;
    };
    std::vector<Blob> blobs;
    for (int n = 0; n < 6; ++n)
        blobs.push_back({g.indexToPhysical({u(rng) * 40, u(rng) * 36, u(rng) * 30}), 4 + 8 * u(rng), -200 + 1400 * u(rng)});
    std::normal_distribution<double> noise(0, 15);
    for (int k = 0; k < g.dims[2]; ++k)
        for (int j = 0; j < g.dims[1]; ++j)
            for (int i = 0; i < g.dims[0]; ++i) {
                const Vec3 p = g.indexToPhysical({double(i), double(j), double(k)});
                double hu = -1000;
                for (const auto& b : blobs)
                    if (norm(p - b.c) < b.r) hu = std::max(hu, b.hu);
                v.at(i, j, k) = float(hu + noise(rng));
            }
    return v;
}

TransferLut tissueLut() {
    TransferLut lut = boxLut(-300, 1500, 0, {0, 0, 0});
    for (int b = 0; b < 4096; ++b) {
        const float hu = lut.huMin + float(b);
        if (hu < -300 || hu > 1500) continue;
        const float s = (hu + 300) / 1800;
        lut.rgba[b] = {0.9f, 0.3f + 0.6f * s, 0.2f + 0.3f * s, 0.05f + 0.3f * s};
    }
    return lut;
}

// A 2D LUT: `lo`..`hi` HU drawn warm below gradient row `split`, cool from it on.
TransferLut twoBandLut(float lo, float hi, std::size_t split) {
    return gradientRowsLut(boxLut(lo, hi, 0.2f, {0.9f, 0.3f, 0.1f}), boxLut(lo, hi, 0.2f, {0.1f, 0.8f, 0.3f}), split);
}

int maxChannelDifference(const RgbImage& a, const RgbImage& b) {
    int d = 0;
    for (std::size_t i = 0; i < a.rgb.size(); ++i) d = std::max(d, std::abs(int(a.rgb[i]) - int(b.rgb[i])));
    return d;
}

double meanChannelDifference(const RgbImage& a, const RgbImage& b) {
    double sum = 0;
    for (std::size_t i = 0; i < a.rgb.size(); ++i) sum += std::abs(int(a.rgb[i]) - int(b.rgb[i]));
    return sum / double(a.rgb.size());
}

bool isColour(const RgbImage& im, int x, int y, std::array<std::uint8_t, 3> c) {
    const auto* p = im.pixel(x, y);
    return p[0] == c[0] && p[1] == c[1] && p[2] == c[2];
}

// Columns of row `y` that differ from the background colour.
std::pair<int, int> rowExtent(const RgbImage& im, int y, std::array<std::uint8_t, 3> bg) {
    int lo = im.width, hi = -1;
    for (int x = 0; x < im.width; ++x)
        if (!isColour(im, x, y, bg)) lo = std::min(lo, x), hi = std::max(hi, x);
    return {lo, hi};
}

void expectNear(Vec3 a, Vec3 b, double tol = 1e-9) {
    EXPECT_NEAR(a.x, b.x, tol);
    EXPECT_NEAR(a.y, b.y, tol);
    EXPECT_NEAR(a.z, b.z, tol);
}

}  // namespace

TEST(Camera, DefaultIsAnteriorWithSuperiorUp) {
    const Geometry g = makeGeometry({21, 31, 11}, {1, 1, 2}, {-10, 5, 100});
    const Camera c = makeCamera(g, {});
    expectNear(c.forward, {0, 1, 0});  // looking from the patient's front toward posterior (+y)
    expectNear(c.up, {0, 0, 1});       // superior up
    expectNear(c.right, {1, 0, 0});    // the patient's left on the viewer's right
    expectNear(c.target, {0, 20, 110});
    EXPECT_LT(c.eye.y, 5) << "the eye is in front of the volume";
    EXPECT_EQ(c.width, 512);
    EXPECT_EQ(c.projection, Projection::orthographic);
}

TEST(Camera, AzimuthElevationAndRollTurnTheFrame) {
    const Geometry g = makeGeometry({20, 20, 20}, {1, 1, 1});
    CameraSpec s;
    s.azimuthDeg = 90;
    expectNear(makeCamera(g, s).forward, {-1, 0, 0});  // eye at the patient's left
    s.azimuthDeg = 180;
    expectNear(makeCamera(g, s).forward, {0, -1, 0});  // posterior view
    expectNear(makeCamera(g, s).right, {-1, 0, 0});
    s = {};
    s.elevationDeg = 90;
    expectNear(makeCamera(g, s).forward, {0, 0, -1});  // from above the head, looking down
    expectNear(makeCamera(g, s).up, {0, 1, 0});
    s.elevationDeg = -90;
    expectNear(makeCamera(g, s).forward, {0, 0, 1});
    s = {};
    s.rollDeg = 90;
    expectNear(makeCamera(g, s).up, {1, 0, 0});
    for (double az : {-400.0, 17.0, 123.0})
        for (double el : {-90.0, -33.0, 0.0, 61.0, 90.0}) {
            s = {};
            s.azimuthDeg = az;
            s.elevationDeg = el;
            s.rollDeg = az / 3;
            const Camera c = makeCamera(g, s);
            EXPECT_NEAR(norm(c.forward), 1, 1e-12);
            EXPECT_NEAR(dot(c.forward, c.up), 0, 1e-12);
            expectNear(cross(c.forward, c.up), c.right, 1e-12);  // right-handed screen frame
        }
}

TEST(Camera, ZoomAndFieldOfViewSetThePixelSize) {
    const Geometry g = makeGeometry({11, 11, 11}, {1, 1, 1});  // 10 mm across; bounding sphere radius 5*sqrt(3)
    CameraSpec s;
    s.width = 100;
    s.height = 50;
    EXPECT_NEAR(makeCamera(g, s).pixelSize, 1.03 * 10 / 50, 1e-12) << "the box's projection fits the tighter side";
    s.zoom = 2;
    EXPECT_NEAR(makeCamera(g, s).pixelSize, 1.03 * 5 / 50, 1e-12);
    s.projection = Projection::perspective;
    s.fieldOfViewDeg = 90;
    const Camera p = makeCamera(g, s);
    EXPECT_NEAR(p.pixelSize, 2 * 1.0 / (2 * 50), 1e-12);
    EXPECT_NEAR(norm(p.target - p.eye), 5 * std::sqrt(3.0) / std::sin(std::numbers::pi / 4), 1e-9);
}

// The default view frames the body, not the air around it, and sees a thin slab face-on.
TEST(Camera, FramesTheGivenBoxAndSeesAThinSlabFaceOn) {
    const Geometry g = makeGeometry({101, 101, 101}, {1, 1, 1});
    CameraSpec s;
    s.width = s.height = 100;
    const ViewBox body{{20, 40, 30}, {80, 60, 70}};  // 60 wide (x), 20 deep (y), 40 tall (z)
    const Camera c = makeCamera(g, s, body);
    EXPECT_NEAR(c.target.x, 50, 1e-9);
    EXPECT_NEAR(c.target.y, 50, 1e-9);
    EXPECT_NEAR(c.target.z, 50, 1e-9);
    EXPECT_NEAR(c.pixelSize, 1.03 * 60 / 100, 1e-12) << "the 60 mm width fills the image, less the margin";
    const auto hit = pickRay(c, g, 50, 50);
    ASSERT_TRUE(hit.has_value());
    EXPECT_NEAR(hit->tEntry, norm(g.indexToPhysical({50, 0, 50}) - c.eye), 1e-6) << "rays start outside the whole volume";
    EXPECT_FALSE(pickRay(c, g, 0.5, 50).has_value() && pickRay(c, g, 0.5, 50)->ray.origin.x > 21)
        << "the left image edge sits at the body's left side";

    const ViewBox slab{{0, 0, 45}, {100, 100, 55}};  // 100 x 100 x 10 mm: a few axial slices
    const CameraSpec face = defaultDirection(g, slab, s);
    EXPECT_EQ(face.elevationDeg, -90);
    const Camera below = makeCamera(g, face, slab);
    EXPECT_NEAR(below.forward.z, 1, 1e-12) << "looking up from the feet";
    EXPECT_NEAR(below.up.y, -1, 1e-12) << "anterior up, as axial slices are shown";
    EXPECT_NEAR(below.right.x, 1, 1e-12) << "the patient's left on the viewer's right";
    EXPECT_EQ(defaultDirection(g, body, s).elevationDeg, 0) << "a body of ordinary shape: the anterior view";
    EXPECT_NE(errorOf([&] { makeCamera(g, s, ViewBox{{5, 0, 0}, {4, 1, 1}}); }).find("(frame)"), std::string::npos);
}

TEST(Camera, RejectsEveryInsaneArgument) {
    const Geometry g = makeGeometry({10, 10, 10}, {1, 1, 1});
    auto reject = [&](CameraSpec s, const std::string& field) {
        const std::string e = errorOf([&] { makeCamera(g, s); });
        EXPECT_NE(e.find("(" + field + ")"), std::string::npos) << "expected an error naming " << field << ", got: " << e;
    };
    const double nan = std::nan(""), inf = INFINITY;
    CameraSpec s;
    for (int w : {15, 4097, 0, -5}) {
        s = {};
        s.width = w;
        reject(s, "width");
        s = {};
        s.height = w;
        reject(s, "height");
    }
    for (double e : {-90.5, 91.0, nan, inf}) {
        s = {};
        s.elevationDeg = e;
        reject(s, "elevation");
    }
    for (double a : {nan, inf, -inf}) {
        s = {};
        s.azimuthDeg = a;
        reject(s, "azimuth");
        s = {};
        s.rollDeg = a;
        reject(s, "roll");
    }
    for (double z : {0.0, -1.0, nan, inf}) {
        s = {};
        s.zoom = z;
        reject(s, "zoom");
    }
    for (double f : {0.5, 171.0, nan}) {
        s = {};
        s.fieldOfViewDeg = f;
        reject(s, "fieldOfView");
    }
    EXPECT_NE(errorOf([&] { makeCamera(makeGeometry({10, 1, 10}, {1, 1, 1}), {}); }).find("(volume)"), std::string::npos);
    EXPECT_NE(errorOf([&] { makeCamera(makeGeometry({10, 10, 10}, {1, 0, 1}), {}); }).find("(volume)"), std::string::npos);
    s = {};
    s.width = 16;
    s.height = 4096;
    s.elevationDeg = -90;
    EXPECT_EQ(errorOf([&] { makeCamera(g, s); }), "") << "the limits themselves are accepted";
}

TEST(CameraPicking, CentrePixelOfAnteriorViewRunsAlongAnteriorPosteriorAxis) {
    const Geometry g = makeGeometry({30, 40, 20}, {0.8, 0.7, 2.5}, {-50, 10, -20});
    CameraSpec s;
    s.width = s.height = 65;  // odd, so the centre pixel's centre is the image centre
    const Camera c = makeCamera(g, s);
    const auto ray = pickRay(c, g, 32.5, 32.5);
    ASSERT_TRUE(ray);
    expectNear(ray->ray.direction, {0, 1, 0});
    const Vec3 centre = g.indexToPhysical({14.5, 19.5, 9.5});
    expectNear(ray->entry(), {centre.x, 10, centre.z}, 1e-9);                // anterior face
    expectNear(ray->exit(), {centre.x, 10 + 39 * 0.7, centre.z}, 1e-9);      // posterior face
}

TEST(CameraPicking, OffCentrePixelsMissesAndPointsOutsideTheImage) {
    const Geometry g = makeGeometry({30, 30, 30}, {1, 1, 1});
    CameraSpec s;
    s.width = s.height = 100;
    const Camera c = makeCamera(g, s);
    EXPECT_FALSE(pickRay(c, g, 0.5, 0.5)) << "at zoom 1 the image corner lies outside the volume box";
    const auto right = pickRay(c, g, 75, 50);
    ASSERT_TRUE(right);
    EXPECT_GT(right->entry().x, 14.5) << "the image's right half is the patient's left (+x)";
    const auto top = pickRay(c, g, 50, 25);
    ASSERT_TRUE(top);
    EXPECT_GT(top->entry().z, 14.5) << "the image's upper half is superior (+z)";
    EXPECT_NE(errorOf([&] { pickRay(c, g, -1, 50); }).find("(x)"), std::string::npos);
    EXPECT_NE(errorOf([&] { pickRay(c, g, 101, 50); }).find("(x)"), std::string::npos);
    EXPECT_NE(errorOf([&] { pickRay(c, g, 50, std::nan("")); }).find("(y)"), std::string::npos);
}

TEST(CameraPicking, HonoursDirectionCosinesAndPerspective) {
    // The same physical box stored with the x and y index axes reversed (RAS-ordered voxels).
    const Geometry plain = makeGeometry({20, 30, 10}, {1, 1, 1});
    Geometry flipped = plain;
    flipped.origin = {19, 29, 0};
    flipped.direction = {-1, 0, 0, 0, -1, 0, 0, 0, 1};
    CameraSpec s;
    s.width = s.height = 64;
    s.azimuthDeg = 30;
    s.elevationDeg = 20;
    for (Projection p : {Projection::orthographic, Projection::perspective}) {
        s.projection = p;
        const Camera a = makeCamera(plain, s), b = makeCamera(flipped, s);
        const auto ra = pickRay(a, plain, 40.2, 30.7), rb = pickRay(b, flipped, 40.2, 30.7);
        ASSERT_TRUE(ra && rb);
        expectNear(ra->entry(), rb->entry(), 1e-9);
        expectNear(ra->exit(), rb->exit(), 1e-9);
    }
    const Camera persp = makeCamera(plain, s);
    const auto corner = pickRay(persp, plain, 27, 28), centre = pickRay(persp, plain, 32, 32);
    ASSERT_TRUE(corner && centre);
    expectNear(corner->ray.origin, persp.eye);  // perspective rays start at the eye
    EXPECT_LT(dot(corner->ray.direction, persp.forward), 1 - 1e-6) << "and diverge from the view axis";
}

TEST(RenderBricks, RangesCoverEverySampleAndOccupancyFollowsTheLut) {
    const CtVolume ct = blobVolume(3);
    const BrickMap bricks = buildBrickMap(ct, 2);
    EXPECT_EQ(bricks.count, (std::array<int, 3>{5, 5, 4}));
    const VoxelSampler s(ct);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0, 1);
    for (int n = 0; n < 20000; ++n) {
        const Float4 p{u(rng) * 39, u(rng) * 35, u(rng) * 29, 0};
        const float v = s.at(p);
        Float4 f;
        const Int4 c = s.cell(p, f) >> BrickMap::kBrickShift;
        const std::size_t b = (std::size_t(c[2]) * 5 + c[1]) * 5 + c[0];
        ASSERT_GE(v, bricks.lo[b] - 1e-3f);
        ASSERT_LE(v, bricks.hi[b] + 1e-3f);
    }
    const TransferLut none = boxLut(2000, 2100, 0.5f, {1, 1, 1});
    std::vector<std::uint8_t> active(none.rgba.size());
    for (std::size_t b = 0; b < active.size(); ++b) active[b] = none.rgba[b][3] > 0;
    const auto occ = brickOccupancy(bricks, none, active);
    EXPECT_EQ(std::count(occ.begin(), occ.end(), 1), 0) << "no voxel reaches 2000 HU";
    std::fill(active.begin(), active.end(), 1);
    const auto all = brickOccupancy(bricks, none, active);
    EXPECT_EQ(std::count(all.begin(), all.end(), 1), long(all.size()));
}

TEST(RenderBricks, DistanceIsTheChebyshevDistanceToTheNearestOccupiedBrick) {
    BrickMap bricks;
    bricks.count = {9, 7, 5};
    std::vector<std::uint8_t> occupied(9 * 7 * 5, 0);
    std::mt19937 rng(8);
    for (int n = 0; n < 6; ++n) occupied[rng() % occupied.size()] = 1;
    const auto d = brickDistance(bricks, occupied);
    for (int z = 0; z < 5; ++z)
        for (int y = 0; y < 7; ++y)
            for (int x = 0; x < 9; ++x) {
                int best = 255;
                for (int q = 0; q < int(occupied.size()); ++q)
                    if (occupied[q])
                        best = std::min(best, std::max({std::abs(q % 9 - x), std::abs(q / 9 % 7 - y), std::abs(q / 63 - z)}));
                ASSERT_EQ(d[(z * 7 + y) * 9 + x], best) << x << "," << y << "," << z;
            }
    EXPECT_EQ(brickDistance(bricks, std::vector<std::uint8_t>(occupied.size(), 0))[17], 255) << "nothing occupied";
}

TEST(RenderDvr, CubeRegressionByImageStatistics) {
    // A 24 mm cube of 100 HU in air; anterior orthographic view at 1 mm per pixel.
    const Geometry g = makeGeometry({48, 48, 48}, {1, 1, 1});
    const CtVolume ct = boxVolume(g, {12, 12, 12}, {36, 36, 36}, 100);
    const TransferLut lut = boxLut(50, 150, 0.5f, {0.8f, 0.4f, 0.2f});
    CameraSpec s;
    s.width = s.height = 64;
    s.zoom = 1.03 * 47 / 64;  // 1 mm per pixel
    const Camera cam = makeCamera(g, s);
    ASSERT_NEAR(cam.pixelSize, 1, 1e-12);
    RenderOptions o;
    o.shading = false;
    o.background = {10, 20, 30};
    const RgbImage im = renderDvr(ct, lut, cam, o);
    // Pixel x's centre is at physical x = 23.5 + (x + 0.5 - 32); the cube spans voxels 12..35,
    // its 50..150 HU shell lies within half a voxel of that, at x in [11.5, 35.5].
    double sum[3] = {0, 0, 0};
    int inside = 0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            const double px = 23.5 + (x + 0.5 - 32), pz = 23.5 - (y + 0.5 - 32);
            const bool core = px > 13 && px < 34 && pz > 13 && pz < 34;
            const bool outside = px < 10.5 || px > 36.5 || pz < 10.5 || pz > 36.5;
            if (outside) {
                EXPECT_TRUE(isColour(im, x, y, o.background)) << "background at " << x << "," << y;
            }
            if (!core) continue;
            ++inside;
            for (int c = 0; c < 3; ++c) sum[c] += im.pixel(x, y)[c];
        }
    ASSERT_GT(inside, 300);
    // 24 mm of opacity 0.5 per mm leaves no background: the colour is the TF's own, less the
    // <= 1% that early termination at A >= 0.99 leaves out (<= 2.55, plus rounding).
    EXPECT_NEAR(sum[0] / inside, 0.8 * 255, 3.0);
    EXPECT_NEAR(sum[1] / inside, 0.4 * 255, 3.0);
    EXPECT_NEAR(sum[2] / inside, 0.2 * 255, 3.0);
    // The silhouette: rows through the cube cover pixels 20..43 (x = 11.5..35.5 mm).
    const auto [lo, hi] = rowExtent(im, 32, o.background);
    EXPECT_NEAR(lo, 20, 1);
    EXPECT_NEAR(hi, 43, 1);
}

TEST(RenderDvr, AnteriorViewShowsPatientLeftOnTheRightAndSuperiorUp) {
    const Geometry g = makeGeometry({40, 40, 40}, {1, 1, 1});
    const CtVolume ct = boxVolume(g, {28, 5, 28}, {36, 35, 36}, 500);  // left, superior
    const TransferLut lut = boxLut(300, 700, 0.3f, {1, 1, 1});
    CameraSpec s;
    s.width = s.height = 64;
    RenderOptions o;
    o.shading = false;
    auto centroidX = [&](const RgbImage& im) {
        double sx = 0, sy = 0, n = 0;
        for (int y = 0; y < im.height; ++y)
            for (int x = 0; x < im.width; ++x)
                if (im.pixel(x, y)[0] > 0) sx += x, sy += y, n += 1;
        return std::pair{sx / n, sy / n};
    };
    const auto [ax, ay] = centroidX(renderDvr(ct, lut, makeCamera(g, s), o));
    EXPECT_GT(ax, 32) << "patient left shows on the viewer's right";
    EXPECT_LT(ay, 32) << "superior is up";
    s.azimuthDeg = 180;
    const auto [px, py] = centroidX(renderDvr(ct, lut, makeCamera(g, s), o));
    EXPECT_LT(px, 32) << "from behind, the patient's left is on the viewer's left";
    EXPECT_LT(py, 32);
}

TEST(RenderDvr, EmptySpaceSkippingIsExact) {
    // A skipped brick holds only zero-opacity values and sample positions come from the sample
    // number alone, so skipping cannot change a single sample: the images are identical.
    const CtVolume ct = blobVolume(11);
    CameraSpec s;
    s.width = s.height = 96;
    for (const TransferLut& lut : {boxLut(300, 1200, 0.2f, {0.9f, 0.8f, 0.7f}), twoBandLut(300, 1200, 8)})
    for (Projection p : {Projection::orthographic, Projection::perspective})
        for (bool shade : {false, true})
            for (bool alongAxis : {false, true}) {  // an orthographic front view's rays run along y
                s.projection = p;
                s.azimuthDeg = alongAxis ? 0 : 37;
                s.elevationDeg = alongAxis ? 0 : -25;
                RenderOptions on, off;
                on.shading = off.shading = shade;
                off.emptySpaceSkipping = false;
                const Camera cam = makeCamera(ct.geom, s);
                const RgbImage a = renderDvr(ct, lut, cam, on), b = renderDvr(ct, lut, cam, off);
                EXPECT_EQ(maxChannelDifference(a, b), 0);
                EXPECT_GT(std::count_if(a.rgb.begin(), a.rgb.end(), [](auto v) { return v > 0; }), 500);
            }
}

TEST(RenderDvr, CachedSkipMapsFollowTheLut) {
    // A cache keeps the last LUT's skip maps for the next frame: changing the LUT (its clear
    // bins, or only its range) must rebuild them, and every frame equals an uncached one.
    const CtVolume ct = blobVolume(11);
    CameraSpec s;
    s.width = s.height = 96;
    const Camera cam = makeCamera(ct.geom, s);
    const RenderCache cache = buildRenderCache(ct, 2);
    TransferLut shifted = boxLut(300, 1200, 0.2f, {0.9f, 0.8f, 0.7f});
    shifted.huMin -= 600;
    shifted.huMax -= 600;
    RenderOptions o;
    o.shading = false;
    for (const TransferLut& lut : {boxLut(300, 1200, 0.2f, {0.9f, 0.8f, 0.7f}), twoBandLut(300, 1200, 8),
                                   boxLut(300, 1200, 0.2f, {0.9f, 0.8f, 0.7f}), shifted, shifted}) {
        const RgbImage fresh = renderDvr(ct, lut, cam, o);
        ASSERT_GT(std::count_if(fresh.rgb.begin(), fresh.rgb.end(), [](auto v) { return v > 0; }), 500);
        EXPECT_EQ(renderDvr(ct, cache, lut, cam, o).rgb, fresh.rgb);
    }
}

TEST(RenderDvr, EarlyTerminationChangesAtMostItsThreshold) {
    // Stopping at A >= 0.99 drops at most 1 - 0.99 of the pixel's colour (unshaded colours are
    // <= 1), i.e. 2.55 of 255, so after rounding no channel moves by more than 3.
    const CtVolume ct = blobVolume(17);
    const TransferLut lut = tissueLut();
    CameraSpec s;
    s.width = s.height = 96;
    s.azimuthDeg = -50;
    s.elevationDeg = 10;
    const Camera cam = makeCamera(ct.geom, s);
    RenderOptions early, full;
    early.shading = full.shading = false;
    early.background = full.background = {255, 255, 255};
    full.earlyTermination = 1;
    const RgbImage a = renderDvr(ct, lut, cam, early), b = renderDvr(ct, lut, cam, full);
    EXPECT_LE(maxChannelDifference(a, b), 3);
    early.earlyTermination = 0.999;
    EXPECT_LE(maxChannelDifference(renderDvr(ct, lut, cam, early), b), 1);
}

TEST(RenderDvr, ThreadCountDoesNotChangeTheImage) {
    const CtVolume ct = blobVolume(23);
    // 83 pixels: tiles and groups of rays cut by the image edge too.
    const Camera cam = makeCamera(ct.geom, {Projection::perspective, 10, 20, 0, 1.3, 40, 83, 48});
    RenderOptions one, three;
    one.threads = 1;
    three.threads = 3;
    EXPECT_EQ(renderDvr(ct, tissueLut(), cam, one).rgb, renderDvr(ct, tissueLut(), cam, three).rgb);
}

TEST(RenderDvr, DirectionCosinesAreHonoured) {
    // The same physical object stored with reversed x and y index axes renders the same.
    const Geometry plain = makeGeometry({30, 30, 30}, {1, 1, 1});
    const CtVolume a = boxVolume(plain, {18, 6, 15}, {27, 24, 26}, 400);
    Geometry fg = plain;
    fg.origin = {29, 29, 0};
    fg.direction = {-1, 0, 0, 0, -1, 0, 0, 0, 1};
    CtVolume b(fg);
    for (int k = 0; k < 30; ++k)
        for (int j = 0; j < 30; ++j)
            for (int i = 0; i < 30; ++i) b.at(i, j, k) = a.at(29 - i, 29 - j, k);
    const TransferLut lut = boxLut(200, 600, 0.2f, {1, 0.6f, 0.3f});
    CameraSpec s;
    s.width = s.height = 64;
    s.azimuthDeg = 25;
    s.elevationDeg = 15;
    const RgbImage ia = renderDvr(a, lut, makeCamera(plain, s), {}), ib = renderDvr(b, lut, makeCamera(fg, s), {});
    EXPECT_LE(maxChannelDifference(ia, ib), 1) << "only float rounding of sample positions differs";
    EXPECT_GT(std::count_if(ia.rgb.begin(), ia.rgb.end(), [](auto v) { return v > 0; }), 300);
}

TEST(RenderDvr, PerspectiveEnlargesNearObjectsOrthographicDoesNot) {
    // Two equal 8 mm cubes side by side, one near the anterior face, one at the back.
    const Geometry g = makeGeometry({48, 48, 48}, {1, 1, 1});
    CtVolume ct = boxVolume(g, {6, 2, 20}, {14, 10, 28}, 500);  // near the eye (anterior, -y)
    for (int k = 20; k < 28; ++k)
        for (int j = 38; j < 46; ++j)
            for (int i = 34; i < 42; ++i) ct.at(i, j, k) = 500;  // far
    const TransferLut lut = boxLut(300, 700, 0.5f, {1, 1, 1});
    CameraSpec s;
    s.width = s.height = 128;
    RenderOptions o;
    o.shading = false;
    auto widths = [&](const RgbImage& im) {
        int nearW = 0, farW = 0;
        for (int x = 0; x < im.width; ++x) {
            if (im.pixel(x, 64)[0] == 0) continue;
            (x < 64 ? nearW : farW) += 1;
        }
        return std::pair{nearW, farW};
    };
    const auto [on, of] = widths(renderDvr(ct, lut, makeCamera(g, s), o));
    EXPECT_GT(on, 5);
    EXPECT_NEAR(on, of, 1) << "orthographic: equal objects, equal size";
    s.projection = Projection::perspective;
    s.fieldOfViewDeg = 60;
    const auto [pn, pf] = widths(renderDvr(ct, lut, makeCamera(g, s), o));
    EXPECT_GT(pn, pf + 2) << "perspective: the nearer cube looks bigger";
}

TEST(RenderDvr, ShadingLightsFacingSurfacesMoreThanGrazingOnes) {
    const Geometry g = makeGeometry({40, 40, 40}, {1, 1, 1});
    CtVolume ct(g, -1000);
    for (int k = 0; k < 40; ++k)
        for (int j = 0; j < 40; ++j)
            for (int i = 0; i < 40; ++i)
                if (norm(Vec3{i - 19.5, j - 19.5, k - 19.5}) < 14) ct.at(i, j, k) = 300;
    const TransferLut lut = boxLut(0, 700, 0.9f, {0.6f, 0.6f, 0.6f});
    CameraSpec s;
    s.width = s.height = 64;
    const Camera cam = makeCamera(g, s);
    RenderOptions shaded;
    for (bool smooth : {false, true}) {
        shaded.smoothNormals = smooth;
        const RgbImage im = renderDvr(ct, lut, cam, shaded);
        // Screen centre faces the headlight; x = 32 +- 12 px (~ +-13 mm) grazes the sphere.
        const int centre = im.pixel(32, 32)[0], rim = std::max(im.pixel(20, 32)[0], im.pixel(44, 32)[0]);
        EXPECT_GT(centre, rim + 40) << "smooth normals " << smooth;
    }
    shaded.shading = false;
    const RgbImage flat = renderDvr(ct, lut, cam, shaded);
    EXPECT_NEAR(flat.pixel(32, 32)[0], 0.6 * 255, 3) << "the TF colour, less <= 1% from early termination";
}

TEST(RenderDvr, RejectsBadInput) {
    const Geometry g = makeGeometry({16, 16, 16}, {1, 1, 1});
    const CtVolume ct(g, 0);
    const TransferLut lut = boxLut(-100, 100, 0.5f, {1, 1, 1});
    CameraSpec s;
    s.width = s.height = 16;
    const Camera cam = makeCamera(g, s);
    auto where = [&](const TransferLut& l, const Camera& c, const RenderOptions& o) {
        const std::string e = errorOf([&] { renderDvr(ct, l, c, o); });
        const auto open = e.rfind('(');
        return open == std::string::npos ? e : e.substr(open);
    };
    RenderOptions o;
    EXPECT_EQ(where(lut, cam, o), "");
    for (double step : {-1.0, std::nan(""), 0.001}) {
        o = {};
        o.stepMm = step;
        EXPECT_EQ(where(lut, cam, o), "(stepMm)");
    }
    for (double et : {0.0, 1.5, std::nan("")}) {
        o = {};
        o.earlyTermination = et;
        EXPECT_EQ(where(lut, cam, o), "(earlyTermination)");
    }
    for (double coarse : {0.0, -1.0, std::nan("")}) {
        o = {};
        o.coarseVoxelPixels = coarse;
        EXPECT_EQ(where(lut, cam, o), "(coarseVoxelPixels)");
    }
    o = {};
    TransferLut bad = lut;
    bad.rgba.resize(1);
    bad.component.resize(1);
    EXPECT_EQ(where(bad, cam, o), "(lut)");
    bad = lut;
    bad.huMax = bad.huMin;
    EXPECT_EQ(where(bad, cam, o), "(lut)");
    bad = lut;
    bad.component.resize(10);
    EXPECT_EQ(where(bad, cam, o), "(lut)");
    bad = lut;
    bad.rgba[5][3] = 1.5f;
    EXPECT_EQ(where(bad, cam, o), "(lut)");
    bad = lut;
    bad.referenceStepMm = 0;
    EXPECT_EQ(where(bad, cam, o), "(lut)");
    Camera tiny = cam;
    tiny.width = 8;
    EXPECT_EQ(where(lut, tiny, o), "(camera)");
    const RenderCache other = buildRenderCache(CtVolume(makeGeometry({8, 8, 8}, {1, 1, 1})));
    EXPECT_EQ(errorOf([&] { renderDvr(ct, other, lut, cam, o); }), "the render cache was built for another volume (cache)");
}

TEST(RenderDvr, RejectsABadMaterial) {
    const Geometry g = makeGeometry({16, 16, 16}, {1, 1, 1});
    const CtVolume ct(g, 0);
    const TransferLut lut = boxLut(-100, 100, 0.5f, {1, 1, 1});
    CameraSpec s;
    s.width = s.height = 16;
    const Camera cam = makeCamera(g, s);
    auto error = [&](const Material& m) {
        RenderOptions o;
        o.material = m;
        return errorOf([&] { renderDvr(ct, lut, cam, o); });
    };
    const double nan = std::nan(""), inf = INFINITY;
    for (double bad : {-0.1, nan, inf}) {
        Material m;
        m.ambient = bad;
        EXPECT_EQ(error(m), "must be a finite number >= 0 (material.ambient)");
        m = {};
        m.diffuse = bad;
        EXPECT_EQ(error(m), "must be a finite number >= 0 (material.diffuse)");
        m = {};
        m.specular = bad;
        EXPECT_EQ(error(m), "must be a finite number >= 0 (material.specular)");
    }
    for (double bad : {0.99, 0.0, nan, inf}) {
        Material m;
        m.specularPower = bad;
        EXPECT_EQ(error(m), "must be a finite number >= 1 (material.specularPower)");
    }
    EXPECT_EQ(error({0, 0, 0, 1}), "") << "the limits themselves are accepted";
    EXPECT_EQ(error({2, 3, 4, 500}), "");
}

namespace {

// A 300 HU sphere of radius 12 mm in air on a 40^3 grid of 1 mm, with a smooth 4 mm edge, a
// grey TF over it and a 64 x 64 anterior view.
struct LitSphere {
    CtVolume ct;
    TransferLut lut;
    Camera cam;
};
LitSphere litSphere() {
    CtVolume ct(makeGeometry({40, 40, 40}, {1, 1, 1}), -1000);
    for (int k = 0; k < 40; ++k)
        for (int j = 0; j < 40; ++j)
            for (int i = 0; i < 40; ++i) {
                const double r = norm(Vec3{i - 19.5, j - 19.5, k - 19.5});
                ct.at(i, j, k) = float(300 - 1300 * std::clamp((r - 12) / 4, 0.0, 1.0));
            }
    CameraSpec s;
    s.width = s.height = 64;
    const Camera cam = makeCamera(ct.geom, s);
    return {std::move(ct), boxLut(0, 700, 0.9f, {0.4f, 0.4f, 0.4f}), cam};
}

}  // namespace

TEST(RenderDvr, MaterialTermsWeightTheShading) {
    // The lit sphere of the test above, seen from the front: at the centre the normal faces the
    // headlight (|cos| ~ 1), towards the rim (17 pixels out: 10.7 mm at 0.63 mm per pixel) it grazes it.
    const auto [ct, lut, cam] = litSphere();
    RenderOptions o;
    o.shading = false;
    const RgbImage flat = renderDvr(ct, lut, cam, o);
    o.shading = true;
    o.material = {1, 0, 0, 20};
    EXPECT_LE(maxChannelDifference(renderDvr(ct, lut, cam, o), flat), 1) << "ambient 1 alone is the unshaded image";
    o.material = {0, 1, 0, 20};
    const RgbImage diffuse = renderDvr(ct, lut, cam, o);
    EXPECT_NEAR(diffuse.pixel(32, 32)[0], flat.pixel(32, 32)[0], 4) << "facing the light: |cos| ~ 1";
    ASSERT_GT(flat.pixel(32 + 17, 32)[0], 90);
    EXPECT_LT(diffuse.pixel(32 + 17, 32)[0], 0.75 * flat.pixel(32 + 17, 32)[0]) << "grazing";
    o.material = {0, 0, 1, 1};
    const RgbImage broad = renderDvr(ct, lut, cam, o);
    o.material = {0, 0, 1, 100};
    const RgbImage narrow = renderDvr(ct, lut, cam, o);
    // Specular light is white and scales with opacity: near 255 * 1 at the centre either way.
    EXPECT_GT(broad.pixel(32, 32)[2], 200);
    EXPECT_GT(narrow.pixel(32, 32)[2], 100);
    EXPECT_GT(broad.pixel(32 + 9, 32)[2], narrow.pixel(32 + 9, 32)[2] + 60) << "a higher power narrows the highlight";
}

TEST(RenderNormals, CodesKeepTheDirectionWithin0_6DegreesAndIgnoreTheSign) {
    std::mt19937 rng(12);
    std::normal_distribution<double> g;
    double worst = 0;
    for (int n = 0; n < 50000; ++n) {
        Vec3 v{g(rng), g(rng), g(rng)};
        v = v * (1 / norm(v));
        const std::uint16_t c = encodeNormal(v);
        ASSERT_LT(c, kNormalCodes);
        ASSERT_EQ(encodeNormal(v * -3.5), c) << "the sign and the length do not matter";
        const Vec3 d = decodeNormal(c);
        ASSERT_NEAR(norm(d), 1, 1e-12);
        ASSERT_GE(d.z, 0);
        worst = std::max(worst, std::acos(std::min(1.0, std::abs(dot(d, v)))) * 180 / std::numbers::pi);
    }
    EXPECT_LT(worst, 0.6);
    EXPECT_GT(worst, 0.05) << "quantised, not exact";
    for (Vec3 axis : {Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}})
        EXPECT_NEAR(dot(decodeNormal(encodeNormal(axis)), axis), 1, 1e-12) << "the axes are exact";
    EXPECT_EQ(encodeNormal({0, 0, 0}), kFlatNormal);
    EXPECT_EQ(encodeNormal({5e-4, 0, 0}), kFlatNormal);
    EXPECT_EQ(encodeNormal({std::nan(""), 1, 0}), kFlatNormal);
    const Vec3 flat = decodeNormal(kFlatNormal);
    EXPECT_EQ(norm(flat), 0);
}

TEST(RenderNormals, MapHoldsEachVoxelsGradientDirection) {
    // A curved field on an anisotropic grid: central differences inside, one-sided on the
    // faces, each over the physical spacing.
    const Geometry g = makeGeometry({12, 10, 7}, {0.8, 1.1, 2.5});
    CtVolume ct(g, 0);
    for (int k = 0; k < 7; ++k)
        for (int j = 0; j < 10; ++j)
            for (int i = 0; i < 12; ++i) ct.at(i, j, k) = float(3 * i * i - 7 * j * k + 40 * k);
    const NormalMap m = buildNormalMap(ct, 2);
    EXPECT_EQ(m.dims, g.dims);
    auto diff = [&](int a, int i, int j, int k) {
        std::array<int, 3> lo{i, j, k}, hi{i, j, k};
        lo[a] = std::max(lo[a] - 1, 0);
        hi[a] = std::min(hi[a] + 1, g.dims[a] - 1);
        const double spacing[3] = {g.spacing.x, g.spacing.y, g.spacing.z};
        return (ct.at(hi[0], hi[1], hi[2]) - ct.at(lo[0], lo[1], lo[2])) / ((hi[a] - lo[a]) * spacing[a]);
    };
    int checked = 0;
    for (int k = 0; k < 7; ++k)
        for (int j = 0; j < 10; ++j)
            for (int i = 0; i < 12; ++i) {
                const Vec3 grad{diff(0, i, j, k), diff(1, i, j, k), diff(2, i, j, k)};
                const std::uint16_t c = m.code[std::size_t((k * 10 + j) * 12 + i)];
                const int level = m.level[std::size_t((k * 10 + j) * 12 + i)];
                if (norm(grad) < 1e-3) {
                    EXPECT_EQ(c, kFlatNormal);
                    EXPECT_EQ(level, 0);
                    continue;
                }
                EXPECT_LE(std::abs(level - int(gradientLevel(norm(grad)))), 1) << i << "," << j << "," << k;
                const double cosine = std::abs(dot(decodeNormal(c), grad)) / norm(grad);
                ASSERT_GT(cosine, std::cos(0.6 * std::numbers::pi / 180)) << i << "," << j << "," << k;
                ++checked;
            }
    EXPECT_GT(checked, 800);
    const NormalMap constant = buildNormalMap(CtVolume(g, 40), 1);
    EXPECT_EQ(std::count(constant.code.get(), constant.code.get() + 12 * 10 * 7, kFlatNormal), 12 * 10 * 7);
    EXPECT_EQ(std::count(constant.level.get(), constant.level.get() + 12 * 10 * 7, 0), 12 * 10 * 7);
    EXPECT_THROW(buildNormalMap(CtVolume(makeGeometry({1, 4, 4}, {1, 1, 1}))), Error);
}

TEST(RenderDvr, NearestVoxelNormalsShadeLikeSmoothOnes) {
    // The smooth-edged sphere of MaterialTermsWeightTheShading: the precomputed normals of the
    // nearest voxels against the gradient interpolated at every sample.
    const auto [ct, lut, cam] = litSphere();
    RenderOptions nearest, smooth;
    smooth.smoothNormals = true;
    const RgbImage a = renderDvr(ct, lut, cam, nearest), b = renderDvr(ct, lut, cam, smooth);
    EXPECT_LT(meanChannelDifference(a, b), 2.0);
    EXPECT_LE(maxChannelDifference(a, b), 40);
    EXPECT_GT(maxChannelDifference(a, b), 0) << "they are different normals";
    const RenderCache cache = buildRenderCache(ct, 2);
    EXPECT_EQ(renderDvr(ct, cache, lut, cam, nearest).rgb, a.rgb) << "the cached maps are the ones a frame builds";
}

TEST(RenderDvr, NormalMapShadingBlendsAcrossVoxelsCoarseOnScreen) {
    // The lit sphere's smooth edge stored in 3 mm voxels along some axes, each spanning about
    // 6 pixels: the nearest voxel's normal shades it in bands a voxel wide; blending the
    // shading of the voxels either side follows the gradient interpolated at each sample far
    // more closely. Slices alone (the renderer's fast path), then columns (x, seen across the
    // front view), then both.
    for (const Vec3 spacing : {Vec3{0.5, 0.5, 3}, Vec3{3, 0.5, 0.5}, Vec3{3, 0.5, 3}}) {
        SCOPED_TRACE(::testing::Message() << "spacing " << spacing.x << " x " << spacing.y << " x " << spacing.z);
        const std::array<int, 3> dims{int(40 / spacing.x), int(40 / spacing.y), int(40 / spacing.z)};
        CtVolume ct(makeGeometry(dims, spacing), -1000);
        for (int k = 0; k < dims[2]; ++k)
            for (int j = 0; j < dims[1]; ++j)
                for (int i = 0; i < dims[0]; ++i) {
                    const Vec3 p{spacing.x * (i - 0.5 * (dims[0] - 1)), spacing.y * (j - 0.5 * (dims[1] - 1)),
                                 spacing.z * (k - 0.5 * (dims[2] - 1))};
                    ct.at(i, j, k) = float(300 - 1300 * std::clamp((norm(p) - 12) / 4, 0.0, 1.0));
                }
        CameraSpec s;
        s.width = s.height = 64;
        const Camera cam = makeCamera(ct.geom, s);
        ASSERT_GT(3 / cam.pixelSize, 4);
        ASSERT_LT(0.5 / cam.pixelSize, 1.5) << "only the 3 mm axes are coarse on screen";
        const TransferLut lut = boxLut(0, 700, 0.9f, {0.4f, 0.4f, 0.4f});
        RenderOptions blended, nearest, smooth;
        nearest.coarseVoxelPixels = INFINITY;
        smooth.smoothNormals = true;
        const RgbImage a = renderDvr(ct, lut, cam, blended), b = renderDvr(ct, lut, cam, nearest),
                       reference = renderDvr(ct, lut, cam, smooth);
        auto steps = [&](const RgbImage& x) {  // RMS of pixel-to-pixel changes, across and down
            double sum = 0;
            for (int j = 1; j < x.height; ++j)
                for (int i = 1; i < x.width; ++i) {
                    const double down = double(x.pixel(i, j)[0]) - x.pixel(i, j - 1)[0];
                    const double across = double(x.pixel(i, j)[0]) - x.pixel(i - 1, j)[0];
                    sum += down * down + across * across;
                }
            return std::sqrt(sum / (2.0 * (x.width - 1) * (x.height - 1)));
        };
        std::printf("mean difference from smooth normals (0..255): nearest %.2f, blended %.2f\n",
                    meanChannelDifference(b, reference), meanChannelDifference(a, reference));
        std::printf("RMS of pixel steps: nearest %.2f, blended %.2f, smooth %.2f\n", steps(b), steps(a), steps(reference));
        EXPECT_LT(meanChannelDifference(a, reference), 0.6 * meanChannelDifference(b, reference));
        EXPECT_LT(std::abs(steps(a) - steps(reference)), 0.5 * std::abs(steps(b) - steps(reference))) << "no terraces";
        RenderOptions unskipped = blended, oneThread = blended;
        unskipped.emptySpaceSkipping = false;
        oneThread.threads = 1;
        EXPECT_EQ(renderDvr(ct, lut, cam, unskipped).rgb, a.rgb) << "a sample blends alone as in a group of four";
        EXPECT_EQ(renderDvr(ct, lut, cam, oneThread).rgb, a.rgb);
        // Seen small, no voxel spans 1.5 pixels, and the default is the nearest voxel's shading.
        s.width = s.height = 16;
        const Camera small = makeCamera(ct.geom, s);
        ASSERT_LT(3 / small.pixelSize, 1.5);
        EXPECT_EQ(renderDvr(ct, lut, small, blended).rgb, renderDvr(ct, lut, small, nearest).rgb);
    }
}

TEST(RenderSampler, GradientIsCentralDifferencesOfTheInterpolant) {
    // The fast path (voxel differences blended) against its definition, (at(p + e) - at(p - e)) / 2,
    // everywhere: the outermost cells take the definition itself.
    const CtVolume ct = blobVolume(29);
    const VoxelSampler s(ct);
    std::mt19937 rng(31);
    std::uniform_real_distribution<float> u(0, 1);
    int inner = 0;
    for (int n = 0; n < 5000; ++n) {
        const Float4 p{u(rng) * 39, u(rng) * 35, u(rng) * 29, 0};
        const Float4 grad = s.gradient(p);
        EXPECT_EQ(grad[3], 0);
        for (int a = 0; a < 3; ++a) {
            Float4 e{0, 0, 0, 0};
            e[a] = 1;
            const double want = 0.5 * (double(s.at(p + e)) - double(s.at(p - e)));
            ASSERT_NEAR(grad[a], want, 1e-3 * (1 + std::abs(want))) << "axis " << a;
        }
        inner += p[0] >= 1 && p[0] < 38 && p[1] >= 1 && p[1] < 34 && p[2] >= 1 && p[2] < 28;
    }
    EXPECT_GT(inner, 4000) << "most points take the fast path";
    // A linear field's central differences are its slopes, wherever both neighbours exist.
    CtVolume ramp(makeGeometry({9, 7, 5}, {1, 1, 1}));
    for (int k = 0; k < 5; ++k)
        for (int j = 0; j < 7; ++j)
            for (int i = 0; i < 9; ++i) ramp.at(i, j, k) = float(3 * i - 5 * j + 11 * k);
    const VoxelSampler r(ramp);
    for (const Float4 p : {Float4{1, 1, 1, 0}, Float4{7, 5, 3, 0}, Float4{3.5f, 2.25f, 1.75f, 0}}) {
        const Float4 grad = r.gradient(p);
        EXPECT_FLOAT_EQ(grad[0], 3);
        EXPECT_FLOAT_EQ(grad[1], -5);
        EXPECT_FLOAT_EQ(grad[2], 11);
    }
}

TEST(RenderSampler, FourSamplesAtOnceAreTheSamplesOneByOne) {
    // The ray march takes one sample alone or four together depending on where skipping left
    // it, so both must give the same bits, cells and voxel indices, also on the clamped edges.
    const CtVolume ct = blobVolume(29);
    const VoxelSampler s(ct);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-0.3f, 1.3f), du(-0.7f, 0.7f);
    for (int n = 0; n < 2000; ++n) {
        const Float4 o{u(rng) * 39, u(rng) * 35, u(rng) * 29, 0}, d{du(rng), du(rng), du(rng), 0};
        const float k0 = float(n % 50);
        const Float4 k = k0 + Float4{0, 1, 2, 3};
        FourCells at;
        const Float4 v = s.four(o, d, k, at);
        for (int i = 0; i < 4; ++i) {
            Float4 f;
            const Int4 c = s.cell(o + k[i] * d, f);
            ASSERT_EQ(v[i], s.atCell(c, f)) << "sample " << n << "." << i;
            const Int4 same = at.cell(i) == c;
            const Int4 sameFraction = at.fraction(i) == f;
            ASSERT_TRUE(same[0] && same[1] && same[2] && same[3]);
            ASSERT_TRUE(sameFraction[0] && sameFraction[1] && sameFraction[2]);
            ASSERT_EQ(at.offset[i], s.offset(c));
        }
    }
}

TEST(RenderSampler, RaysAlongAnAxisTakeFourSamplesAsAnyRay) {
    // Views along an index axis take the shorter way to four samples' cells; they must be the
    // same samples, cells and voxel indices as four() gives, on every axis and the clamped edges.
    const CtVolume ct = blobVolume(31);
    const VoxelSampler s(ct);
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-0.3f, 1.3f), du(-0.7f, 0.7f);
    for (int n = 0; n < 3000; ++n) {
        const int axis = n % 3;
        const Float4 o{u(rng) * 39, u(rng) * 35, u(rng) * 29, 0};
        Float4 d{0, 0, 0, 0};
        d[axis] = n % 7 == 0 ? -0.5f : du(rng);
        if (d[axis] == 0) continue;
        const VoxelSampler::AxisRay r = s.axisRay(o, d);
        ASSERT_EQ(r.axis, axis);
        const Float4 k = float(n % 60) + Float4{0, 1, 2, 3};
        FourCells want, got;
        const Float4 a = s.four(o, d, k, want), b = s.fourAlong(r, k, got);
        for (int i = 0; i < 4; ++i) {
            ASSERT_EQ(a[i], b[i]) << "sample " << n << "." << i;
            const Int4 same = want.cell(i) == got.cell(i);
            const Int4 sameFraction = want.fraction(i) == got.fraction(i);
            ASSERT_TRUE(same[0] && same[1] && same[2]);
            ASSERT_TRUE(sameFraction[0] && sameFraction[1] && sameFraction[2]);
            ASSERT_EQ(want.offset[i], got.offset[i]);
        }
    }
    // Rays that move along two axes, or none, take four().
    EXPECT_EQ(s.axisRay(Float4{3, 4, 5, 0}, Float4{0.5f, 0, 0.25f, 0}).axis, -1);
    EXPECT_EQ(s.axisRay(Float4{3, 4, 5, 0}, Float4{0, 0, 0, 0}).axis, -1);
}

TEST(RenderSampler, RefusesVolumesTooLargeToAddress) {
    EXPECT_NO_THROW(checkAddressable({65535, 65536, 1}));
    EXPECT_NO_THROW(checkAddressable({2048, 2048, 1023}));
    try {
        checkAddressable({2048, 2048, 1024});
        FAIL() << "2^32 voxels were accepted";
    } catch (const Error& e) {
        EXPECT_EQ(e.reason(), "a volume of 2^32 voxels or more cannot be ray cast (2048 x 2048 x 1024)");
        EXPECT_EQ(e.where(), "volume");
    }
}

TEST(RenderJitter, OffsetsAreFixedPerPixelAndSpreadOverAStep) {
    double sum = 0;
    int low = 0;
    for (int j = 0; j < 64; ++j)
        for (int i = 0; i < 64; ++i) {
            const double o = pixelJitter(i, j);
            ASSERT_GE(o, 0);
            ASSERT_LT(o, 1);
            ASSERT_EQ(o, pixelJitter(i, j));
            sum += o;
            low += o < 0.25;
        }
    EXPECT_NEAR(sum / 4096, 0.5, 0.02);
    EXPECT_NEAR(low / 4096.0, 0.25, 0.03);
    // Neighbours' offsets are uncorrelated, along rows and along columns.
    for (const auto& [di, dj] : {std::pair{1, 0}, std::pair{0, 1}}) {
        double sxy = 0, sxx = 0;
        for (int j = 0; j < 63; ++j)
            for (int i = 0; i < 63; ++i) {
                const double a = pixelJitter(i, j) - 0.5, b = pixelJitter(i + di, j + dj) - 0.5;
                sxy += a * b;
                sxx += a * a;
            }
        EXPECT_LT(std::abs(sxy / sxx), 0.06) << di << "," << dj;
    }
}

TEST(RenderJitter, SegmentsStartLaterByTheOffsetOnTheSameRay) {
    const Geometry g = makeGeometry({30, 30, 30}, {1, 1, 3});
    CameraSpec s;
    s.width = s.height = 32;
    s.elevationDeg = 35;
    s.zoom = 2.5;
    const Camera cam = makeCamera(g, s);
    const double step = 0.5;
    for (int i : {12, 16, 21}) {
        const RaySegment plain = PixelSegments(g, cam, step, false)(i, 17), shifted = PixelSegments(g, cam, step, true)(i, 17);
        const double o = pixelJitter(i, 17);
        for (int a = 0; a < 3; ++a) {
            EXPECT_NEAR(shifted.origin[a], plain.origin[a] + o * plain.delta[a], 1e-4);
            EXPECT_EQ(shifted.delta[a], plain.delta[a]);
        }
        // The same stretch of ray, one sample more or less at an end.
        EXPECT_NEAR(shifted.first, plain.first, 1);
        EXPECT_NEAR(shifted.last, plain.last, 1);
        EXPECT_GT(shifted.last - shifted.first, 20);
    }
}

// The per-frame setup computes what raySegment of each pixel's ray gives, up to rounding,
// in parallel and perspective views, jittered or not, oblique or along an axis.
TEST(RenderJitter, PixelSegmentsAreEachPixelsRaySegment) {
    const Geometry g = makeGeometry({30, 26, 20}, {0.8, 0.8, 2.5}, {-12, 5, 40});
    int compared = 0;
    for (const Projection p : {Projection::orthographic, Projection::perspective})
        for (const double elevation : {0.0, 35.0})
            for (const bool jitter : {false, true}) {
                CameraSpec s;
                s.projection = p;
                s.elevationDeg = elevation;
                s.azimuthDeg = elevation / 2;
                s.width = s.height = 24;
                const Camera cam = makeCamera(g, s);
                const double step = 0.4;
                const PixelSegments segments(g, cam, step, jitter);
                for (int j = 0; j < 24; j += 5)
                    for (int i = 0; i < 24; i += 3) {
                        const RaySegment want = raySegment(g, pixelRay(cam, i + 0.5, j + 0.5), step, jitter ? pixelJitter(i, j) : 0);
                        const RaySegment got = segments(i, j);
                        EXPECT_EQ(got.first > got.last, want.first > want.last) << i << "," << j;
                        if (want.first > want.last) continue;
                        ++compared;
                        EXPECT_NEAR(got.first, want.first, 1);
                        EXPECT_NEAR(got.last, want.last, 1);
                        for (int a = 0; a < 3; ++a) {
                            EXPECT_NEAR(got.origin[a], want.origin[a], 1e-4) << i << "," << j << " axis " << a;
                            EXPECT_NEAR(got.delta[a], want.delta[a], 1e-6) << i << "," << j << " axis " << a;
                        }
                    }
            }
    EXPECT_GT(compared, 100) << "the rays that meet the volume are compared";
}

namespace {

// The RMS of the difference image blurred over 5 x 5 pixels: coherent errors (bands) survive
// the blur, per-pixel noise mostly averages away.
double lowFrequencyError(const RgbImage& a, const RgbImage& b) {
    double sum = 0;
    int n = 0;
    for (int y = 2; y < a.height - 2; ++y)
        for (int x = 2; x < a.width - 2; ++x) {
            double d = 0;
            for (int dy = -2; dy <= 2; ++dy)
                for (int dx = -2; dx <= 2; ++dx) d += double(a.pixel(x + dx, y + dy)[0]) - double(b.pixel(x + dx, y + dy)[0]);
            d /= 25;
            sum += d * d;
            ++n;
        }
    return std::sqrt(sum / n);
}

}  // namespace

TEST(RenderJitter, RemovesWoodGrainBanding) {
    // A smooth field stored with 3 mm slices, seen obliquely: 40 HU per mm along a direction 3
    // degrees off the view axis, and a TF that shows only its 0..25 HU layer, 0.63 mm deep
    // along the rays. Rays without jitter share sample planes, so each crosses the layer in one
    // or two samples, in stripes across the image: wood grain. (The field is linear, so
    // trilinear interpolation reproduces it exactly and only the sampling can draw stripes.)
    const Geometry g = makeGeometry({48, 48, 16}, {1, 1, 3});
    CameraSpec s;
    s.width = s.height = 96;
    s.elevationDeg = 35;
    s.azimuthDeg = 20;
    s.zoom = 1.4;
    const Camera cam = makeCamera(g, s);
    const Vec3 n = normalized(cam.forward + 0.05 * cam.right), centre = g.indexToPhysical({23.5, 23.5, 7.5});
    CtVolume ct(g);
    for (int k = 0; k < 16; ++k)
        for (int j = 0; j < 48; ++j)
            for (int i = 0; i < 48; ++i) ct.at(i, j, k) = float(40 * dot(g.indexToPhysical({double(i), double(j), double(k)}) - centre, n));
    const TransferLut lut = boxLut(0, 25, 0.4f, {1, 1, 1});
    RenderOptions o;
    o.shading = false;
    o.earlyTermination = 1;
    // The reference: a step 16 times finer, where the stripes are 16 times narrower and fainter.
    o.jitter = false;
    o.stepMm = 0.5 / 16;
    const RgbImage reference = renderDvr(ct, lut, cam, o);
    o.stepMm = 0;  // the default, 0.5 mm
    const RgbImage banded = renderDvr(ct, lut, cam, o);
    o.jitter = true;
    const RgbImage jittered = renderDvr(ct, lut, cam, o);
    const double before = lowFrequencyError(banded, reference), after = lowFrequencyError(jittered, reference);
    std::printf("low-frequency error against a 16x finer step (0..255): %.2f without jitter, %.2f with\n", before, after);
    EXPECT_GT(before, 8) << "the unjittered image is striped";
    EXPECT_LT(after, 0.4 * before);
    EXPECT_EQ(renderDvr(ct, lut, cam, o).rgb, jittered.rgb) << "jittered renders are reproducible";
    o.threads = 1;
    EXPECT_EQ(renderDvr(ct, lut, cam, o).rgb, jittered.rgb);
}

// ---- 2D (gradient) transfer functions ----

TEST(RenderGradientTf, ALutTheSameInEveryRowDrawsThe1DImage) {
    // The 2D path looks up rows and nothing else: with equal rows every sample has the same
    // entry, so every pixel is the 1D frame's, shaded or not, along an axis or oblique.
    const CtVolume ct = blobVolume(5);
    const TransferLut flat = tissueLut(), rows = gradientRowsLut(flat, flat, 16);
    const RenderCache cache = buildRenderCache(ct, 2);
    CameraSpec s;
    s.width = s.height = 64;
    for (bool shade : {false, true})
        for (bool smooth : {false, true})
            for (bool alongAxis : {false, true}) {
                s.azimuthDeg = alongAxis ? 0 : 41;
                s.elevationDeg = alongAxis ? 0 : 17;
                RenderOptions o;
                o.shading = shade;
                o.smoothNormals = smooth;
                const Camera cam = makeCamera(ct.geom, s);
                const RgbImage a = renderDvr(ct, cache, flat, cam, o);
                EXPECT_EQ(renderDvr(ct, cache, rows, cam, o).rgb, a.rgb) << shade << smooth << alongAxis;
                EXPECT_EQ(renderDvr(ct, rows, cam, o).rgb, a.rgb) << "the frame builds the levels it needs";
            }
}

TEST(RenderGradientTf, RowsDrawEachSampleByItsGradient) {
    // Two boxes of the same intensities, 400..600 HU: one uniform (no gradient inside), one a
    // ramp of 8.7 HU/mm along x (level 24, row 1 of 16). Warm below row 1, cool from it on: the
    // uniform box reads warm and the ramp cool, where a 1D TF paints both alike.
    const Geometry g = makeGeometry({64, 24, 24}, {1, 1, 1});
    CtVolume ct(g, -1000);
    for (int k = 4; k < 20; ++k)
        for (int j = 4; j < 20; ++j) {
            for (int i = 4; i < 28; ++i) ct.at(i, j, k) = 500;
            for (int i = 36; i < 60; ++i) ct.at(i, j, k) = float(400 + (i - 36) * 200.0 / 23);
        }
    ASSERT_NEAR(buildNormalMap(ct).level[std::size_t((12 * 24 + 12) * 64 + 48)], gradientLevel(200.0 / 23), 1);
    const TransferLut lut = twoBandLut(400, 600, 1);
    CameraSpec s;
    s.width = 64;
    s.height = 24;
    const Camera cam = makeCamera(g, s);
    RenderOptions o;
    o.shading = false;
    const RgbImage twoD = renderDvr(ct, lut, cam, o), oneD = renderDvr(ct, boxLut(400, 600, 0.2f, {0.9f, 0.3f, 0.1f}), cam, o);
    auto count = [](const RgbImage& im, int a, int b) {  // pixels where channel a is over twice channel b
        int n = 0;
        for (std::size_t i = 0; i < im.rgb.size(); i += 3) n += im.rgb[i + std::size_t(a)] > 2 * im.rgb[i + std::size_t(b)] + 8;
        return n;
    };
    // Each box covers about 24 x 16 voxels, seen a pixel a voxel or so.
    EXPECT_GT(count(twoD, 0, 1), 150) << "the uniform box is drawn warm";
    EXPECT_GT(count(twoD, 1, 0), 150) << "the ramp is drawn cool";
    EXPECT_GT(count(oneD, 0, 1), 300) << "in 1D both are warm";
    EXPECT_EQ(count(oneD, 1, 0), 0);
    EXPECT_THROW(renderDvr(ct, RenderCache{buildBrickMap(ct), NormalMap{}}, lut, cam, o), Error)
        << "a cache without gradient levels cannot draw a 2D LUT";
}
