// The visibility optimiser on a phantom, the quarter view, and the TF commands end to end.
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "core/paths.h"
#include "design/tf_design.h"
#include "phantom/phantom.h"
#include "render/quarter_view.h"
#include "render/raycaster.h"
#include "tf/optimise.h"
#include "tf/targets.h"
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

// Overlapping tents give each sample to the tent with the larger opacity: an SOI whose
// opacity is far below its rival's owns nothing, and no small step changes that. The
// restart from the initial opacities gets it out of that plateau.
TEST(TfOptimise, RestartsFromThePlateauOfAnSoiThatOwnsNoSamples) {
    TransferFunction tf = tentTransferFunction({{2, "artery", 100, 200, 300, TentSource::kb, 0},
                                                {4, "liver", 100, 200, 300, TentSource::kb, 0},
                                                {3, "kidney", 100, 200, 300, TentSource::kb, 0}});
    setApexOpacities(tf, {1e-4, 0.5, 0.5});
    const VisibilityShares ownership = [](const TransferFunction& t) {
        const std::vector<double> o = apexOpacities(t);
        const std::vector<double> raw = o[0] > o[1] ? std::vector<double>{o[0], 0, o[2]} : std::vector<double>{0, o[1], o[2]};
        const double sum = raw[0] + raw[1] + raw[2];
        return std::vector<double>{raw[0] / sum, raw[1] / sum, raw[2] / sum};
    };
    const std::vector<double> targets{0.8, 0.1, 0.1};
    OptimiseOptions once;
    once.restartAbove = 1e9;
    const OptimiseResult stuck = optimiseVisibility(tf, targets, ownership, once);
    EXPECT_FALSE(stuck.restarted);
    EXPECT_LT(stuck.shares[0], 0.01) << "without the restart the artery stays at no share";
    const OptimiseResult r = optimiseVisibility(tf, targets, ownership);
    EXPECT_TRUE(r.restarted);
    EXPECT_GT(r.shares[0], 0.7) << "the restart reaches the artery's target";
    EXPECT_LT(r.residual, stuck.residual);
    EXPECT_NE(r.stopReason.find("after a restart"), std::string::npos) << r.stopReason;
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
    ASSERT_EQ(runCbrtf("phantom --count 3 --seed 6 --quiet --out " + (tmp / "pop").string()).exitCode, 0);
    const std::string kb = (tmp / "kb.sqlite").string();
    ASSERT_EQ(runCbrtf("kb build --quiet --out " + kb + " " + (tmp / "pop").string()).exitCode, 0);
    ASSERT_EQ(runCbrtf("kb features --quiet --builtin --kb " + kb).exitCode, 0);
    const std::string ct = (tmp / "pop" / "phantom_001_ct.nii.gz").string();
    const Geometry g = readCtVolume(ct).geom;
    const Vec3 c = g.indexToPhysical({g.dims[0] / 2.0, g.dims[1] * 0.6, g.dims[2] / 2.0});
    const std::string y = std::to_string(c.y), z = std::to_string(c.z);
    const std::string line = " --volume " + ct + " --from -200," + y + "," + z + " --to 200," + y + "," + z;
    const std::string tf = (tmp / "tf.json").string();
    const RunResult q = runCbrtf("query --kb " + kb + line + " --out " + tf + " --report " + (tmp / "r.json").string());
    ASSERT_EQ(q.exitCode, 0) << q.err;
    EXPECT_NE(q.out.find("SOIs: "), std::string::npos);
    EXPECT_NE(q.out.find("residual "), std::string::npos) << q.out;
    std::ifstream report(tmp / "r.json");
    const std::string text((std::istreambuf_iterator<char>(report)), {});
    // The keys of the web API's /api/query (design/design_json.h), but for the pictures.
    const nlohmann::json j = nlohmann::json::parse(text);
    for (const char* key : {"tf_initial", "tf", "sample_labels", "shares", "shares_initial", "targets", "tents", "matches",
                            "soi_confidence", "far_from_kb", "residual", "stop"})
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
    EXPECT_FALSE(fs::exists(tmp / "t1.json"));
    EXPECT_FALSE(fs::exists(tmp / "t2.json"));
    expectOneErrorLine(runCbrtf("query --kb " + kb + line + " --out " + tf), "exists");
    expectOneErrorLine(runCbrtf("render --volume " + ct + " --tf " + tf + " --elevation 120 --out " + (tmp / "e.png").string()),
                       "--elevation");
    expectOneErrorLine(runCbrtf("render --volume " + ct + " --tf " + tf + " --size 5 --out " + (tmp / "e.png").string()), "size");
    std::ofstream(tmp / "bad.json") << "{\"format\": \"cbrtf-transfer-function\", \"version\": 1, \"components\": []}";
    expectOneErrorLine(runCbrtf("render --volume " + ct + " --tf " + (tmp / "bad.json").string() + " --out " + (tmp / "e.png").string()),
                       "bad.json");
    EXPECT_FALSE(fs::exists(tmp / "e.png"));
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
