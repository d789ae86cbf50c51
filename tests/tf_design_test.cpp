// The visibility optimiser on a phantom, the quarter view, and the TF commands end to end.
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "core/paths.h"
#include "design/tf_design.h"
#include "design/tf_legend.h"
#include "volume/soi_colours.h"
#include "phantom/phantom.h"
#include "render/normal_map.h"
#include "render/quarter_view.h"
#include "render/raycaster.h"
#include "tf/optimise.h"
#include "tf/ownership.h"
#include "tf/targets.h"
#include "tf/tf_json.h"
#include "test_support.h"
#include "volume/intensity_stats.h"
#include "volume/volume_io.h"

using namespace cbr;
using namespace cbr::test;
namespace fs = std::filesystem;

namespace {

// Tents at each SOI's own 2nd/98th percentiles over the phantom's labels.
TransferFunction phantomTf(const PhantomCase& p, const std::vector<std::string>& sois) {
    const SoiVocabulary vocab = SoiVocabulary::defaults();
    std::vector<Tent> tents;
    for (const auto& stats : intensityStatsByLabel(p.ct, p.labels))
        for (const auto& name : sois)
            if (vocab.names[stats.label] == name)
                tents.push_back({stats.label, name, stats.p02, stats.mean, stats.p98, TentSource::kb, 0});
    return tentTransferFunction(tents);
}

// A KB of 3 phantoms (seed 6, built-in features) in `tmp`, and the CLI arguments of a line
// across phantom 1's middle; an empty kb where making it failed.
struct QueryCase {
    std::string kb, ct, line;
};
QueryCase queryCase(const ScratchDir& tmp) {
    QueryCase q;
    const std::string kb = (tmp / "kb.sqlite").string();
    if (runCbrtf("phantom --count 3 --seed 6 --quiet --out " + (tmp / "pop").string()).exitCode != 0 ||
        runCbrtf("kb build --quiet --out " + kb + " " + (tmp / "pop").string()).exitCode != 0 ||
        runCbrtf("kb features --quiet --builtin --kb " + kb).exitCode != 0)
        return q;
    q.kb = kb;
    q.ct = (tmp / "pop" / "phantom_001_ct.nii.gz").string();
    const Geometry g = readCtVolume(q.ct).geom;
    const Vec3 c = g.indexToPhysical({g.dims[0] / 2.0, g.dims[1] * 0.6, g.dims[2] / 2.0});
    const std::string y = std::to_string(c.y), z = std::to_string(c.z);
    q.line = " --volume " + q.ct + " --from -200," + y + "," + z + " --to 200," + y + "," + z;
    return q;
}

}  // namespace

TEST(TfOptimise, ReachesGivenVisibilityTargetsOnAPhantom) {
    const PhantomCase p = generatePhantom(5, 0);
    const TransferFunction tf = phantomTf(p, {"bone", "kidney", "liver"});
    ASSERT_EQ(tf.components.size(), 3u);
    const Camera view = makeCamera(p.ct.geom, {Projection::orthographic, 0, 0, 0, 1, 30, 128, 128});
    const VisibilityShares shares = visibilitySharesFor(p.ct, tf, view, {});
    for (const std::string spec : {"bone=0.5,kidney=0.2,liver=0.3", ""}) {
        const std::vector<double> targets = parseTargets(spec, tf);
        const OptimiseResult r = optimiseVisibility(tf, targets, shares);
        EXPECT_LT(r.residual, r.initialResidual) << spec;
        for (std::size_t m = 0; m < targets.size(); ++m)
            EXPECT_NEAR(r.shares[m], targets[m], 0.02) << spec << " " << tf.components[m].name;
        const std::vector<double> again = shares(r.tf);
        for (std::size_t m = 0; m < targets.size(); ++m) EXPECT_DOUBLE_EQ(again[m], r.shares[m]) << "the TF returned is the one scored";
        EXPECT_GT(r.evaluations, 1);
    }
    EXPECT_NE(errorOf([&] { optimiseVisibility(tf, {0.5, 0.5}, shares); }).find("2 values for 3"), std::string::npos);
}

