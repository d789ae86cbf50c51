// The TF model (union rule, lookup table, validation, apex opacities), tents from labelled
// samples with the KB fallback, the cbrtf TF JSON file, and visibility targets.
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/paths.h"
#include "render/mpr.h"
#include "test_support.h"
#include "tf/ownership.h"
#include "tf/targets.h"
#include "tf/tents.h"
#include "tf/tf_json.h"
#include "tf/transfer_function.h"

namespace fs = std::filesystem;
using namespace cbr;
using namespace cbr::test;

namespace {

const Rgb kRed{1, 0, 0}, kBlue{0, 0, 1}, kGreen{0, 1, 0};

TransferFunction twoTents() {  // overlapping on [100, 200], crossing at 150
    TransferFunction tf;
    tf.components.push_back(tentComponent("a", kRed, 0, 100, 200, kInitialApexOpacity, TentFeet::black));
    tf.components.push_back(tentComponent("b", kBlue, 100, 200, 300, kInitialApexOpacity, TentFeet::black));
    return tf;
}

// The default table has one entry per HU from -1024.
std::size_t entryOf(double hu) { return std::size_t(hu + 1024); }

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

void writeFile(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

}  // namespace

// ---- model ----

TEST(TfModel, ApexColoursAreTheSlicePalette) {
    for (int label = 0; label < 20; ++label) {
        const Rgb c = soiApexColour(std::uint8_t(label));
        const auto s = soiColour(std::uint8_t(label));
        for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(c[k] * 255, double(s[k])) << "label " << label;
    }
}

TEST(TfModel, TentHasTheApexColourAndTheFeetItsStyleGives) {
    const TfComponent t = tentComponent("bone", kGreen, 200, 700, 1500);
    ASSERT_EQ(t.points.size(), 3u);
    EXPECT_EQ(t.points[0], (TfPoint{200, 0, kGreen})) << "coloured feet by default: the tent reads as one colour";
    EXPECT_EQ(t.points[1], (TfPoint{700, kInitialApexOpacity, kGreen}));
    EXPECT_EQ(t.points[2], (TfPoint{1500, 0, kGreen}));
    EXPECT_EQ(t.apex, 1u);
    const TfComponent paper = tentComponent("bone", kGreen, 200, 700, 1500, kInitialApexOpacity, TentFeet::black);
    EXPECT_EQ(paper.points[0], (TfPoint{200, 0, {0, 0, 0}})) << "the paper's black feet";
    EXPECT_EQ(paper.points[1], (TfPoint{700, kInitialApexOpacity, kGreen}));
    EXPECT_EQ(paper.points[2], (TfPoint{1500, 0, {0, 0, 0}}));
    EXPECT_NE(errorOf([] { tentComponent("x", kGreen, 10, 10, 20); }), "");
}

TEST(TfModel, LutAtTentPointsAndInBetween) {
    TransferFunction tf;
    tf.components.push_back(tentComponent("liver", {0.8, 0.4, 0.2}, 0, 100, 300, kInitialApexOpacity, TentFeet::black));
    const TransferLut lut = toLut(tf);
    ASSERT_EQ(lut.rgba.size(), 4096u);
    ASSERT_EQ(lut.component.size(), 4096u);
    EXPECT_FLOAT_EQ(lut.huMin, -1024);
    EXPECT_FLOAT_EQ(lut.huMax, 3071);
    auto rgba = [&](double hu) { return lut.rgba[entryOf(hu)]; };
    EXPECT_EQ(rgba(0), (std::array<float, 4>{0, 0, 0, 0}));
    EXPECT_EQ(lut.component[entryOf(0)], 0) << "a foot is inside the tent's range";
    EXPECT_EQ(rgba(100), (std::array<float, 4>{0.8f, 0.4f, 0.2f, 0.3f}));
    EXPECT_EQ(lut.component[entryOf(100)], 0);
    EXPECT_NEAR(rgba(50)[3], 0.15, 1e-7);
    EXPECT_NEAR(rgba(50)[0], 0.4, 1e-7) << "colour ramps from black at the foot";
    EXPECT_NEAR(rgba(200)[3], 0.15, 1e-7);
    EXPECT_NEAR(rgba(200)[1], 0.2, 1e-7);
    EXPECT_EQ(rgba(300)[3], 0);
    EXPECT_EQ(lut.component[entryOf(300)], 0);
    EXPECT_EQ(lut.component[entryOf(-1)], -1);
    EXPECT_EQ(lut.component[entryOf(301)], -1);
    EXPECT_EQ(rgba(301), (std::array<float, 4>{0, 0, 0, 0}));
    EXPECT_NEAR(lut.at(50.5f)[3], 0.1515, 1e-6) << "the table interpolates between entries";
}

TEST(TfModel, OverlappingTentsTakeTheMaximumAndItsOwner) {
    const TransferLut lut = toLut(twoTents());
    auto at = [&](double hu) { return lut.rgba[entryOf(hu)]; };
    auto owner = [&](double hu) { return lut.component[entryOf(hu)]; };
    EXPECT_EQ(owner(120), 0);
    EXPECT_NEAR(at(120)[3], 0.3 * 0.8, 1e-7) << "a: 0.24 beats b: 0.06";
    EXPECT_NEAR(at(120)[0], 0.8, 1e-7);
    EXPECT_EQ(at(120)[2], 0) << "the colour is the owner's alone";
    EXPECT_EQ(owner(149), 0);
    EXPECT_EQ(owner(151), 1);
    EXPECT_NEAR(at(151)[3], 0.3 * 0.51, 1e-7);
    EXPECT_NEAR(at(151)[2], 0.51, 1e-7);
    EXPECT_EQ(owner(150), 0) << "equal opacity at the crossing: the first component listed";
    EXPECT_NEAR(at(150)[0], 0.5, 1e-7);
    EXPECT_EQ(owner(100), 0) << "b's foot inside a";
    EXPECT_EQ(owner(200), 1) << "a's foot inside b";

    TransferFunction swapped = twoTents();
    std::swap(swapped.components[0], swapped.components[1]);
    const TransferLut s = toLut(swapped);
    EXPECT_EQ(s.component[entryOf(150)], 0) << "ties follow the listing order";
    EXPECT_NEAR(s.rgba[entryOf(150)][2], 0.5, 1e-7);

    TransferFunction feet;  // two tents touching at a shared foot
    feet.components.push_back(tentComponent("a", kRed, 0, 50, 100, kInitialApexOpacity, TentFeet::black));
    feet.components.push_back(tentComponent("b", kBlue, 100, 150, 200, kInitialApexOpacity, TentFeet::black));
    const TransferLut f = toLut(feet);
    EXPECT_EQ(f.component[entryOf(100)], 0);
    EXPECT_EQ(f.rgba[entryOf(100)][3], 0);

    TransferFunction nested;  // a small tent under a big one never owns
    nested.components.push_back(tentComponent("small", kRed, 40, 50, 60, 0.1));
    nested.components.push_back(tentComponent("big", kBlue, 0, 50, 100, 0.9));
    const TransferLut n = toLut(nested);
    for (int hu = 0; hu <= 100; ++hu) EXPECT_EQ(n.component[entryOf(hu)], 1) << hu;
}

TEST(TfModel, LutRangeAndSize) {
    const TransferLut lut = toLut(twoTents(), 0, 300, 301);
    ASSERT_EQ(lut.rgba.size(), 301u);
    EXPECT_NEAR(lut.rgba[120][3], 0.24, 1e-7);
    EXPECT_NE(errorOf([] { toLut(twoTents(), 0, 300, 1); }), "");
    EXPECT_NE(errorOf([] { toLut(twoTents(), 300, 0); }), "");
}

TEST(TfModel, ValidationNamesTheComponentAndTheReason) {
    auto reason = [](auto change) {
        TransferFunction tf = twoTents();
        change(tf);
        return errorOf([&] { validateTransferFunction(tf, "my.tf.json"); });
    };
    EXPECT_EQ(reason([](TransferFunction&) {}), "");
    const std::string none = reason([](TransferFunction& tf) { tf.components.clear(); });
    EXPECT_TRUE(contains(none, "no components")) << none;
    const std::string order = reason([](TransferFunction& tf) { tf.components[1].points[2].hu = 150; });
    EXPECT_TRUE(contains(order, "component 'b'") && contains(order, "increase")) << order;
    const std::string opacity = reason([](TransferFunction& tf) { tf.components[0].points[1].opacity = 1.5; });
    EXPECT_TRUE(contains(opacity, "component 'a'") && contains(opacity, "outside [0,1]")) << opacity;
    const std::string negative = reason([](TransferFunction& tf) { tf.components[0].points[1].opacity = -0.1; });
    EXPECT_TRUE(contains(negative, "outside [0,1]")) << negative;
    const std::string nan = reason([](TransferFunction& tf) { tf.components[1].points[0].hu = std::nan(""); });
    EXPECT_TRUE(contains(nan, "component 'b'") && contains(nan, "non-finite")) << nan;
    const std::string colour = reason([](TransferFunction& tf) { tf.components[0].colour = {1.2, 0, 0}; });
    EXPECT_TRUE(contains(colour, "component 'a'") && contains(colour, "colour")) << colour;
    const std::string pointColour = reason([](TransferFunction& tf) { tf.components[1].points[1].colour[2] = -0.5; });
    EXPECT_TRUE(contains(pointColour, "component 'b'") && contains(pointColour, "colour")) << pointColour;
    const std::string dup = reason([](TransferFunction& tf) { tf.components[1].name = "a"; });
    EXPECT_TRUE(contains(dup, "more than once")) << dup;
    const std::string unnamed = reason([](TransferFunction& tf) { tf.components[1].name.clear(); });
    EXPECT_TRUE(contains(unnamed, "component #2")) << unnamed;
    const std::string few = reason([](TransferFunction& tf) { tf.components[0].points.resize(1); });
    EXPECT_TRUE(contains(few, "at least 2")) << few;
    const std::string apex = reason([](TransferFunction& tf) { tf.components[0].apex = 3; });
    EXPECT_TRUE(contains(apex, "apex")) << apex;
    EXPECT_TRUE(contains(order, "(my.tf.json)")) << "the place is carried";
}

TEST(TfModel, SetApexOpacitiesChangesOnlyTheApexes) {
    TransferFunction tf = twoTents();
    const TransferFunction before = tf;
    EXPECT_EQ(apexOpacities(tf), (std::vector<double>{0.3, 0.3}));
    setApexOpacities(tf, {0.7, 0.05});
    EXPECT_EQ(apexOpacities(tf), (std::vector<double>{0.7, 0.05}));
    for (std::size_t m = 0; m < 2; ++m)
        for (std::size_t j = 0; j < 3; ++j) {
            TfPoint expected = before.components[m].points[j];
            if (j == 1) expected.opacity = m == 0 ? 0.7 : 0.05;
            EXPECT_EQ(tf.components[m].points[j], expected);
        }
    setApexOpacities(tf, {0.0, 0.2});
    setApexOpacities(tf, {0.4, 0.2});
    EXPECT_EQ(tf.components[0].points[1].opacity, 0.4) << "an apex at 0 stays the apex";
    EXPECT_NE(errorOf([&] { setApexOpacities(tf, {0.5}); }), "");
    EXPECT_NE(errorOf([&] { setApexOpacities(tf, {0.5, 1.2}); }), "");
    EXPECT_NE(errorOf([&] { setApexOpacities(tf, {std::nan(""), 0.1}); }), "");
}

TEST(TfModel, UnionCurveReproducesTheUnionEverywhere) {
    TransferFunction tf = twoTents();
    setApexOpacities(tf, {0.6, 0.25});
    tf.components.push_back(tentComponent("c", kGreen, 170, 260, 400, 0.5));
    TfComponent ramp;  // non-zero at both ends: the union jumps there
    ramp.name = "ramp";
    ramp.points = {{500, 0.2, {0.5, 0.5, 0.5}}, {600, 0.4, {1, 1, 0}}};
    tf.components.push_back(ramp);
    TfComponent clipped = tentComponent("clipped", kGreen, 700, 800, 900);  // coloured feet, owned in two parts
    clipped.owned = {{690, 760.5}, {820.25, 850}};
    tf.components.push_back(clipped);
    const auto curve = unionCurve(tf);
    TfComponent asOne;
    asOne.name = "curve";
    for (const auto& p : curve) asOne.points.push_back({p.hu, p.value.opacity, p.value.colour});
    EXPECT_EQ(curve.front().value, TfValue{}) << "transparent black at the ends";
    EXPECT_EQ(curve.back().value, TfValue{});
    for (std::size_t i = 1; i < curve.size(); ++i) ASSERT_LT(curve[i - 1].hu, curve[i].hu);
    for (double hu = -10; hu <= 920; hu += 0.125) {
        const TfValue u = evaluate(tf, hu).value;
        const TfValue c = evaluateComponent(asOne, hu).value_or(TfValue{});
        ASSERT_NEAR(u.opacity, c.opacity, 1e-9) << hu;
        if (u.opacity == 0) continue;  // colour under zero opacity draws nothing
        for (int k = 0; k < 3; ++k) ASSERT_NEAR(u.colour[k], c.colour[k], 1e-9) << hu;
    }
    EXPECT_GT(evaluate(tf, 760.5).value.opacity, 0);
    EXPECT_EQ(evaluate(tf, 761).component, -1) << "outside its owned intervals a component draws nothing";
}

// ---- tents ----

namespace {

// A query profile with hand-computable statistics (vocabulary defaults: artery 2, bone 3,
// kidney 4, liver 5, lung 6, spleen 7).
struct Profile {
    std::vector<float> hu;
    std::vector<std::uint8_t> labels;
    void add(std::uint8_t label, std::initializer_list<float> values) {
        for (const float v : values) {
            hu.push_back(v);
            labels.push_back(label);
        }
    }
};

Profile knownProfile() {
    Profile p;
    p.add(0, {-1000, -1000});
    p.add(5, {40, 42, 44, 46, 48, 50});
    p.add(1, {10, 20});
    p.add(5, {52, 54, 56, 58, 60, 400});  // liver, with one stray sample
    p.add(3, {700, 800, 900, 1000, 1100});  // bone: exactly the minimum count
    p.add(6, {-900, -880, -860, -840});     // lung: one sample short
    p.add(2, {300, 300, 300, 300, 300, 300});  // artery: all at one intensity
    return p;
}

const std::vector<SoiIntensityStats> kKb{{6, 1000, -950, -850, -700}, {5, 1000, 20, 60, 100}};

}  // namespace

TEST(TfTents, PercentilesInterpolateBetweenOrderStatistics) {
    EXPECT_DOUBLE_EQ(percentile({3, 1, 2}, 50), 2);
    EXPECT_DOUBLE_EQ(percentile({0, 10}, 2), 0.2);
    EXPECT_DOUBLE_EQ(percentile({0, 10}, 100), 10);
    EXPECT_DOUBLE_EQ(percentile({7}, 98), 7);
}

TEST(TfTents, FromTheQuerysLabelledSamples) {
    const Profile p = knownProfile();
    TentOptions paper;
    paper.widenSamples = 0;
    const auto tents = tentsFromLabelledSamples(p.hu, p.labels, {5, 3}, SoiVocabulary::defaults(), kKb, paper);
    ASSERT_EQ(tents.size(), 2u);
    const Tent& liver = tents[0];
    EXPECT_EQ(liver.name, "liver");
    EXPECT_EQ(liver.source, TentSource::query) << "12 samples: the query's own, despite KB stats";
    EXPECT_EQ(liver.samples, 12u);
    // Sorted: 40..60 step 2 (11 values), 400. p2: rank 0.22 -> 40.44; p98: rank 10.78 ->
    // 60 + 0.78 * 340 = 325.2; mean of the samples in [40.44, 325.2]: 42..60 -> 51.
    EXPECT_NEAR(liver.low, 40.44, 1e-9);
    EXPECT_NEAR(liver.high, 325.2, 1e-9);
    EXPECT_NEAR(liver.mean, 51, 1e-9);
    const Tent& bone = tents[1];
    EXPECT_EQ(bone.source, TentSource::query) << "5 samples is enough";
    // p2: rank 0.08 -> 708; p98: rank 3.92 -> 1092; mean of 800, 900, 1000.
    EXPECT_NEAR(bone.low, 708, 1e-9);
    EXPECT_NEAR(bone.high, 1092, 1e-9);
    EXPECT_NEAR(bone.mean, 900, 1e-9);
}

TEST(TfTents, FewSamplesFallBackToTheKb) {
    const Profile p = knownProfile();
    const auto tents = tentsFromLabelledSamples(p.hu, p.labels, {6}, SoiVocabulary::defaults(), kKb);
    ASSERT_EQ(tents.size(), 1u);
    EXPECT_EQ(tents[0].source, TentSource::kb);
    EXPECT_EQ(tents[0].samples, 4u);
    EXPECT_DOUBLE_EQ(tents[0].low, -950);
    EXPECT_DOUBLE_EQ(tents[0].mean, -850);
    EXPECT_DOUBLE_EQ(tents[0].high, -700);
    TentOptions fewer;
    fewer.minSamples = 4;
    EXPECT_EQ(tentsFromLabelledSamples(p.hu, p.labels, {6}, SoiVocabulary::defaults(), kKb, fewer)[0].source,
              TentSource::query);
}

TEST(TfTents, WithoutKbStatisticsTheQuerySamplesServe) {
    Profile p;
    p.add(7, {50, 60});  // spleen: 2 samples, no KB statistics
    const auto t = tentsFromLabelledSamples(p.hu, p.labels, {7}, SoiVocabulary::defaults(), kKb)[0];
    EXPECT_EQ(t.source, TentSource::query);
    EXPECT_NEAR(t.mean, 55, 1e-9);
    EXPECT_NEAR(t.low, 45, 1e-9) << "widened to the minimum half-width around the apex";
    EXPECT_NEAR(t.high, 65, 1e-9);
    const std::string e = errorOf([&] { tentsFromLabelledSamples(p.hu, p.labels, {4}, SoiVocabulary::defaults(), kKb); });
    EXPECT_TRUE(contains(e, "kidney")) << e;
}

TEST(TfTents, DegenerateTentsAreWidened) {
    const Profile p = knownProfile();
    const Tent t = tentsFromLabelledSamples(p.hu, p.labels, {2}, SoiVocabulary::defaults(), kKb)[0];
    EXPECT_EQ(t.source, TentSource::query);
    EXPECT_DOUBLE_EQ(t.mean, 300);
    EXPECT_DOUBLE_EQ(t.low, 290);
    EXPECT_DOUBLE_EQ(t.high, 310);
    const std::vector<SoiIntensityStats> flat{{6, 10, -800, -800, -800}};
    const Tent k = tentsFromLabelledSamples(p.hu, p.labels, {6}, SoiVocabulary::defaults(), flat)[0];
    EXPECT_EQ(k.source, TentSource::kb);
    EXPECT_DOUBLE_EQ(k.low, -810);
    EXPECT_DOUBLE_EQ(k.high, -790);
}

TEST(TfTents, BadInputIsAnError) {
    const Profile p = knownProfile();
    const auto vocab = SoiVocabulary::defaults();
    const std::vector<float> shorter(p.hu.begin(), p.hu.end() - 1);
    EXPECT_NE(errorOf([&] { tentsFromLabelledSamples(shorter, p.labels, {5}, vocab, kKb); }), "");
    EXPECT_NE(errorOf([&] { tentsFromLabelledSamples(p.hu, p.labels, {1}, vocab, kKb); }), "") << "'other' is no SOI";
    EXPECT_NE(errorOf([&] { tentsFromLabelledSamples(p.hu, p.labels, {9}, vocab, kKb); }), "");
    EXPECT_NE(errorOf([&] { tentsFromLabelledSamples(p.hu, p.labels, {5, 5}, vocab, kKb); }), "");
}

TEST(TfTents, KbStatisticsAreVoxelWeighted) {
    const std::vector<LabelIntensityStats> v1{{5, 100, 50, 5, 0, 200, 10, 50, 90}, {3, 0, 999, 0, 0, 0, 999, 999, 999}};
    const std::vector<LabelIntensityStats> v2{{3, 50, 800, 1, 0, 0, 300, 800, 1300}, {5, 300, 70, 5, 0, 200, 30, 70, 110}};
    const auto agg = poolIntensityStats({v1, v2});
    ASSERT_EQ(agg.size(), 2u) << "labels in increasing order; empty entries skipped";
    EXPECT_EQ(agg[0].label, 3);
    EXPECT_EQ(agg[0].voxels, 50u);
    EXPECT_DOUBLE_EQ(agg[0].mean, 800);
    EXPECT_EQ(agg[1].label, 5);
    EXPECT_EQ(agg[1].voxels, 400u);
    EXPECT_DOUBLE_EQ(agg[1].mean, 65);
    EXPECT_DOUBLE_EQ(agg[1].p02, 25);
    EXPECT_DOUBLE_EQ(agg[1].p98, 105);
}

TEST(TfTents, TentTransferFunctionUsesTheSlicePalette) {
    const Profile p = knownProfile();
    const auto tents = tentsFromLabelledSamples(p.hu, p.labels, {3, 5, 6}, SoiVocabulary::defaults(), kKb);
    const TransferFunction tf = tentTransferFunction(tents);
    ASSERT_EQ(tf.components.size(), 3u);
    EXPECT_EQ(tf.components[0].name, "bone");
    EXPECT_EQ(tf.components[0].colour, soiApexColour(3));
    EXPECT_EQ(tf.components[0].points[1].colour, soiApexColour(3));
    EXPECT_EQ(tf.components[0].points[1].opacity, 0.3);
    EXPECT_EQ(tf.components[0].source, "query");
    EXPECT_EQ(tf.components[2].source, "kb");
    EXPECT_NO_THROW(validateTransferFunction(tf));
}

// A bone grazed by the line (few samples of the cortex, narrow) widens towards the KB's
// bone; a liver crossed end to end (many samples as wide as the KB's) keeps its tent.
TEST(TfTents, FewOrNarrowSamplesWidenTowardsTheKb) {
    Profile p;
    p.add(3, {400, 410, 420, 430, 440, 450});
    for (int i = 0; i < 200; ++i) p.add(5, {float(20 + 80 * (i % 41) / 40.0)});
    const std::vector<SoiIntensityStats> kb{{3, 5000, 150, 500, 1200}, {5, 5000, 20, 60, 100}};
    const auto paper = [] { TentOptions o; o.widenSamples = 0; return o; }();
    const auto narrow = tentsFromLabelledSamples(p.hu, p.labels, {3, 5}, SoiVocabulary::defaults(), kb, paper);
    const auto wide = tentsFromLabelledSamples(p.hu, p.labels, {3, 5}, SoiVocabulary::defaults(), kb);
    EXPECT_NEAR(narrow[0].low, 401, 1e-9);
    EXPECT_NEAR(narrow[0].high, 449, 1e-9);
    // w = 6 / 26 * min(1, 48 / (0.5 * 1050)) = 0.0211: the feet move almost to the KB's.
    const double w = 6.0 / 26 * (48 / 525.0);
    EXPECT_NEAR(wide[0].low, w * 401 + (1 - w) * 150, 1e-9);
    EXPECT_NEAR(wide[0].high, w * 449 + (1 - w) * 1200, 1e-9);
    EXPECT_EQ(wide[0].mean, narrow[0].mean) << "the apex stays the query's";
    EXPECT_NEAR(wide[1].low, narrow[1].low, 0.5) << "many samples spread like the KB's keep their feet";
    EXPECT_NEAR(wide[1].high, narrow[1].high, 0.5);
    EXPECT_LE(wide[1].low, narrow[1].low);
    EXPECT_GE(wide[1].high, narrow[1].high) << "never narrowed";
}

TEST(TfTents, TheBodysOtherTissueHasATentToo) {
    const Profile p = knownProfile();  // two samples of `other` (label 1): too few, no KB stats
    EXPECT_FALSE(tissueTent(p.hu, p.labels, 1, "other", kKb).has_value());
    const std::vector<SoiIntensityStats> kb{{1, 9000, -120, 20, 80}};
    const auto t = tissueTent(p.hu, p.labels, 1, "other", kb);
    ASSERT_TRUE(t.has_value());
    EXPECT_EQ(t->source, TentSource::kb);
    EXPECT_EQ(t->low, -120);
}

// ---- overlap resolution ----

TEST(TfOwnership, TheLikelierSoiOwnsEachIntensity) {
    const Tent liver{5, "liver", 0, 100, 200, TentSource::query, 50};
    const Tent spleen{7, "spleen", 80, 120, 160, TentSource::query, 50};
    EXPECT_NEAR(tentDensity(liver, 100), 0.01, 1e-12) << "unit area: 2 / width at the apex";
    EXPECT_EQ(tentDensity(liver, 0), 0);
    const auto owned = resolveOwnership({liver, spleen});
    ASSERT_EQ(owned.size(), 2u);
    // The spleen's narrower triangle (peak 0.025) beats the liver's around 120; the liver keeps
    // both flanks. Crossings (0.5 HU grid): 0.025 (h - 80) / 40 = 0.01 h / 100 -> h = 95.24;
    // on the right 0.025 (160 - h) / 40 = 0.01 (200 - h) / 100 -> h = 152.38.
    ASSERT_EQ(owned[1].size(), 1u);
    EXPECT_NEAR(owned[1][0].lo, 95.24, 0.5);
    EXPECT_NEAR(owned[1][0].hi, 152.38, 0.5);
    ASSERT_EQ(owned[0].size(), 2u);
    EXPECT_NEAR(owned[0][0].lo, 0, 0.5);
    EXPECT_EQ(owned[0][0].hi, owned[1][0].lo) << "the boundary is shared, no gap";
    EXPECT_EQ(owned[0][1].lo, owned[1][0].hi);
    EXPECT_NEAR(owned[0][1].hi, 200, 0.5);

    // Applied to the TF, which SOI draws an intensity no longer follows the opacities.
    TransferFunction tf = tentTransferFunction({liver, spleen});
    applyOwnership(tf, owned);
    for (const auto& opacities : std::vector<std::vector<double>>{{1, 0.01}, {0.01, 1}}) {
        setApexOpacities(tf, opacities);
        EXPECT_EQ(evaluate(tf, 120).component, 1);
        EXPECT_EQ(evaluate(tf, 60).component, 0);
        EXPECT_EQ(evaluate(tf, 170).component, 0);
    }
    EXPECT_NO_THROW(validateTransferFunction(tf));

    // A rival that is no SOI takes the intensities it explains best and draws nothing there.
    const Tent wall{1, "other", -100, 20, 60, TentSource::kb, 0};
    const auto withWall = resolveOwnership({liver, spleen}, {wall});
    EXPECT_GT(withWall[0].front().lo, 5) << "the liver's foot is left to the body wall";
    TransferFunction clipped = tentTransferFunction({liver, spleen});
    applyOwnership(clipped, withWall);
    EXPECT_EQ(evaluate(clipped, 10).component, -1);

    // Alone, or an exact duplicate: no intervals (the whole range; the duplicate then falls
    // back to the union by the largest opacity).
    EXPECT_TRUE(resolveOwnership({liver})[0].empty());
    const auto twins = resolveOwnership({liver, liver});
    EXPECT_TRUE(twins[0].empty());
    EXPECT_TRUE(twins[1].empty());
    EXPECT_NE(errorOf([&] { resolveOwnership({liver}, {}, 0); }), "");
    EXPECT_NE(errorOf([&] { applyOwnership(tf, {{}}); }).find("1 entries for 2"), std::string::npos);
}

TEST(TfOwnership, OwnedIntervalsAreValidated) {
    TransferFunction tf;
    tf.components.push_back(tentComponent("liver", kRed, 0, 100, 200));
    tf.components[0].owned = {{50, 40}};
    EXPECT_NE(errorOf([&] { validateTransferFunction(tf); }).find("owned region 1"), std::string::npos);
    tf.components[0].owned = {{0, 50}, {50, 60}};
    EXPECT_NE(errorOf([&] { validateTransferFunction(tf); }).find("owned region 2"), std::string::npos);
    tf.components[0].owned = {{0, 50, 0, 10}, {40, 60, 5, 20}};  // gradient bands that overlap
    EXPECT_NE(errorOf([&] { validateTransferFunction(tf); }).find("owned region 2"), std::string::npos);
    tf.components[0].owned = {{0, 50, 10, 10}};
    EXPECT_NE(errorOf([&] { validateTransferFunction(tf); }).find("gradientLo < gradientHi"), std::string::npos);
    tf.components[0].owned = {{0, 50, 0, 10}, {60, 70, 0, 10}, {0, 200, 10, INFINITY}};
    EXPECT_NO_THROW(validateTransferFunction(tf));
    tf.components[0].owned = {{0, NAN}};
    EXPECT_NE(errorOf([&] { validateTransferFunction(tf); }), "");
}

// ---- JSON ----

TEST(TfJson, OwnedIntervalsRoundTrip) {
    TransferFunction tf = twoTents();
    tf.components[0].owned = {{0, 93.25}, {153.5, 200}};
    const TransferFunction back = parseTransferFunctionJson(formatTransferFunctionJson(tf), "test");
    EXPECT_EQ(back, tf);
    EXPECT_NE(errorOf([] {
                  parseTransferFunctionJson(R"({"format": "cbrtf-transfer-function", "version": 1, "components": [
                      {"name": "a", "colour": [1, 0, 0], "owned": [[1]],
                       "points": [{"hu": 0, "opacity": 0}, {"hu": 1, "opacity": 1}]}]})",
                                            "bad.json");
              }).find("owned[0] must be [lo, hi]"),
              std::string::npos);
}

