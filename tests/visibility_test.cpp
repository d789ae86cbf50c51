// The visibility pass: hand-computed V_m for slabs seen head-on, the compiled view against
// the one-shot pass (bit for bit, any thread count, skipping on or off), agreement with
// what the ray caster draws, and every refusal of a LUT the view cannot evaluate.
#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "render/raycaster.h"
#include "render/visibility.h"
#include "test_support.h"

using namespace cbr;
using namespace cbr::test;

namespace {

struct Tent {
    float lo, mean, hi, apex;
    std::array<float, 3> rgb;
};

// 1 HU per bin over -1024..3071; the union of the tents, each bin owned by the tent with the
// larger opacity there (the first on a tie), as METHOD.md's TF has it. Colours fade to black
// at the tent ends, or stay flat when `blackEnds` is false.
TransferLut tentLut(const std::vector<Tent>& tents, bool blackEnds = true) {
    TransferLut lut;
    lut.rgba.assign(4096, {0, 0, 0, 0});
    lut.component.assign(4096, -1);
    for (int b = 0; b < 4096; ++b) {
        const float hu = lut.huMin + float(b);
        float best = -1;
        for (std::size_t m = 0; m < tents.size(); ++m) {
            const Tent& t = tents[m];
            if (hu < t.lo || hu > t.hi) continue;
            const float s = hu <= t.mean ? (hu - t.lo) / (t.mean - t.lo) : (t.hi - hu) / (t.hi - t.mean);
            const float a = t.apex * s;
            if (a <= best) continue;
            best = a;
            const float c = blackEnds ? s : 1;
            lut.rgba[b] = {t.rgb[0] * c, t.rgb[1] * c, t.rgb[2] * c, a};
            lut.component[b] = std::int16_t(m);
        }
    }
    return lut;
}

// Flat-topped boxes: [lo, hi] at opacity `apex`, a tent with vertical sides.
TransferLut boxLut(const std::vector<std::pair<float, float>>& ranges, const std::vector<float>& apex,
                   const std::vector<std::array<float, 3>>& rgb) {
    TransferLut lut;
    lut.rgba.assign(4096, {0, 0, 0, 0});
    lut.component.assign(4096, -1);
    for (int b = 0; b < 4096; ++b)
        for (std::size_t m = 0; m < ranges.size(); ++m) {
            const float hu = lut.huMin + float(b);
            if (hu < ranges[m].first || hu > ranges[m].second) continue;
            lut.rgba[b] = {rgb[m][0], rgb[m][1], rgb[m][2], apex[m]};
            lut.component[b] = std::int16_t(m);
        }
    return lut;
}

// Slabs across the y (anterior-posterior) axis: air, 20 voxels of 100 HU, 20 of 300 HU, air.
CtVolume slabVolume() {
    CtVolume v(makeGeometry({24, 60, 24}, {1, 1, 1}), -1000);
    for (int k = 0; k < 24; ++k)
        for (int j = 10; j < 50; ++j)
            for (int i = 0; i < 24; ++i) v.at(i, j, k) = j < 30 ? 100 : 300;
    return v;
}

// An anterior orthographic view, 16 x 16 rays at 1 mm, set up by hand so that rays start at
// index y = -5 and run through voxel centres: with a 1 or 0.5 mm step every sample lies on a
// voxel or half-way between two, so its value is known exactly.
Camera slabCamera() {
    Camera c;
    c.projection = Projection::orthographic;
    c.width = c.height = 16;
    c.target = {11.5, 29.5, 11.5};
    c.forward = {0, 1, 0};
    c.up = {0, 0, 1};
    c.right = {1, 0, 0};
    c.eye = {11.5, -5, 11.5};
    c.pixelSize = 1;
    return c;
}

CtVolume blobVolume(std::uint32_t seed) {
    const Geometry g = makeGeometry({48, 40, 32}, {1.0, 0.9, 1.6}, {-20, 30, -10});
    CtVolume v(g, -1000);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<std::pair<Vec3, double>> centres;
    for (int n = 0; n < 8; ++n) centres.push_back({g.indexToPhysical({u(rng) * 48, u(rng) * 40, u(rng) * 32}), 4 + 9 * u(rng)});
    std::normal_distribution<double> noise(0, 20);
    for (int k = 0; k < g.dims[2]; ++k)
        for (int j = 0; j < g.dims[1]; ++j)
            for (int i = 0; i < g.dims[0]; ++i) {
                const Vec3 p = g.indexToPhysical({double(i), double(j), double(k)});
                double hu = -1000;
                for (std::size_t n = 0; n < centres.size(); ++n)
                    if (norm(p - centres[n].first) < centres[n].second) hu = std::max(hu, -50.0 + 170.0 * double(n));
                v.at(i, j, k) = float(hu + noise(rng));
            }
    return v;
}

// 64 x 48, from 20 degrees azimuth and 15 elevation: rays along no axis.
CameraSpec obliqueView() {
    CameraSpec s;
    s.width = 64;
    s.height = 48;
    s.azimuthDeg = 20;
    s.elevationDeg = 15;
    return s;
}

std::vector<Tent> threeTents(float a0, float a1, float a2) {
    return {{-100, 40, 150, a0, {1, 0, 0}}, {100, 300, 600, a1, {0, 1, 0}}, {500, 900, 1400, a2, {0, 0, 1}}};
}

std::string whereOf(const std::function<void()>& f) {
    const std::string e = errorOf(f);
    const auto open = e.rfind('(');
    return open == std::string::npos ? e : e.substr(open);
}

}  // namespace