// Each run starts from the tents' initial opacities: a TF carrying a previous run's zeros
// (an SOI that owned no samples, on a plateau no small step leaves) is no trap.
TEST(TfOptimise, StartsFromTheInitialOpacitiesNotAPreviousRunsZeros) {
    const PhantomCase p = generatePhantom(5, 0);
    TransferFunction tf = phantomTf(p, {"bone", "kidney", "liver"});
    setApexOpacities(tf, {0, 0, 0});
    const Camera view = makeCamera(p.ct.geom, {Projection::orthographic, 0, 0, 0, 1, 30, 96, 96});
    const std::vector<double> targets = parseTargets("bone=0.4,kidney=0.3,liver=0.3", tf);
    const OptimiseResult r = optimiseVisibility(tf, targets, visibilitySharesFor(p.ct, tf, view, {}));
    for (std::size_t m = 0; m < targets.size(); ++m) EXPECT_NEAR(r.shares[m], targets[m], kTargetTolerance) << m;
    EXPECT_EQ(r.missed(), 0u);
    for (const TargetOutcome& t : r.outcomes) EXPECT_TRUE(t.met && t.reason.empty()) << t.text();
}

TEST(TfOptimise, ZeroTargetsGetNoOpacityAndTheRestStayVisible) {
    const PhantomCase p = generatePhantom(5, 0);
    const TransferFunction tf = phantomTf(p, {"bone", "kidney", "liver"});
    const Camera view = makeCamera(p.ct.geom, {Projection::orthographic, 0, 0, 0, 1, 30, 96, 96});
    const OptimiseResult r = optimiseVisibility(tf, parseTargets("kidney=1", tf), visibilitySharesFor(p.ct, tf, view, {}));
    const std::vector<double> o = apexOpacities(r.tf);
    EXPECT_EQ(o[0], 0);
    EXPECT_EQ(o[2], 0);
    EXPECT_GE(o[1], kMinVisibleOpacity);
    EXPECT_NEAR(r.shares[1], 1, kTargetTolerance);
    EXPECT_EQ(r.missed(), 0u);
}

// Two tents over the same range on a ramp of intensities: the one with the larger apex
// owns every sample (the first listed on a tie), so no opacities give 0.25 / 0.65. The
// artery starts on the plateau of owning nothing and leaves it by the restart; every miss
// is reported with its reason, and nothing is called done.
TEST(TfOptimise, UnreachableTargetsAreReportedPerSoiWithTheReason) {
    const CtVolume ramp = rampVolume(makeGeometry({8, 24, 8}, {1, 1, 1}), {0, 200.0 / 23, 0}, 100);
    TransferFunction tf = tentTransferFunction({{4, "liver", 90, 200, 310, TentSource::kb, 0},
                                                {2, "artery", 90, 200, 310, TentSource::kb, 0},
                                                {5, "lung", 2000, 2100, 2200, TentSource::kb, 0}});
    const Camera view = makeCamera(ramp.geom, {Projection::orthographic, 0, 0, 0, 1, 30, 32, 32});
    const std::vector<double> targets{0.25, 0.65, 0.1};
    const OptimiseResult r = optimiseVisibility(tf, targets, visibilitySharesFor(ramp, tf, view, {}));
    ASSERT_EQ(r.outcomes.size(), 3u);
    EXPECT_EQ(r.missed(), 3u);
    EXPECT_NEAR(r.shares[1], 1, 1e-9) << "the artery (larger target) owns everything at the optimum";
    EXPECT_EQ(r.outcomes[0].text(), "liver: 0.00 of 0.25: its intensity range lies inside artery's");
    EXPECT_EQ(r.outcomes[2].text(), "lung: 0.00 of 0.10: no voxel of its intensity range is visible in this view");
    EXPECT_FALSE(r.outcomes[1].met);
    EXPECT_NE(r.outcomes[1].reason.find("compete"), std::string::npos) << r.outcomes[1].text();
    EXPECT_TRUE(r.restarted);
    EXPECT_NE(r.stopReason.find("no share at full opacity"), std::string::npos) << r.stopReason;
}