TEST(TfJson, RoundTripIsExact) {
    ScratchDir dir;
    const Profile p = knownProfile();
    TransferFunction tf =
        tentTransferFunction(tentsFromLabelledSamples(p.hu, p.labels, {3, 5, 6}, SoiVocabulary::defaults(), kKb));
    tf.name = "query 7";
    setApexOpacities(tf, {0.123456789012345, 1.0 / 3, 0.9});
    const fs::path file = dir / "tf.json";
    writeTransferFunctionJson(tf, file, false);
    EXPECT_EQ(readTransferFunctionJson(file), tf);
    EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1) << "no temporary left";
    const std::string refused = errorOf([&] { writeTransferFunctionJson(tf, file, false); });
    EXPECT_TRUE(contains(refused, "already exists")) << refused;
    tf.name = "replaced";
    writeTransferFunctionJson(tf, file, true);
    EXPECT_EQ(readTransferFunctionJson(file).name, "replaced");
    const std::string text = readTextFile(file);
    EXPECT_TRUE(contains(text, "\"format\": \"cbrtf-transfer-function\"")) << text;
    EXPECT_TRUE(contains(text, "\"version\": 1")) << text;
}

TEST(TfJson, PointColoursDefaultToTheTentRamp) {
    const std::string text = R"({"format": "cbrtf-transfer-function", "version": 1, "components": [
        {"name": "bone", "colour": [1, 0.5, 0],
         "points": [{"hu": 200, "opacity": 0}, {"hu": 700, "opacity": 0.4}, {"hu": 900, "opacity": 0.2},
                    {"hu": 1500, "opacity": 0}]}]})";
    const TransferFunction tf = parseTransferFunctionJson(text, "inline");
    const TfComponent& c = tf.components.at(0);
    EXPECT_EQ(c.apex, 1u) << "the first point of largest opacity";
    EXPECT_EQ(c.points[0].colour, (Rgb{0, 0, 0}));
    EXPECT_EQ(c.points[1].colour, (Rgb{1, 0.5, 0}));
    EXPECT_EQ(c.points[2].colour, (Rgb{0.5, 0.25, 0}));
    EXPECT_EQ(c.source, "");
}