TEST(Visibility, LayeredSlabsMatchHandComputedValues) {
    const CtVolume ct = slabVolume();
    const Camera cam = slabCamera();
    const float aA = 0.2f, aB = 0.5f;
    const TransferLut lut = boxLut({{50, 150}, {250, 350}}, {aA, aB}, {{1, 0, 0}, {0, 1, 0}});
    const int rays = 16 * 16;
    for (double step : {1.0, 0.5}) {
        VisibilityOptions o;
        o.stepMm = step;
        o.earlyTermination = 1;  // the sums run over every sample, as written in METHOD.md
        o.jitter = false;        // the counts below need samples on the slab faces, at t = k * step
        // Step 1: 20 samples per slab. Step 0.5: 39, since the half-way samples at the slab
        // faces (-450, 200 and -350 HU) fall in neither box.
        const int n = step == 1 ? 20 : 39;
        const double oA = 1 - std::pow(1 - double(aA), step), oB = 1 - std::pow(1 - double(aB), step);
        const double vA = 1 - std::pow(1 - oA, n), vB = std::pow(1 - oA, n) * (1 - std::pow(1 - oB, n));
        const VisibilityResult r = visibility(ct, lut, cam, o);
        ASSERT_EQ(r.visibility.size(), 2u);
        EXPECT_NEAR(r.visibility[0], rays * vA, 1e-5 * rays);
        EXPECT_NEAR(r.visibility[1], rays * vB, 1e-5 * rays);
        EXPECT_NEAR(r.shares[0], vA / (vA + vB), 1e-6);
        EXPECT_NEAR(r.shares[1], vB / (vA + vB), 1e-6);
        // The renderer, given pure red and green components and no shading, draws exactly
        // each ray's V_A and V_B.
        RenderOptions ro;
        ro.stepMm = step;
        ro.earlyTermination = 1;
        ro.shading = false;
        ro.jitter = false;
        const RgbImage im = renderDvr(ct, lut, cam, ro);
        for (int y = 0; y < 16; ++y)
            for (int x = 0; x < 16; ++x) {
                EXPECT_NEAR(im.pixel(x, y)[0] / 255.0, vA, 0.5 / 255 + 1e-6);
                EXPECT_NEAR(im.pixel(x, y)[1] / 255.0, vB, 0.5 / 255 + 1e-6);
            }
    }
    // Early termination at A >= 0.99 leaves out at most 0.01 of each ray's visibility.
    VisibilityOptions early;
    early.stepMm = 1;
    const VisibilityResult full = visibility(ct, lut, cam, {1, 1, true, 0}), cut = visibility(ct, lut, cam, early);
    const double lost = full.visibility[0] + full.visibility[1] - cut.visibility[0] - cut.visibility[1];
    EXPECT_GE(lost, 0);
    EXPECT_LE(lost, 0.01 * rays);
}