// A share capped by the view (a small or hidden SOI): the reason gives the most it can get.
TEST(TfOptimise, ATargetAboveWhatTheViewAllowsSaysHowMuchIsPossible) {
    TransferFunction tf = tentTransferFunction({{2, "artery", 100, 200, 300, TentSource::kb, 0},
                                                {4, "liver", 300, 400, 500, TentSource::kb, 0}});
    const VisibilityShares capped = [](const TransferFunction& t) {
        const std::vector<double> o = apexOpacities(t);
        const double a = 0.2 * o[0], l = o[1];
        return a + l > 0 ? std::vector<double>{a / (a + l + 0.5 * o[0]), (l + 0.5 * o[0]) / (a + l + 0.5 * o[0])}
                         : std::vector<double>{0, 0};
    };
    const OptimiseResult r = optimiseVisibility(tf, {0.9, 0.1}, capped);
    ASSERT_FALSE(r.outcomes[0].met);
    EXPECT_NE(r.outcomes[0].reason.find("reaches at most 0.29"), std::string::npos) << r.outcomes[0].text();
}

// The legend: a swatch per component in its colour in the top-left corner, the rest of the
// picture untouched.
TEST(TfLegend, ASwatchPerComponentInItsColour) {
    const TransferFunction tf = tentTransferFunction({{3, "bone", 200, 700, 1500, TentSource::kb, 0},
                                                      {5, "liver", 20, 60, 100, TentSource::kb, 0}});
    RgbImage image(256, 256, {200, 200, 200});
    drawTfLegend(image, tf);
    auto count = [&](std::array<std::uint8_t, 3> c) {
        int n = 0;
        for (int y = 0; y < 80; ++y)
            for (int x = 0; x < 40; ++x)
                if (image.pixel(x, y)[0] == c[0] && image.pixel(x, y)[1] == c[1] && image.pixel(x, y)[2] == c[2]) ++n;
        return n;
    };
    for (std::uint8_t label : {std::uint8_t(3), std::uint8_t(5)}) {
        const auto c = soiColour(label);
        EXPECT_GE(count({c[0], c[1], c[2]}), 25) << "a swatch (at least 5 x 5 pixels) of label " << int(label);
    }
    EXPECT_EQ(image.pixel(200, 200)[0], 200) << "outside the legend box nothing changes";
    EXPECT_LT(image.pixel(2, 2)[0], 200) << "the box darkens what lies under it";
}

TEST(TfQuarterView, ShowsThreeSlicesWithTheLineAndTheDvr) {
    const Geometry g = makeGeometry({40, 30, 20}, {1, 1, 2});
    const CtVolume ct(g, 40.0f);
    RgbImage dvr(10, 10, {0, 0, 255});
    const double z = g.indexToPhysical({0, 0, 10}).z;
    const QueryLine line{{2, 15, z}, {37, 15, z}, 1, std::vector<std::uint8_t>(36, 5)};
    const RgbImage q = quarterView(ct, line, dvr, {40, 400}, 64);
    EXPECT_EQ(q.width, 128);
    EXPECT_EQ(q.height, 128);
    EXPECT_EQ(q.pixel(96, 96)[2], 255) << "the DVR fills the lower right tile";
    // The line runs across the axial tile (upper left) in liver's colour.
    const auto liver = soiColour(5);
    int coloured = 0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) coloured += std::equal(liver.begin(), liver.end(), q.pixel(x, y));
    EXPECT_GT(coloured, 40);
}