TEST(TfJson, BadFilesAreOneLineErrorsNamingTheFile) {
    ScratchDir dir;
    const std::string good = formatTransferFunctionJson(twoTents());
    auto errorFor = [&](const std::string& name, const std::string& text) {
        const fs::path f = dir / name;
        writeFile(f, text);
        const std::string e = errorOf([&] { readTransferFunctionJson(f); });
        EXPECT_TRUE(contains(e, f.string())) << e;
        EXPECT_FALSE(contains(e, "\n")) << e;
        return e;
    };
    auto edit = [&](const std::string& from, const std::string& to) {
        std::string s = good;
        const auto at = s.find(from);
        EXPECT_NE(at, std::string::npos) << from;
        return s.replace(at, from.size(), to);
    };
    writeFile(dir / "ok.json", good);
    EXPECT_EQ(readTransferFunctionJson(dir / "ok.json"), twoTents()) << "the edits below start from a good file";
    EXPECT_TRUE(contains(errorFor("malformed.json", "{\"format\": "), "not valid JSON"));
    EXPECT_TRUE(contains(errorFor("array.json", "[1, 2]"), "JSON object"));
    EXPECT_TRUE(contains(errorFor("noformat.json", edit("\"format\"", "\"fmt\"")), "\"format\""));
    EXPECT_TRUE(contains(errorFor("version.json", edit("\"version\": 1", "\"version\": 2")), "version 2"));
    EXPECT_TRUE(contains(errorFor("nocomponents.json", edit("\"components\"", "\"parts\"")), "components"));
    const std::string empty = R"({"format": "cbrtf-transfer-function", "version": 1, "components": []})";
    EXPECT_TRUE(contains(errorFor("empty.json", empty), "no components"));
    EXPECT_TRUE(contains(errorFor("type.json", edit("\"opacity\": 0.3", "\"opacity\": \"high\"")),
                         "components[0].points[1].opacity must be a number"));
    EXPECT_TRUE(contains(errorFor("nohu.json", edit("\"hu\": 100", "\"h\": 100")), "has no \"hu\""));
    EXPECT_TRUE(contains(errorFor("colour.json", edit("\"colour\": [1.0, 0.0, 0.0]", "\"colour\": [1.0, 0.0]")), "3 numbers"));
    EXPECT_TRUE(contains(errorFor("name.json", edit("\"name\": \"a\"", "\"name\": 7")), "must be a string"));
    const std::string order = errorFor("order.json", edit("\"hu\": 300", "\"hu\": 150"));
    EXPECT_TRUE(contains(order, "component 'b'") && contains(order, "increase")) << order;
    const std::string opacity = errorFor("opacity.json", edit("\"opacity\": 0.3", "\"opacity\": 1.5"));
    EXPECT_TRUE(contains(opacity, "component 'a'") && contains(opacity, "outside [0,1]")) << opacity;
    EXPECT_TRUE(contains(errorFor("apex.json", edit("\"apex\": 1", "\"apex\": -1")), "apex"));
    const std::string missing = errorOf([&] { readTransferFunctionJson(dir / "absent.json"); });
    EXPECT_TRUE(contains(missing, "not found") && contains(missing, "absent.json")) << missing;
}

