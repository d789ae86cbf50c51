// TF exchange formats: Slicer .vp and .vp.json and ParaView colour-map JSON. Round trips
// keep the lookup table and re-export byte for byte; files from elsewhere import as one
// component; malformed files are errors naming the file.
#include <cmath>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/paths.h"
#include "test_support.h"
#include "tf/tents.h"
#include "tf/tf_exchange.h"
#include "tf/tf_json.h"
#include "tf/transfer_function.h"

namespace fs = std::filesystem;
using namespace cbr;
using namespace cbr::test;

namespace {

// Overlapping tents with unequal apexes (crossings, owner changes), one at an integer
// crossing (a LUT entry), and a component non-zero at its ends (jumps from nothing).
TransferFunction richTf() {
    TransferFunction tf;
    tf.name = "rich";
    tf.components.push_back(tentComponent("bone", soiApexColour(3), 150, 400, 1200, 0.55));
    tf.components.push_back(tentComponent("liver", soiApexColour(5), 0, 100, 200));
    tf.components.push_back(tentComponent("kidney", soiApexColour(4), 100, 200, 300));
    tf.components.push_back(tentComponent("lung", soiApexColour(6), -923.7, -850.25, -601.1, 0.123456789));
    TfComponent ramp;
    ramp.name = "ramp";
    ramp.points = {{1300, 0.2, {0.5, 0.5, 0.5}}, {1400.5, 0.7, {1, 1, 0}}, {1500, 0.4, {0, 1, 1}}};
    ramp.apex = 1;
    tf.components.push_back(ramp);
    return tf;
}

// Colour under zero opacity draws nothing, and the exchange formats need not keep it.
void expectSameLut(const TransferLut& a, const TransferLut& b) {
    ASSERT_EQ(a.rgba.size(), b.rgba.size());
    for (std::size_t i = 0; i < a.rgba.size(); ++i) {
        ASSERT_NEAR(a.rgba[i][3], b.rgba[i][3], 1e-6) << "entry " << i << " opacity";
        if (a.rgba[i][3] == 0) continue;
        for (int k = 0; k < 3; ++k) ASSERT_NEAR(a.rgba[i][k], b.rgba[i][k], 1e-6) << "entry " << i << " channel " << k;
    }
}

void writeFile(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// Export, import, export again: the same bytes and the same lookup tables.
void roundTrip(const TransferFunction& tf, TfFormat format, const std::string& name) {
    ScratchDir dir;
    const fs::path first = dir / name, second = dir / ("again-" + name);
    exportTransferFunction(tf, first, format, false);
    const TransferFunction imported = importTransferFunction(first);
    if (format != TfFormat::cbrtf) {
        ASSERT_EQ(imported.components.size(), 1u);
        EXPECT_EQ(imported.components[0].name, "imported");
        EXPECT_EQ(imported.components[0].source, "import");
    }
    expectSameLut(toLut(tf), toLut(imported));
    expectSameLut(toLut(tf, -1000, 1600, 52001), toLut(imported, -1000, 1600, 52001));  // 0.05 HU apart
    exportTransferFunction(imported, second, format, false);
    EXPECT_EQ(readTextFile(first), readTextFile(second)) << tfFormatName(format);
    EXPECT_EQ(importTransferFunction(second).components, imported.components);
}

}  // namespace

TEST(TfExchange, SlicerVpRoundTrip) {
    roundTrip(richTf(), TfFormat::slicerVp, "tf.vp");
    TransferFunction one;
    one.components.push_back(tentComponent("liver", soiApexColour(5), 20, 60, 100));
    roundTrip(one, TfFormat::slicerVp, "one.vp");
}

TEST(TfExchange, SlicerVpJsonRoundTrip) { roundTrip(richTf(), TfFormat::slicerVpJson, "tf.vp.json"); }

TEST(TfExchange, ParaViewRoundTrip) { roundTrip(richTf(), TfFormat::paraview, "tf.json"); }

TEST(TfExchange, CbrtfFormatThroughTheSameDispatch) {
    ScratchDir dir;
    const TransferFunction tf = richTf();
    exportTransferFunction(tf, dir / "tf.json", TfFormat::cbrtf, false);
    EXPECT_EQ(importTransferFunction(dir / "tf.json"), tf) << "cbrtf's own file keeps the components";
    roundTrip(tf, TfFormat::cbrtf, "own.json");
}

TEST(TfExchange, RandomTentsRoundTripInEveryFormat) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0, 1);
    for (int trial = 0; trial < 60; ++trial) {
        TransferFunction tf;
        const int m = 1 + int(u(rng) * 6);
        for (int i = 0; i < m; ++i) {
            double low = -1000 + u(rng) * 2500, rise = 1 + u(rng) * 300, fall = 1 + u(rng) * 300;
            if (trial % 3 == 0) {  // integer tents: crossings land on lookup-table entries
                low = std::round(low);
                rise = std::round(rise);
                fall = std::round(fall);
            }
            const std::string name = std::string(1, char('a' + i));
            tf.components.push_back(tentComponent(name, soiApexColour(std::uint8_t(2 + i)), low,
                                                   low + rise, low + rise + fall, std::round(u(rng) * 100) / 100));
        }
        const TransferLut lut = toLut(tf);
        const std::string vp = toSlicerVp(tf), vpj = toSlicerVpJson(tf), pv = toParaViewJson(tf);
        const TransferFunction a = fromSlicerVp(vp, "vp"), b = fromSlicerVpJson(vpj, "vpj"), c = fromParaViewJson(pv, "pv");
        ASSERT_EQ(toSlicerVp(a), vp) << trial;
        ASSERT_EQ(toSlicerVpJson(b), vpj) << trial;
        ASSERT_EQ(toParaViewJson(c), pv) << trial;
        for (const TransferFunction* im : {&a, &b, &c}) expectSameLut(lut, toLut(*im));
    }
}