TEST(TfCli, QueryRenderAndExportEndToEnd) {
    ScratchDir tmp;
    const QueryCase q0 = queryCase(tmp);
    ASSERT_FALSE(q0.kb.empty());
    const std::string &kb = q0.kb, &ct = q0.ct, &line = q0.line;
    const std::string tf = (tmp / "tf.json").string();
    const RunResult q = runCbrtf("query --kb " + kb + line + " --out " + tf + " --report " + (tmp / "r.json").string());
    ASSERT_EQ(q.exitCode, 0) << q.err;
    EXPECT_NE(q.out.find("SOIs: "), std::string::npos);
    EXPECT_NE(q.out.find("residual "), std::string::npos) << q.out;
    EXPECT_NE(q.out.find("visibility targets"), std::string::npos) << "the verdict on every target" << q.out;
    std::ifstream report(tmp / "r.json");
    const std::string text((std::istreambuf_iterator<char>(report)), {});
    // The keys of the web API's /api/query (design/design_json.h), but for the pictures.
    const nlohmann::json j = nlohmann::json::parse(text);
    for (const char* key : {"tf_initial", "tf", "sample_labels", "shares", "shares_initial", "targets", "tents", "matches",
                            "soi_confidence", "far_from_kb", "residual", "stop", "outcomes", "targets_missed"})
        EXPECT_TRUE(j.contains(key)) << key;
    EXPECT_EQ(j["tf"], nlohmann::json::parse(readTextFile(tf))) << "the report's TF is the one written";
    ASSERT_FALSE(j["matches"].empty());
    EXPECT_TRUE(j["matches"][0].contains("profile"));
    EXPECT_FALSE(j["query"].contains("images")) << "slice pictures are the web app's";

    const std::string png = (tmp / "dvr.png").string();
    const RunResult r = runCbrtf("render --volume " + ct + " --tf " + tf + " --size 96 --azimuth 30 --out " + png);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_GT(fs::file_size(png), 1000u);
    for (const char* name : {"tf.vp", "tf.vp.json"}) {
        const std::string out = (tmp / name).string();
        ASSERT_EQ(runCbrtf("tf export --tf " + tf + " --out " + out).exitCode, 0) << name;
        EXPECT_EQ(runCbrtf("render --volume " + ct + " --tf " + out + " --size 64 --out " + (tmp / (std::string(name) + ".png")).string()).exitCode, 0)
            << "an exported TF renders again";
    }
    ASSERT_EQ(runCbrtf("tf export --tf " + tf + " --format paraview --out " + (tmp / "pv.json").string()).exitCode, 0);
    const RunResult o = runCbrtf("tf optimise --volume " + ct + " --tf " + (tmp / "tf.vp").string() + " --out " +
                                 (tmp / "opt.json").string());
    ASSERT_EQ(o.exitCode, 0) << o.err;
    EXPECT_NE(o.out.find("imported: opacity"), std::string::npos) << "an imported TF is a starting TF" << o.out;
    expectOneErrorLine(runCbrtf("tf optimise --volume " + ct + " --tf " + tf + " --target bone=2 --out " +
                                (tmp / "t3.json").string()),
                       "--target");

    // Bad input: one line, non-zero exit, no output.
    expectOneErrorLine(runCbrtf("query --kb " + kb + line + " --target nerve=1 --out " + (tmp / "t1.json").string()),
                       "unknown SOI 'nerve'");
    expectOneErrorLine(runCbrtf("query --kb " + kb + line + " --target bone=0.5 --out " + (tmp / "t2.json").string()), "sum");
    expectOneErrorLine(runCbrtf("query --kb " + kb + line + " --style fancy --out " + (tmp / "t4.json").string()),
                       "unknown tent style 'fancy' (readable, paper) (--style)");
    EXPECT_FALSE(fs::exists(tmp / "t4.json"));
    EXPECT_FALSE(fs::exists(tmp / "t1.json"));
    EXPECT_FALSE(fs::exists(tmp / "t2.json"));
    expectOneErrorLine(runCbrtf("query --kb " + kb + line + " --out " + tf), "exists");
    expectOneErrorLine(runCbrtf("render --volume " + ct + " --tf " + tf + " --elevation 120 --out " + (tmp / "e.png").string()),
                       "--elevation");
    expectOneErrorLine(runCbrtf("render --volume " + ct + " --tf " + tf + " --size 5 --out " + (tmp / "e.png").string()), "size");
    for (const char* coarse : {"0", "-2", "nan", "many"})
        expectOneErrorLine(runCbrtf("render --volume " + ct + " --tf " + tf + " --nearest-normals --coarse-voxel-pixels " +
                                    coarse + " --out " + (tmp / "e.png").string()),
                           "--coarse-voxel-pixels");
    std::ofstream(tmp / "bad.json") << "{\"format\": \"cbrtf-transfer-function\", \"version\": 1, \"components\": []}";
    expectOneErrorLine(runCbrtf("render --volume " + ct + " --tf " + (tmp / "bad.json").string() + " --out " + (tmp / "e.png").string()),
                       "bad.json");
    EXPECT_FALSE(fs::exists(tmp / "e.png"));
}