// twoTents() with a gradient dimension: a fades at small gradients, and owns [0, 93.25] below
// 50 HU/mm and [10, 200] from 50 on; b owns its range at every gradient.
TransferFunction gradientTents() {
    TransferFunction tf = twoTents();
    tf.components[0].gradientOpacity = {{0, 0.1}, {30.5, 1}, {200, 0.25}};
    tf.components[0].owned = {{0, 93.25, 0, 50}, {10, 200, 50, INFINITY}};
    tf.components[1].owned = {{100, 300}};
    return tf;
}

TEST(TfJson, GradientDimensionRoundTrips) {
    const TransferFunction tf = gradientTents();
    ASSERT_NO_THROW(validateTransferFunction(tf));
    const std::string text = formatTransferFunctionJson(tf);
    EXPECT_TRUE(contains(text, "\"owned\": [[0.0, 93.25, 0.0, 50.0], [10.0, 200.0, 50.0, null]],")) << text;
    EXPECT_TRUE(contains(text, "\"gradientOpacity\": [[0.0, 0.1], [30.5, 1.0], [200.0, 0.25]]")) << text;
    EXPECT_TRUE(contains(text, "\"owned\": [[100.0, 300.0]]\n")) << "every gradient: [lo, hi], as in 1D; " << text;
    const TransferFunction back = parseTransferFunctionJson(text, "test");
    EXPECT_EQ(back, tf);
    EXPECT_EQ(formatTransferFunctionJson(back), text);
    EXPECT_EQ(back.components[0].owned[1].gradientHi, INFINITY) << "null is no bound";
    // Bounds that cover every gradient read as [lo, hi].
    const TransferFunction all = parseTransferFunctionJson(R"({"format": "cbrtf-transfer-function", "version": 1,
        "components": [{"name": "a", "colour": [1, 0, 0], "owned": [[0, 1, 0, null]],
                        "points": [{"hu": 0, "opacity": 0}, {"hu": 1, "opacity": 1}]}]})",
                                                           "all.json");
    EXPECT_FALSE(hasGradientDimension(all));
    EXPECT_TRUE(contains(formatTransferFunctionJson(all), "\"owned\": [[0.0, 1.0]]\n"));
}