TEST(TfExchange, SlicerVpLayout) {
    TransferFunction tf;
    tf.components.push_back(tentComponent("liver", {1, 0.5, 0}, 20, 60, 100, 0.25, TentFeet::black));
    const std::string vp = toSlicerVp(tf);
    EXPECT_EQ(vp,
              "1\n1\n0.9\n0.1\n0.2\n10\n"
              "6 20 0 60 0.25 100 0\n"
              "4 0 1 255 1\n"
              "12 20 0 0 0 60 1 0.5 0 100 0 0 0\n");
    const std::string vpj = toSlicerVpJson(tf);
    EXPECT_TRUE(contains(vpj, std::string("\"@schema\": \"") + kSlicerVolumePropertySchema + "\"")) << vpj;
    EXPECT_TRUE(contains(vpj, "{\"x\": 60.0, \"y\": 0.25, \"midpoint\": 0.5, \"sharpness\": 0.0}")) << vpj;
    EXPECT_TRUE(contains(vpj, "{\"x\": 60.0, \"color\": [1.0, 0.5, 0.0], \"midpoint\": 0.5, \"sharpness\": 0.0}")) << vpj;
    EXPECT_TRUE(contains(vpj, "\"effectiveRange\": [20.0, 100.0]")) << vpj;
    const std::string pv = toParaViewJson(tf);
    EXPECT_TRUE(contains(pv, "\"ColorSpace\": \"RGB\"")) << pv;
    EXPECT_TRUE(contains(pv, "\"Name\": \"cbrtf\"")) << pv;
    EXPECT_TRUE(contains(pv, "\"Points\": [20.0, 0.0, 0.5, 0.0, 60.0, 0.25, 0.5, 0.0, 100.0, 0.0, 0.5, 0.0]")) << pv;
}