TEST(TfCli, Query2DDesignsRendersAndRefusesBadInput) {
    ScratchDir tmp;
    const QueryCase q0 = queryCase(tmp);
    ASSERT_FALSE(q0.kb.empty());
    const std::string &kb = q0.kb, &ct = q0.ct, &line = q0.line;
    const std::string tf = (tmp / "tf2d.json").string();
    const RunResult q = runCbrtf("query --kb " + kb + line + " --tf-2d --out " + tf);
    ASSERT_EQ(q.exitCode, 0) << q.err;
    const TransferFunction designed = readTransferFunctionJson(tf);
    ASSERT_TRUE(hasGradientDimension(designed)) << "the SOIs on this line differ in gradient";
    EXPECT_EQ(toLut(designed).gradientRows, kLutGradientRows);
    const std::string png = (tmp / "dvr2d.png").string();
    const RunResult r = runCbrtf("render --volume " + ct + " --tf " + tf + " --size 96 --out " + png);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_GT(fs::file_size(png), 1000u);

    // Bad input: one line, non-zero exit, nothing written.
    expectOneErrorLine(runCbrtf("query --kb " + kb + line + " --tf-2d --style paper --out " + (tmp / "p.json").string()),
                       "--tf-2d needs --style readable");
    EXPECT_FALSE(fs::exists(tmp / "p.json"));
    CtVolume slab(makeGeometry({32, 32, 1}, {1, 1, 1}), 40);
    writeVolume(slab, tmp / "slab.nii.gz");
    expectOneErrorLine(runCbrtf("render --volume " + (tmp / "slab.nii.gz").string() + " --tf " + tf + " --out " +
                                (tmp / "slab.png").string()),
                       "at least 2 along each axis are needed");
    EXPECT_FALSE(fs::exists(tmp / "slab.png"));
    std::ofstream(tmp / "negative.json") << "{\"format\": \"cbrtf-transfer-function\", \"version\": 1, \"components\": "
                                            "[{\"name\": \"a\", \"colour\": [1, 0, 0], \"gradientOpacity\": [[-3, 1], [10, 0.5]], "
                                            "\"points\": [{\"hu\": 0, \"opacity\": 0}, {\"hu\": 100, \"opacity\": 1}]}]}";
    expectOneErrorLine(runCbrtf("render --volume " + ct + " --tf " + (tmp / "negative.json").string() + " --out " +
                                (tmp / "n.png").string()),
                       "negative gradient");
    EXPECT_FALSE(fs::exists(tmp / "n.png"));
}

TEST(RenderPhantom, BoneAndSoftTissueByImageStatistics) {
    const PhantomCase p = generatePhantom(1, 0);
    const Camera view = makeCamera(p.ct.geom, {Projection::orthographic, 0, 0, 0, 1, 30, 128, 128});
    RenderOptions o;
    o.background = {0, 0, 40};
    auto render = [&](double lo, double mean, double hi) {
        TransferFunction tf;
        tf.components.push_back(tentComponent("x", {1, 1, 1}, lo, mean, hi, 0.5));
        return renderDvr(p.ct, toLut(tf), view, o);
    };
    const RgbImage bone = render(250, 700, 1500), soft = render(20, 60, 100);
    auto covered = [&](const RgbImage& im, int x0, int x1) {
        int n = 0;
        for (int y = 0; y < im.height; ++y)
            for (int x = x0; x < x1; ++x) n += !std::equal(o.background.begin(), o.background.end(), im.pixel(x, y));
        return n;
    };
    const int boneAll = covered(bone, 0, 128), softAll = covered(soft, 0, 128);
    EXPECT_GT(boneAll, 500) << "the skeleton shows";
    EXPECT_GT(softAll, boneAll) << "soft tissue covers more of the view than bone";
    for (const RgbImage* im : {&bone, &soft}) {
        EXPECT_TRUE(std::equal(o.background.begin(), o.background.end(), im->pixel(0, 0))) << "corners lie outside the body";
        EXPECT_TRUE(std::equal(o.background.begin(), o.background.end(), im->pixel(127, 127)));
    }
    // The spine runs through every axial level of the scan, in the middle of the view.
    const int top = bone.height * 3 / 10, bottom = bone.height * 7 / 10;
    int spineRows = 0;
    for (int y = top; y < bottom; ++y) {
        bool hit = false;
        for (int x = 56; x < 72; ++x) hit |= !std::equal(o.background.begin(), o.background.end(), bone.pixel(x, y));
        spineRows += hit;
    }
    EXPECT_GT(spineRows, (bottom - top) * 8 / 10);
    // Ribs and pelvis on both sides: the halves hold comparable amounts of bone.
    const double ratio = double(covered(bone, 0, 64)) / std::max(1, covered(bone, 64, 128));
    EXPECT_GT(ratio, 0.6);
    EXPECT_LT(ratio, 1.6);
}