TEST(TfJson, OneDimensionalFilesAreAsBeforeTheGradientDimension) {
    TransferFunction tf = twoTents();
    tf.name = "two tents";
    tf.components[0].owned = {{0, 93.25}, {153.5, 200}};
    tf.components[1].points[1].opacity = 0.5;
    EXPECT_EQ(formatTransferFunctionJson(tf), R"({
  "format": "cbrtf-transfer-function",
  "version": 1,
  "name": "two tents",
  "components": [
    {
      "name": "a",
      "colour": [1.0, 0.0, 0.0],
      "apex": 1,
      "points": [
        {"hu": 0.0, "opacity": 0.0, "colour": [0.0, 0.0, 0.0]},
        {"hu": 100.0, "opacity": 0.3, "colour": [1.0, 0.0, 0.0]},
        {"hu": 200.0, "opacity": 0.0, "colour": [0.0, 0.0, 0.0]}
      ],
      "owned": [[0.0, 93.25], [153.5, 200.0]]
    },
    {
      "name": "b",
      "colour": [0.0, 0.0, 1.0],
      "apex": 1,
      "points": [
        {"hu": 100.0, "opacity": 0.0, "colour": [0.0, 0.0, 0.0]},
        {"hu": 200.0, "opacity": 0.5, "colour": [0.0, 0.0, 1.0]},
        {"hu": 300.0, "opacity": 0.0, "colour": [0.0, 0.0, 0.0]}
      ]
    }
  ]
}
)");
}