TEST(TfExchange, CrossingsBecomeJumpsOfOneDouble) {
    TransferFunction tf;
    tf.components.push_back(tentComponent("a", {1, 0, 0}, 0, 100, 200, kInitialApexOpacity, TentFeet::black));
    tf.components.push_back(tentComponent("b", {0, 0, 1}, 100, 200, 300, kInitialApexOpacity, TentFeet::black));
    const auto curve = unionCurve(tf);
    std::size_t at = 0;
    while (at < curve.size() && curve[at].hu != 150) ++at;
    ASSERT_LT(at + 1, curve.size());
    EXPECT_EQ(curve[at].value.colour, (Rgb{0.5, 0, 0})) << "the tie at the crossing goes to the first component";
    EXPECT_EQ(curve[at + 1].hu, std::nextafter(150.0, 1e9));
    EXPECT_EQ(curve[at + 1].value.colour, (Rgb{0, 0, 0.5}));
}

TEST(TfExchange, ImportsASlicerPreset) {
    ScratchDir dir;
    // The layout of Slicer's CT presets (values from its volume rendering documentation).
    const fs::path f = dir / "CT-Example.vp";
    writeFile(f,
              "1\n1\n0.9\n0.1\n0.2\n10\n"
              "14 -3024 0 -86.9767 0 45.3791 0.169643 139.919 0.589286 347.907 0.607143 1224.16 0.607143 3071 0.616071\n"
              "4 0 1 255 1\n"
              "28 -3024 0 0 0 -86.9767 0 0.25098 1 45.3791 1 0 0 139.919 1 0.894893 0.894893 347.907 1 1 0.25098 "
              "1224.16 1 1 1 3071 0.827451 0.658824 1\r\n");
    const TransferFunction tf = importTransferFunction(f);
    EXPECT_EQ(tf.name, "CT-Example");
    ASSERT_EQ(tf.components.size(), 1u);
    const TfComponent& c = tf.components[0];
    EXPECT_EQ(c.points.size(), 7u);
    EXPECT_EQ(c.points[3], (TfPoint{139.919, 0.589286, {1, 0.894893, 0.894893}}));
    EXPECT_EQ(c.apex, 6u);
    EXPECT_EQ(c.colour, (Rgb{0.827451, 0.658824, 1}));
    const TfValue mid = *evaluateComponent(c, (139.919 + 347.907) / 2);
    EXPECT_NEAR(mid.opacity, (0.589286 + 0.607143) / 2, 1e-12);
    EXPECT_NEAR(mid.colour[2], (0.894893 + 0.25098) / 2, 1e-12);
    EXPECT_EQ(evaluate(tf, 3072).component, -1) << "nothing beyond the file's last point";
    const auto curve = unionCurve(tf);
    EXPECT_EQ(curve.back().value, TfValue{}) << "export closes the curve with transparent black";
    EXPECT_EQ(curve[curve.size() - 2].hu, 3071);
}

TEST(TfExchange, ImportMergesSeparateOpacityAndColourPoints) {
    ScratchDir dir;
    const fs::path f = dir / "preset.json";
    writeFile(f, R"([{"ColorSpace": "Diverging", "Name": "Bone-ish", "NanColor": [1, 1, 0],
                     "Points": [0, 0, 0.5, 0, 100, 0.8, 0.5, 0, 200, 0, 0.5, 0],
                     "RGBPoints": [50, 1, 0, 0, 150, 0, 0, 1]}])");
    const TransferFunction tf = importTransferFunction(f);
    EXPECT_EQ(tf.name, "Bone-ish");
    const TfComponent& c = tf.components.at(0);
    ASSERT_EQ(c.points.size(), 5u);
    EXPECT_EQ(c.points[0], (TfPoint{0, 0, {1, 0, 0}})) << "colour clamped to its first point";
    EXPECT_EQ(c.points[1], (TfPoint{50, 0.4, {1, 0, 0}}));
    EXPECT_EQ(c.points[2], (TfPoint{100, 0.8, {0.5, 0, 0.5}}));
    EXPECT_EQ(c.points[3], (TfPoint{150, 0.4, {0, 0, 1}}));
    EXPECT_EQ(c.points[4], (TfPoint{200, 0, {0, 0, 1}}));
    EXPECT_EQ(c.apex, 2u);
}