TEST(Visibility, CompiledViewEvaluatesExactlyAsTheOneShotPass) {
    const CtVolume ct = blobVolume(7);
    CameraSpec s = obliqueView();
    const TransferLut rangeLut = tentLut(threeTents(0.3f, 0.3f, 0.3f));
    for (Projection p : {Projection::orthographic, Projection::perspective}) {
        s.projection = p;
        const Camera cam = makeCamera(ct.geom, s);
        const CompiledView view = compileView(ct, rangeLut, cam);
        ASSERT_GT(view.samples.size(), 1000u);
        VisibilityOptions noSkip;
        noSkip.emptySpaceSkipping = false;
        noSkip.threads = 1;
        EXPECT_EQ(compileView(ct, rangeLut, cam, noSkip).samples, view.samples) << "skipping drops no kept sample";
        for (const auto& apex : std::vector<std::array<float, 3>>{{0.3f, 0.3f, 0.3f}, {0.05f, 0.6f, 0.2f}, {0.9f, 0.01f, 0.5f}}) {
            const TransferLut lut = tentLut(threeTents(apex[0], apex[1], apex[2]));
            const VisibilityResult compiled = evaluate(view, lut), oneThread = evaluate(view, lut, 1);
            const VisibilityResult direct = visibility(ct, lut, cam);
            ASSERT_EQ(direct.visibility.size(), 3u);
            EXPECT_EQ(compiled.visibility, direct.visibility);
            EXPECT_EQ(compiled.shares, direct.shares);
            EXPECT_EQ(oneThread.visibility, direct.visibility);
            EXPECT_EQ(visibility(ct, lut, cam, noSkip).visibility, direct.visibility);
            EXPECT_NEAR(direct.shares[0] + direct.shares[1] + direct.shares[2], 1, 1e-12);
            for (double v : direct.visibility) EXPECT_GT(v, 0);
        }
    }
}

TEST(Visibility, AgreesWithWhatTheRendererDraws) {
    // Pure red, green and blue components on black, unshaded: each channel of a pixel is its
    // ray's V_m, rounded to 1/255, at the renderer's default step and early termination.
    const CtVolume ct = blobVolume(19);
    CameraSpec s;
    s.width = s.height = 64;
    s.azimuthDeg = -35;
    s.elevationDeg = 30;
    s.projection = Projection::perspective;
    const Camera cam = makeCamera(ct.geom, s);
    const TransferLut lut = tentLut(threeTents(0.4f, 0.25f, 0.6f), false);
    RenderOptions ro;
    ro.shading = false;
    const RgbImage im = renderDvr(ct, lut, cam, ro);
    const VisibilityResult r = visibility(ct, lut, cam);
    for (int c = 0; c < 3; ++c) {
        double drawn = 0;
        for (int y = 0; y < im.height; ++y)
            for (int x = 0; x < im.width; ++x) drawn += im.pixel(x, y)[c] / 255.0;
        EXPECT_GT(r.visibility[c], 1.0);
        EXPECT_NEAR(drawn, r.visibility[c], 0.5 / 255 * 64 * 64) << "component " << c;
    }
}

TEST(Visibility, NothingVisibleGivesZeroShares) {
    const CtVolume ct = blobVolume(3);
    const Camera cam = makeCamera(ct.geom, {Projection::orthographic, 0, 0, 0, 1, 30, 32, 32});
    const VisibilityResult r = visibility(ct, tentLut({{2500, 2600, 2700, 0.5f, {1, 1, 1}}}), cam);
    ASSERT_EQ(r.visibility.size(), 1u);
    EXPECT_EQ(r.visibility[0], 0);
    EXPECT_EQ(r.shares[0], 0);
    const VisibilityResult none = visibility(ct, tentLut({}), cam);
    EXPECT_TRUE(none.visibility.empty());
    EXPECT_EQ(evaluate(compileView(ct, tentLut({}), cam), tentLut({})).shares.size(), 0u);
}