TEST(TfJson, BadGradientDimensionsAreOneLineErrorsNamingThePath) {
    ScratchDir dir;
    const std::string good = formatTransferFunctionJson(gradientTents());
    auto errorFor = [&](const std::string& from, const std::string& to) {
        std::string text = good;
        const auto at = text.find(from);
        EXPECT_NE(at, std::string::npos) << from;
        const fs::path f = dir / "tf.json";
        writeFile(f, text.replace(at, from.size(), to));
        const std::string e = errorOf([&] { readTransferFunctionJson(f); });
        EXPECT_TRUE(contains(e, f.string())) << e;
        EXPECT_FALSE(contains(e, "\n")) << e;
        return e;
    };
    // Gradient opacity: the points' values...
    std::string e = errorFor("[30.5, 1.0]", "[300.5, 1.0]");
    EXPECT_TRUE(contains(e, "component 'a': gradient opacity point 3 (gradient 200) does not follow point 2")) << e;
    e = errorFor("[[0.0, 0.1]", "[[-1.0, 0.1]");
    EXPECT_TRUE(contains(e, "component 'a': gradient opacity point 1 has a negative gradient magnitude (-1)")) << e;
    e = errorFor("[200.0, 0.25]", "[200.0, 1.25]");
    EXPECT_TRUE(contains(e, "gradient opacity point 3 has opacity 1.25, outside [0,1]")) << e;
    // ... and their shape.
    e = errorFor("[200.0, 0.25]", "[200.0, \"low\"]");
    EXPECT_TRUE(contains(e, "components[0].gradientOpacity[2][1] must be a number")) << e;
    e = errorFor("[30.5, 1.0]", "[30.5]");
    EXPECT_TRUE(contains(e, "components[0].gradientOpacity[1] must be [gradient, opacity]")) << e;
    e = errorFor("\"gradientOpacity\": [[0.0, 0.1], [30.5, 1.0], [200.0, 0.25]]", "\"gradientOpacity\": 0.5");
    EXPECT_TRUE(contains(e, "components[0].gradientOpacity must be an array of [gradient, opacity] points")) << e;
    // Owned regions: malformed entries...
    e = errorFor("[10.0, 200.0, 50.0, null]", "[10.0, 200.0, 50.0]");
    EXPECT_TRUE(contains(e, "components[0].owned[1] must be [lo, hi] or [lo, hi, gradientLo, gradientHi]")) << e;
    e = errorFor("[10.0, 200.0, 50.0, null]", "[10.0, 200.0, 50.0, \"inf\"]");
    EXPECT_TRUE(contains(e, "components[0].owned[1][3] must be a number or null (no bound)")) << e;
    e = errorFor("[10.0, 200.0, 50.0, null]", "[10.0, 200.0, null, null]");
    EXPECT_TRUE(contains(e, "components[0].owned[1][2] must be a number")) << e;
    e = errorFor("\"owned\": [[100.0, 300.0]]", "\"owned\": [100.0, 300.0]");
    EXPECT_TRUE(contains(e, "components[1].owned[0] must be [lo, hi]")) << e;
    e = errorFor("\"owned\": [[100.0, 300.0]]", "\"owned\": {}");
    EXPECT_TRUE(contains(e, "components[1].owned must be an array")) << e;
    // ... and bands that are not.
    e = errorFor("[0.0, 93.25, 0.0, 50.0]", "[0.0, 93.25, 60.0, 50.0]");
    EXPECT_TRUE(contains(e, "component 'a': owned region 1 needs 0 <= gradientLo < gradientHi")) << e;
    e = errorFor("[0.0, 93.25, 0.0, 50.0]", "[0.0, 93.25, -1.0, 50.0]");
    EXPECT_TRUE(contains(e, "owned region 1 needs 0 <= gradientLo")) << e;
    e = errorFor("[0.0, 93.25, 0.0, 50.0]", "[0.0, 93.25, 0.0, 70.0]");
    EXPECT_TRUE(contains(e, "component 'a': owned region 2 must follow the one before")) << e;
}