TEST(TfExchange, FormatsByNameAndFile) {
    EXPECT_EQ(parseTfFormat("slicer-vp"), TfFormat::slicerVp);
    EXPECT_EQ(parseTfFormat("slicer-vp-json"), TfFormat::slicerVpJson);
    EXPECT_EQ(parseTfFormat("paraview"), TfFormat::paraview);
    EXPECT_EQ(parseTfFormat("cbrtf"), TfFormat::cbrtf);
    EXPECT_NE(errorOf([] { parseTfFormat("vtk"); }), "");
    EXPECT_EQ(tfFormatForPath("a/b.vp"), TfFormat::slicerVp);
    EXPECT_EQ(tfFormatForPath("b.TXT"), TfFormat::slicerVp);
    EXPECT_EQ(tfFormatForPath("b.vp.json"), TfFormat::slicerVpJson);
    EXPECT_EQ(tfFormatForPath("b.json"), TfFormat::cbrtf);
    EXPECT_EQ(detectTfFormat("b.json", "[{}]"), TfFormat::paraview);
    EXPECT_EQ(detectTfFormat("b.json", R"({"RGBPoints": []})"), TfFormat::paraview);
    EXPECT_EQ(detectTfFormat("b.json", R"({"volumeProperties": []})"), TfFormat::slicerVpJson);
    EXPECT_EQ(detectTfFormat("b.json", R"({"format": "cbrtf-transfer-function"})"), TfFormat::cbrtf);
    EXPECT_EQ(detectTfFormat("b.vp", "[]"), TfFormat::slicerVp);
}

TEST(TfExchange, ExportIsAtomicAndRefusesToOverwrite) {
    ScratchDir dir;
    const fs::path f = dir / "tf.vp";
    exportTransferFunction(richTf(), f, TfFormat::slicerVp, false);
    EXPECT_TRUE(contains(errorOf([&] { exportTransferFunction(richTf(), f, TfFormat::slicerVp, false); }),
                         "already exists"));
    exportTransferFunction(richTf(), f, TfFormat::slicerVp, true);
    EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
    EXPECT_NE(errorOf([&] { exportTransferFunction(richTf(), dir / "no" / "tf.vp", TfFormat::slicerVp, false); }), "");
    EXPECT_NE(errorOf([&] { exportTransferFunction(TransferFunction{}, dir / "e.vp", TfFormat::slicerVp, false); }), "");
    EXPECT_FALSE(fs::exists(dir / "e.vp"));
}