// Issue 16's target where it arises: an organ and vessels over the same intensities, the
// organ's voxels flat inside, the vessels (rods two voxels thick, in fat) steep throughout.
// A 1D TF gives every intensity to one of them (the artery, with the larger target), so the
// organ stays below half of its target; the 2D TF, its gradient fits from each label's
// voxels, reaches at least half of it in the same view.
TEST(TfOptimise2D, ReachesHalfTheTargetWhere1DCannot) {
    const Geometry g = makeGeometry({40, 40, 40}, {1, 1, 1});
    CtVolume ct = rampVolume(g, {0, 0, 0}, -100);
    LabelVolume labels;
    labels.geom = g;
    labels.voxels.assign(ct.voxels.size(), 0);
    const std::uint8_t organ = 4, vessel = 2;
    for (int z = 4; z < 36; ++z)
        for (int y = 4; y < 36; ++y)
            for (int x = 0; x < 40; ++x) {
                const bool inOrgan = x >= 4 && x < 18;
                const bool inRod = x >= 22 && x < 36 && (x - 22) % 5 < 2 && (y - 4) % 5 < 2;
                if (!inOrgan && !inRod) continue;
                const std::size_t i = (std::size_t(z) * 40 + std::size_t(y)) * 40 + std::size_t(x);
                ct.voxels[i] = 150;
                labels.voxels[i] = inOrgan ? organ : vessel;
            }
    const std::vector<Tent> tents{{organ, "liver", 90, 150, 210, TentSource::kb, 0},
                                  {vessel, "artery", 90, 150, 210, TentSource::kb, 0}};
    std::vector<double> all, perLabel[2];
    for (int z = 0; z < 40; ++z)
        for (int y = 0; y < 40; ++y)
            for (int x = 0; x < 40; ++x) {
                const double gradient = voxelGradient(ct, {x, y, z});
                const std::uint8_t l = labels.voxels[(std::size_t(z) * 40 + std::size_t(y)) * 40 + std::size_t(x)];
                all.push_back(gradient);
                if (l == organ || l == vessel) perLabel[l == vessel].push_back(gradient);
            }
    const std::vector<GradientFit> fits{fitGradients(perLabel[0], all), fitGradients(perLabel[1], all)};
    const TransferFunction flat = styledTentTf(tents, std::nullopt, TentStyle::readable);
    const TransferFunction twoD = styledTentTf(tents, std::nullopt, TentStyle::readable, fits);
    ASSERT_TRUE(hasGradientDimension(twoD));
    const Camera view = makeCamera(g, {Projection::orthographic, 0, 0, 0, 1, 30, 64, 64});
    const std::vector<double> targets{0.2, 0.8};
    const OptimiseResult r1 = optimiseVisibility(flat, targets, visibilitySharesFor(ct, flat, view, {}));
    const OptimiseResult r2 = optimiseVisibility(twoD, targets, visibilitySharesFor(ct, twoD, view, {}));
    std::size_t starved = 0;
    for (std::size_t m = 0; m < targets.size(); ++m) {
        if (r1.shares[m] >= targets[m] / 2) continue;
        ++starved;
        EXPECT_NE(r1.outcomes[m].reason.find("intensity range"), std::string::npos) << r1.outcomes[m].text();
        EXPECT_GE(r2.shares[m], targets[m] / 2) << "2D: " << r2.outcomes[m].text();
    }
    EXPECT_EQ(starved, 1u) << "1D gives every shared intensity to one SOI, so the other gets under half its target";
    for (std::size_t m = 0; m < targets.size(); ++m) EXPECT_GT(r2.shares[m], 0.05) << r2.outcomes[m].text();
}