// ---- targets ----

TEST(TfTargets, UniformByDefault) {
    TransferFunction tf = twoTents();
    tf.components.push_back(tentComponent("c", kGreen, 400, 500, 600));
    EXPECT_EQ(uniformTargets(tf), (std::vector<double>(3, 1.0 / 3)));
    EXPECT_EQ(parseTargets("", tf), uniformTargets(tf));
    EXPECT_EQ(parseTargets("  ", tf), uniformTargets(tf));
}

TEST(TfTargets, NamedTargetsAndZeroForTheRest) {
    TransferFunction tf;
    tf.components.push_back(tentComponent("bone", kRed, 200, 700, 1500));
    tf.components.push_back(tentComponent("liver", kBlue, 20, 60, 100));
    tf.components.push_back(tentComponent("lung", kGreen, -950, -850, -700));
    EXPECT_EQ(parseTargets("bone=0.7,lung=0.3", tf), (std::vector<double>{0.7, 0, 0.3}));
    EXPECT_EQ(parseTargets(" lung = 0.3 , bone=0.7 ", tf), (std::vector<double>{0.7, 0, 0.3}));
    EXPECT_EQ(parseTargets("liver=1", tf), (std::vector<double>{0, 1, 0}));
    EXPECT_NO_THROW(parseTargets("bone=0.7,lung=0.3000009", tf)) << "within the 1e-6 tolerance";
    auto reason = [&](const std::string& spec) {
        const std::string e = errorOf([&] { parseTargets(spec, tf); });
        EXPECT_TRUE(contains(e, "(targets)")) << e;
        return e;
    };
    EXPECT_TRUE(contains(reason("bone=0.7,lnug=0.3"), "unknown SOI 'lnug'"));
    EXPECT_TRUE(contains(reason("bone0.7,lung=0.3"), "name=value"));
    EXPECT_TRUE(contains(reason("bone=abc,lung=0.3"), "not a number"));
    EXPECT_TRUE(contains(reason("bone=0.7x,lung=0.3"), "not a number"));
    EXPECT_TRUE(contains(reason("bone=,lung=1"), "not a number"));
    EXPECT_TRUE(contains(reason("=0.7,lung=0.3"), "no SOI name"));
    EXPECT_TRUE(contains(reason("bone=1.3,lung=-0.3"), "negative"));
    EXPECT_TRUE(contains(reason("bone=0.6,lung=0.3"), "sum to"));
    EXPECT_TRUE(contains(reason("bone=0.7,lung=0.300002"), "sum to"));
    EXPECT_TRUE(contains(reason("bone=0.5,bone=0.5"), "more than one"));
    EXPECT_TRUE(contains(reason("bone=0.7,lung=0.3,"), "empty"));
    EXPECT_TRUE(contains(reason("bone=inf,lung=0"), "not a number"));
}

// ---- the gradient dimension (issue 16) ----

TEST(TfGradient, OpacityIsTheTentTimesTheGradientFactor) {
    TransferFunction tf;
    tf.components.push_back(tentComponent("vessel", kRed, 100, 200, 300, 0.8));
    tf.components[0].gradientOpacity = {{10, 0}, {30, 1}};
    const TfComponent& c = tf.components[0];
    EXPECT_DOUBLE_EQ(gradientFactor(c, 0), 0) << "held at its first value below its first point";
    EXPECT_DOUBLE_EQ(gradientFactor(c, 20), 0.5);
    EXPECT_DOUBLE_EQ(gradientFactor(c, 500), 1) << "held at its last value beyond its last point";
    EXPECT_DOUBLE_EQ(evaluateComponent(c, 200, 20)->opacity, 0.4);
    EXPECT_DOUBLE_EQ(evaluateComponent(c, 150, 25)->opacity, 0.4 * 0.75);
    EXPECT_DOUBLE_EQ(evaluate(tf, 200, 5).value.opacity, 0);
    EXPECT_EQ(evaluate(tf, 200, 5).component, 0) << "a factor of 0 is still the component's intensity";
    EXPECT_TRUE(hasGradientDimension(tf));
    EXPECT_FALSE(hasGradientDimension(projectTo1D(tf)));
    EXPECT_DOUBLE_EQ(evaluate(projectTo1D(tf), 200).value.opacity, 0.8) << "the 1D projection drops the factor";
}

TEST(TfGradient, OwnedRegionsSplitAnIntensityRangeByGradient) {
    // Parenchyma and the vessels inside it share 100..300 HU; the organ owns it at gradients
    // below 15 HU/mm, the vessels above.
    TransferFunction tf;
    tf.components.push_back(tentComponent("organ", kRed, 50, 150, 250, 0.3));
    tf.components.push_back(tentComponent("vessels", kBlue, 100, 200, 300, 0.2));
    tf.components[0].owned = {{50, 250, 0, 15}};
    tf.components[1].owned = {{100, 300, 15, INFINITY}};
    EXPECT_EQ(evaluate(tf, 180, 3).component, 0);
    EXPECT_EQ(evaluate(tf, 180, 40).component, 1) << "the vessels draw even where the organ's tent is higher";
    EXPECT_EQ(evaluate(tf, 80, 40).component, -1) << "outside the vessels' range nobody owns high gradients";
    EXPECT_EQ(evaluate(tf, 180, 15).component, 1) << "gradientHi is excluded, gradientLo included";

    // The LUT: 16 rows, each evaluated at its middle level's gradient, rows increasing.
    const TransferLut lut = toLut(tf);
    ASSERT_EQ(lut.gradientRows, kLutGradientRows);
    ASSERT_EQ(lut.rgba.size(), 4096 * kLutGradientRows);
    EXPECT_EQ(lut.huBins(), 4096u);
    for (std::size_t r = 0; r < lut.gradientRows; ++r) {
        const double g = lutRowGradient(r, lut.gradientRows);
        EXPECT_GE(g, lutRowStart(r, lut.gradientRows));
        if (r + 1 < lut.gradientRows) {
            EXPECT_LT(g, lutRowStart(r + 1, lut.gradientRows));
        }
        EXPECT_EQ(lut.rowStart(gradientLevel(g)), r * 4096) << "row " << r << "'s own gradient falls in it";
        EXPECT_EQ(lut.component[r * 4096 + entryOf(180)], g < 15 ? 0 : 1) << "row " << r;
    }
    EXPECT_EQ(lut.rowStart(0), 0u);
    EXPECT_EQ(lut.rowStart(255), 15u * 4096);
    EXPECT_EQ(toLut(projectTo1D(tf)).gradientRows, 1u);
    EXPECT_THROW(toLut(tf, -1024, 3071, 8192), Error) << "8192 x 16 entries do not fit 16-bit bins";

    // The 1D projection: each component's regions merged over gradients; the larger opacity
    // then settles the shared range.
    const TransferFunction flat = projectTo1D(tf);
    EXPECT_EQ(flat.components[0].owned, (std::vector<OwnedRegion>{{50, 250}}));
    EXPECT_EQ(evaluate(flat, 120, 40).component, 0);
}