TEST(TfExchange, MalformedFilesAreErrorsNamingTheFile) {
    ScratchDir dir;
    const std::string vp = toSlicerVp(richTf()), vpj = toSlicerVpJson(richTf()), pv = toParaViewJson(richTf());
    auto errorFor = [&](const std::string& name, const std::string& text) {
        const fs::path f = dir / name;
        writeFile(f, text);
        const std::string e = errorOf([&] { importTransferFunction(f); });
        EXPECT_TRUE(contains(e, f.string())) << name << ": " << e;
        EXPECT_FALSE(contains(e, "\n")) << e;
        return e;
    };
    auto replaced = [](std::string s, const std::string& from, const std::string& to) {
        const auto at = s.find(from);
        EXPECT_NE(at, std::string::npos) << from;
        return s.replace(at, from.size(), to);
    };
    EXPECT_TRUE(contains(errorOf([&] { importTransferFunction(dir / "absent.vp"); }), "absent.vp"));

    // .vp
    EXPECT_TRUE(contains(errorFor("short.vp", "1\n1\n0.9\n"), "9 lines"));
    EXPECT_TRUE(contains(errorFor("count.vp", replaced(vp, "\n4 0 1 255 1\n", "\n6 0 1 255 1\n")), "count 6"));
    const std::string groups = "1\n1\n0.9\n0.1\n0.2\n10\n4 0 0 10 1\n4 0 1 255 1\n3 0 1 1\n";
    EXPECT_TRUE(contains(errorFor("groups.vp", groups), "groups of 4"));
    EXPECT_TRUE(contains(errorFor("word.vp", replaced(vp, "0.9\n", "diffuse\n")), "line 3"));
    EXPECT_TRUE(contains(errorFor("extra.vp", vp + "5\n"), "after line 9"));
    const std::string noOpacity = "1\n1\n0.9\n0.1\n0.2\n10\n0\n4 0 1 255 1\n4 0 0 0 0\n";
    EXPECT_TRUE(contains(errorFor("noopacity.vp", noOpacity), "no scalar opacity"));
    const std::string high = "1\n1\n0.9\n0.1\n0.2\n10\n4 0 0 10 1.5\n4 0 1 255 1\n4 0 1 1 1\n";
    EXPECT_TRUE(contains(errorFor("high.vp", high), "outside [0,1]"));

    // .vp.json
    EXPECT_TRUE(contains(errorFor("bad.vp.json", "{\"volumeProperties\": ["), "not valid JSON"));
    EXPECT_TRUE(contains(errorFor("none.vp.json", "{\"@schema\": \"x\"}"), "volumeProperties"));
    EXPECT_TRUE(contains(errorFor("empty.vp.json", "{\"volumeProperties\": []}"), "empty"));
    EXPECT_TRUE(contains(errorFor("nocomp.vp.json", "{\"volumeProperties\": [{\"components\": []}]}"), "empty"));
    EXPECT_TRUE(contains(errorFor("nox.vp.json", replaced(vpj, "\"x\"", "\"X\"")), "has no \"x\""));
    EXPECT_TRUE(contains(errorFor("color.vp.json", replaced(vpj, "\"color\": [0.0, 0.0, 0.0]", "\"color\": [0.0, 0.0]")),
                         "3 numbers"));
    EXPECT_TRUE(contains(errorFor("y.vp.json", replaced(vpj, "\"y\": 0.0", "\"y\": \"zero\"")), "must be a number"));
    EXPECT_TRUE(contains(errorFor("noscalar.vp.json", replaced(vpj, "\"scalarOpacity\"", "\"opacity\"")),
                         "scalarOpacity"));

    // ParaView
    EXPECT_TRUE(contains(errorFor("bad.json", "[{\"RGBPoints\": [0, 1, 1"), "not valid JSON"));
    EXPECT_TRUE(contains(errorFor("emptylist.json", "[]"), "empty"));
    EXPECT_TRUE(contains(errorFor("notobject.json", "[3]"), "must be an object"));
    EXPECT_TRUE(contains(errorFor("colouronly.json", "[{\"RGBPoints\": [0, 1, 1, 1, 10, 0, 0, 0]}]"), "colour-only"));
    EXPECT_TRUE(contains(errorFor("norgb.json", replaced(pv, "\"RGBPoints\"", "\"RGB\"")), "RGBPoints"));
    EXPECT_TRUE(contains(errorFor("count.json", "[{\"Points\": [0, 0, 0.5], \"RGBPoints\": [0, 1, 1, 1]}]"),
                         "groups of 4"));
    EXPECT_TRUE(contains(errorFor("text.json", "[{\"Points\": [0, \"a\", 0.5, 0], \"RGBPoints\": [0, 1, 1, 1]}]"),
                         "must be a number"));
    EXPECT_TRUE(contains(errorFor("single.json", "[{\"Points\": [5, 0.5, 0.5, 0], \"RGBPoints\": [5, 1, 1, 1]}]"),
                         "single HU"));
}