TEST(Visibility, RefusesLutsAndOptionsItCannotEvaluate) {
    const CtVolume ct = blobVolume(5);
    const Camera cam = makeCamera(ct.geom, {Projection::orthographic, 0, 0, 0, 1, 30, 32, 32});
    const TransferLut lut = tentLut(threeTents(0.3f, 0.3f, 0.3f));
    const CompiledView view = compileView(ct, lut, cam);
    EXPECT_EQ(whereOf([&] { evaluate(view, lut); }), "");
    EXPECT_EQ(whereOf([&] { evaluate(CompiledView{}, lut); }), "(view)");
    TransferLut other = lut;
    other.rgba.resize(2048);
    other.component.resize(2048);
    other.huMax = other.huMin + 2047;
    EXPECT_EQ(whereOf([&] { evaluate(view, other); }), "(lut)") << "another bin count";
    other = lut;
    other.huMin += 1;
    EXPECT_EQ(whereOf([&] { evaluate(view, other); }), "(lut)") << "another intensity range";
    other = lut;
    other.component.clear();
    EXPECT_EQ(whereOf([&] { evaluate(view, other); }), "(lut)") << "no component table";
    EXPECT_EQ(whereOf([&] { compileView(ct, other, cam); }), "(rangeLut)");
    EXPECT_EQ(whereOf([&] { visibility(ct, other, cam); }), "(lut)");
    other = lut;
    other.rgba[0][3] = 0.5f;  // -1024 HU is outside every tent
    EXPECT_NE(errorOf([&] { evaluate(view, other); }).find("outside the TF ranges"), std::string::npos);
    VisibilityOptions o;
    o.earlyTermination = 0;
    EXPECT_EQ(whereOf([&] { compileView(ct, lut, cam, o); }), "(earlyTermination)");
    o = {};
    o.stepMm = -2;
    EXPECT_EQ(whereOf([&] { visibility(ct, lut, cam, o); }), "(stepMm)");
    Camera tiny = cam;
    tiny.height = 4;
    EXPECT_EQ(whereOf([&] { visibility(ct, lut, tiny); }), "(camera)");
}

TEST(Visibility, GradientRowsAttributeEachSampleByItsGradient) {
    const CtVolume ct = blobVolume(7);
    CameraSpec s = obliqueView();
    const Camera cam = makeCamera(ct.geom, s);
    const TransferLut flat = tentLut(threeTents(0.3f, 0.3f, 0.3f));
    // Equal rows: the very numbers of the 1D LUT.
    const TransferLut same = gradientRowsLut(flat, flat, 16);
    const VisibilityResult oneD = visibility(ct, flat, cam);
    EXPECT_EQ(visibility(ct, same, cam).visibility, oneD.visibility);
    EXPECT_EQ(evaluate(compileView(ct, same, cam), same).visibility, oneD.visibility);
    // Rows from 2 on (above about 24 HU/mm: the blobs' rims and their noise) draw nothing:
    // every component loses visibility, and the compiled view still agrees with the one-shot
    // pass to the bit, for apex opacities it was not compiled with too.
    const TransferLut clear = boxLut({}, {}, {});
    const TransferLut inner = gradientRowsLut(flat, clear, 2);
    const CompiledView view = compileView(ct, gradientRowsLut(flat, flat, 16), cam);
    for (const auto& apex : std::vector<std::array<float, 3>>{{0.3f, 0.3f, 0.3f}, {0.05f, 0.6f, 0.2f}}) {
        const TransferLut lut = gradientRowsLut(tentLut(threeTents(apex[0], apex[1], apex[2])), clear, 2);
        const VisibilityResult direct = visibility(ct, lut, cam);
        EXPECT_EQ(evaluate(view, lut).visibility, direct.visibility);
        EXPECT_EQ(evaluate(compileView(ct, lut, cam), lut).visibility, direct.visibility);
    }
    const VisibilityResult low = visibility(ct, inner, cam);
    for (std::size_t m = 0; m < 3; ++m) {
        EXPECT_GT(low.visibility[m], 0) << m;
        EXPECT_LT(low.visibility[m], oneD.visibility[m]) << m;
    }
    EXPECT_THROW(evaluate(compileView(ct, flat, cam), same), Error) << "a 1D view cannot evaluate a 2D LUT";
}