TEST(TfGradient, LevelsFollowASquareRootScale) {
    EXPECT_EQ(gradientLevel(0), 0);
    EXPECT_EQ(gradientLevel(NAN), 0);
    EXPECT_EQ(gradientLevel(kGradientAtTopLevel), 255);
    EXPECT_EQ(gradientLevel(1e9), 255);
    EXPECT_EQ(gradientLevel(kGradientAtTopLevel / 4), 128) << "255 / 2 rounds up";
    for (int l = 0; l < 256; ++l) EXPECT_EQ(gradientLevel(levelGradient(l)), l);
    for (int l = 1; l < 256; ++l) {
        EXPECT_EQ(gradientLevel(levelGradient(l - 0.5) * 1.000001), l) << "level " << l << " starts at its lower edge";
        EXPECT_EQ(gradientLevel(levelGradient(l - 0.5) * 0.999999), l - 1);
    }
}

TEST(TfGradient, BadGradientOpacityIsRefusedNamingTheComponent) {
    TransferFunction tf;
    tf.components.push_back(tentComponent("bone", kRed, 200, 700, 1500));
    auto reason = [&](std::vector<GradientOpacityPoint> g) {
        tf.components[0].gradientOpacity = std::move(g);
        return errorOf([&] { validateTransferFunction(tf, "tf.json"); });
    };
    EXPECT_TRUE(contains(reason({{-5, 1}, {10, 1}}), "negative gradient"));
    EXPECT_TRUE(contains(reason({{0, 1}, {20, 1}, {10, 0}}), "gradients must increase strictly"));
    EXPECT_TRUE(contains(reason({{0, 1}, {20, 1}, {20, 0}}), "point 3"));
    EXPECT_TRUE(contains(reason({{0, 1.5}}), "outside [0,1]"));
    EXPECT_TRUE(contains(reason({{0, -0.1}}), "outside [0,1]"));
    EXPECT_TRUE(contains(reason({{INFINITY, 1}}), "non-finite"));
    EXPECT_EQ(reason({{0, 1}, {10, 0}}), "");
    EXPECT_TRUE(contains(reason({{-5, 1}}), "component 'bone'"));
    EXPECT_TRUE(contains(reason({{-5, 1}}), "tf.json"));
    EXPECT_THROW(toLut(tf), Error) << "a bad TF gives no lookup table";
}

TEST(TfOwnership2D, GradientFitsAreSmoothAndShrunkTowardsTheLine) {
    const std::vector<double> flat(100, 4.0), line = {0.5, 2, 4, 8, 30, 120, 400, 4, 4, 6};
    const GradientFit own = fitGradients(flat, line, 20);
    const GradientFit pooled = fitGradients({}, line, 20);
    const GradientFit alone = fitGradients(flat, line, 0);
    EXPECT_NEAR(alone.mean, std::log1p(4.0), 1e-12);
    EXPECT_DOUBLE_EQ(alone.spread, 0.25) << "a spread of 0 is raised to the floor";
    EXPECT_GT(pooled.spread, 1) << "the line's gradients spread widely";
    EXPECT_NEAR(own.mean, (100 * alone.mean + 20 * pooled.mean) / 120, 1e-12) << "100 samples against a prior of 20";
    const std::vector<double> p = gradientProfile(own);
    ASSERT_EQ(p.size(), kLutGradientRows);
    double sum = 0;
    for (double v : p) {
        sum += v;
        EXPECT_GT(v, 0);
    }
    EXPECT_NEAR(sum, 1, 1e-9);
    const std::size_t peak = std::size_t(std::max_element(p.begin(), p.end()) - p.begin());
    EXPECT_EQ(peak, std::size_t(gradientLevel(4.0)) * kLutGradientRows / 256) << "the mass peaks in 4 HU/mm's row";
    EXPECT_THROW(fitGradients(flat, line, -1), Error);
    EXPECT_THROW(gradientProfile(own, 0), Error);
}

TEST(TfOwnership2D, ShareAnIntensityRangeByGradient) {
    // Parenchyma (low gradients) and vessels (high) over the same 100..300 HU.
    const Tent organ{1, "organ", 50, 150, 250}, vessels{2, "vessels", 100, 200, 300};
    const std::vector<double> line = {1, 2, 3, 60, 90, 150, 2, 3, 80};
    const std::vector<double> organProfile = gradientProfile(fitGradients(std::vector<double>(60, 2.0), line));
    const std::vector<double> vesselProfile = gradientProfile(fitGradients(std::vector<double>(30, 100.0), line));
    TransferFunction tf = tentTransferFunction({organ, vessels});
    applyOwnership(tf, resolveOwnership2D({organ, vessels}, {organProfile, vesselProfile}));
    EXPECT_NO_THROW(validateTransferFunction(tf));
    EXPECT_TRUE(hasGradientDimension(tf));
    EXPECT_EQ(evaluate(tf, 180, 2).component, 0) << "organ-like gradients: the organ";
    EXPECT_EQ(evaluate(tf, 180, 100).component, 1) << "vessel-like gradients: the vessels";
    EXPECT_EQ(evaluate(tf, 120, 2).component, 0);
    EXPECT_EQ(evaluate(tf, 270, 2).component, 1) << "beyond the organ's tent the vessels own every gradient";

    // With the same profile for both, 2D resolution is the 1D one.
    TransferFunction same = tentTransferFunction({organ, vessels}), oneD = same;
    applyOwnership(same, resolveOwnership2D({organ, vessels}, {organProfile, organProfile}));
    applyOwnership(oneD, resolveOwnership({organ, vessels}));
    EXPECT_EQ(same, oneD);
    EXPECT_FALSE(hasGradientDimension(same));
    EXPECT_THROW(resolveOwnership2D({organ, vessels}, {organProfile}), Error) << "one profile per tent";
}
