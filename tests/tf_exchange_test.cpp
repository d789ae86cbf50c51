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

// richTf() with one gradient opacity on every component: Slicer's one curve holds it.
TransferFunction sharedGradientTf() {
    TransferFunction tf = richTf();
    for (TfComponent& c : tf.components) c.gradientOpacity = {{0, 0.2}, {40, 1}, {300.5, 0.5}};
    return tf;
}

// richTf() with a gradient opacity on liver alone: no one curve holds it.
TransferFunction differentGradientTf() {
    TransferFunction tf = richTf();
    tf.components[1].gradientOpacity = {{0, 0}, {100, 1}};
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

// ---- Slicer's presets file (presets.xml, MRML) -------------------------------------------

namespace {

// CT-AAA as Slicer ships it (presets.xml), and the same property as a .vp.
const char* const kAaaOpacity = "12 -3024 0 143.556 0 166.222 0.686275 214.389 0.696078 419.736 0.833333 3071 0.803922";
const char* const kAaaColour =
    "24 -3024 0 0 0 143.556 0.615686 0.356863 0.184314 166.222 0.882353 0.603922 0.290196 214.389 1 1 1 "
    "419.736 1 0.937033 0.954531 3071 0.827451 0.658824 1";

std::string volumeProperty(const std::string& name, const std::string& extra = {}) {
    return "  <VolumeProperty name=\"" + name + "\" gradientOpacity=\"4 0 1 255 1\" specularPower=\"10\" scalarOpacity=\"" +
           kAaaOpacity + "\" specular=\"0.2\" shade=\"1\" ambient=\"0.1\" colorTransfer=\"" + kAaaColour +
           "\" diffuse=\"0.9\" interpolation=\"1\" effectiveRange=\"143.556 419.736\"" + extra + "/>\n";
}

std::string mrml(const std::string& body) { return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<MRML>\n" + body + "</MRML>\n"; }

fs::path sharedPresets() {
    const fs::path p = fs::path(CBRTF_SHARED_DIR) / "data" / "slicer" / "presets.xml";
    std::error_code ec;
    return fs::is_regular_file(p, ec) ? p : fs::path();
}

#define REQUIRE_PRESETS()                                                                                     \
    do {                                                                                                      \
        if (sharedPresets().empty()) {                                                                        \
            if (::cbr::test::underCi()) FAIL() << CBRTF_SHARED_DIR "/data/slicer/presets.xml is missing under CI"; \
            GTEST_SKIP() << CBRTF_SHARED_DIR "/data/slicer/presets.xml is missing: skipping a test that needs it"; \
        }                                                                                                     \
    } while (0)

double opacityAt(const TransferFunction& tf, double hu) { return evaluate(tf, hu).value.opacity; }

}  // namespace

TEST(TfExchange, SlicersShippedPresetsAllImport) {
    REQUIRE_PRESETS();
    const auto presets = readSlicerPresets(sharedPresets());
    ASSERT_EQ(presets.size(), 31u);
    std::vector<std::string> names;
    int shaded = 0;
    for (const SlicerVolumeProperty& p : presets) {
        names.push_back(p.tf.name);
        EXPECT_NO_THROW(validateTransferFunction(p.tf, p.tf.name));
        EXPECT_TRUE(p.linearInterpolation) << p.tf.name;
        shaded += p.shading.shade;
    }
    EXPECT_EQ(shaded, 24);
    EXPECT_EQ(names.front(), "CT-AAA");
    EXPECT_EQ(names.back(), "uCT-Skull");
    std::sort(names.begin(), names.end());
    EXPECT_EQ(std::unique(names.begin(), names.end()), names.end()) << "preset names are unique";

    const auto byName = [&](const std::string& n) {
        return *std::find_if(presets.begin(), presets.end(), [&](const auto& p) { return p.tf.name == n; });
    };
    const SlicerVolumeProperty bones = byName("CT-Bones");
    EXPECT_EQ(bones.shading, (SlicerShading{true, 0.2, 1, 0, 1}));
    EXPECT_EQ(byName("MR-T2-Brain").shading, (SlicerShading{true, 0.3, 0.6, 0.5, 40}));
    EXPECT_FALSE(byName("CT-Soft-Tissue").shading.shade);
    EXPECT_EQ(byName("DTI-FA-Brain").effectiveRange, (std::array<double, 2>{0, 1}));
    EXPECT_FALSE(byName("uCT-Skull").effectiveRange) << "\"0 -1\" is Slicer's unset range";
    EXPECT_FALSE(byName("CT-X-ray").effectiveRange) << "Slicer ships \"-250.0.0 1550.0\"";
}

TEST(TfExchange, CtAaaFromThePresetsFile) {
    REQUIRE_PRESETS();
    const SlicerVolumeProperty aaa = importSlicerVolumeProperty(sharedPresets().string() + "#CT-AAA");
    EXPECT_EQ(aaa.tf.name, "CT-AAA");
    EXPECT_EQ(aaa.shading, (SlicerShading{true, 0.1, 0.9, 0.2, 10}));
    EXPECT_FALSE(hasGradientDimension(aaa.tf)) << "its gradient opacity is 1 everywhere";
    EXPECT_EQ(aaa.effectiveRange, (std::array<double, 2>{143.556, 419.736}));
    const TransferFunction& tf = aaa.tf;
    EXPECT_EQ(opacityAt(tf, -1000), 0) << "air";
    EXPECT_EQ(opacityAt(tf, 100), 0) << "soft tissue";
    EXPECT_EQ(opacityAt(tf, 143.556), 0);
    EXPECT_NEAR(opacityAt(tf, (166.222 + 214.389) / 2), (0.686275 + 0.696078) / 2, 1e-12) << "contrast-filled aorta";
    EXPECT_NEAR(opacityAt(tf, 1000), 0.833333 + (1000 - 419.736) / (3071 - 419.736) * (0.803922 - 0.833333), 1e-12);
    EXPECT_EQ(evaluate(tf, 214.389).value.colour, (Rgb{1, 1, 1}));
    EXPECT_EQ(importTransferFunction(sharedPresets().string() + "#CT-AAA"), tf);
}

TEST(TfExchange, APresetIsAVpInAnotherWrapper) {
    ScratchDir dir;
    writeFile(dir / "presets.xml", mrml(volumeProperty("CT-AAA")));
    writeFile(dir / "CT-AAA.vp", std::string("1\n1\n0.9\n0.1\n0.2\n10\n") + kAaaOpacity + "\n4 0 1 255 1\n" + kAaaColour + "\n");
    const SlicerVolumeProperty preset = importSlicerVolumeProperty(dir / "presets.xml");  // the only one: no name needed
    const SlicerVolumeProperty vp = importSlicerVolumeProperty(dir / "CT-AAA.vp");
    EXPECT_EQ(preset.tf, vp.tf);
    EXPECT_EQ(preset.shading, vp.shading);
    EXPECT_EQ(preset.effectiveRange, (std::array<double, 2>{143.556, 419.736}));
    EXPECT_FALSE(vp.effectiveRange);
    EXPECT_EQ(toSlicerVp(preset.tf), toSlicerVp(vp.tf));
}

TEST(TfExchange, PresetsByNameDetectionAndEntities) {
    ScratchDir dir;
    const std::string text = mrml(volumeProperty("A &amp; B") + "<!-- a comment -->\n" + volumeProperty("CT-Other"));
    writeFile(dir / "scene.mrml", text);  // detected by content
    EXPECT_EQ(detectTfFormat(dir / "scene.mrml", text), TfFormat::slicerPresets);
    EXPECT_EQ(detectTfFormat("p.xml", "{}"), TfFormat::slicerPresets);
    EXPECT_EQ(detectTfFormat("p.json", " \n<MRML/>"), TfFormat::slicerPresets);
    EXPECT_EQ(parseTfFormat("slicer-presets"), TfFormat::slicerPresets);
    EXPECT_EQ(importTransferFunction((dir / "scene.mrml").string() + "#A & B").name, "A & B");
    EXPECT_EQ(slicerPresetFromXml(text, "CT-Other", "x").tf.name, "CT-Other");
    // A presets file under a .vp name needs its format named (render's --tf-format).
    writeFile(dir / "presets.txt", text);
    EXPECT_EQ(importTransferFunction((dir / "presets.txt").string() + "#CT-Other", TfFormat::slicerPresets).name,
              "CT-Other");
    EXPECT_NE(errorOf([&] { importTransferFunction((dir / "presets.txt").string() + "#CT-Other"); }), "");
    // A file whose own name holds '#' is read whole.
    writeFile(dir / "odd#name.xml", mrml(volumeProperty("Only")));
    EXPECT_EQ(importTransferFunction(dir / "odd#name.xml").name, "Only");
    // A malformed effective range is Slicer's editor range, not the TF: unset, not an error.
    writeFile(dir / "range.xml", mrml(volumeProperty("R").replace(volumeProperty("R").find("143.556 419.736\""), 16,
                                                                 "-250.0.0 1550.0\"")));
    EXPECT_FALSE(importSlicerVolumeProperty(dir / "range.xml").effectiveRange);
}

TEST(TfExchange, MalformedPresetsAreErrorsNamingTheFile) {
    ScratchDir dir;
    const std::string good = volumeProperty("CT-Good");
    auto errorFor = [&](const std::string& name, const std::string& text, const std::string& preset = "") {
        const fs::path f = dir / name;
        writeFile(f, text);
        const std::string e = errorOf([&] { importTransferFunction(preset.empty() ? f : fs::path(f.string() + "#" + preset)); });
        EXPECT_TRUE(contains(e, f.string())) << name << ": " << e;
        EXPECT_FALSE(contains(e, "\n")) << e;
        return e;
    };
    auto with = [&](const std::string& attribute, const std::string& value) {
        std::string s = good;
        const auto at = s.find(" " + attribute + "=\"");
        EXPECT_NE(at, std::string::npos) << attribute;
        const auto from = at + attribute.size() + 3, to = s.find('"', from);
        return mrml(s.replace(from, to - from, value));
    };
    auto without = [&](const std::string& attribute) {
        std::string s = good;
        const auto at = s.find(" " + attribute + "=\"");
        return mrml(s.erase(at, s.find('"', at + attribute.size() + 3) + 1 - at));
    };

    EXPECT_TRUE(contains(errorFor("json.xml", "{\"volumeProperties\": []}"), "not well-formed XML"));
    EXPECT_TRUE(contains(errorFor("open.xml", "<MRML><VolumeProperty name=\"a\""), "not well-formed XML"));
    EXPECT_TRUE(contains(errorFor("empty.xml", ""), "not well-formed XML"));
    EXPECT_TRUE(contains(errorFor("svg.xml", "<svg><VolumeProperty/></svg>"), "not a 3D Slicer MRML file"));
    EXPECT_TRUE(contains(errorFor("none.xml", mrml("<Volume name=\"ct\"/>")), "no <VolumeProperty>"));
    EXPECT_TRUE(contains(errorFor("noname.xml", without("name")), "number 1 has no name"));
    EXPECT_TRUE(contains(errorFor("noshade.xml", without("shade")), "preset 'CT-Good' has no shade attribute"));
    EXPECT_TRUE(contains(errorFor("nocolour.xml", without("colorTransfer")), "has no colorTransfer"));
    EXPECT_TRUE(contains(errorFor("word.xml", with("scalarOpacity", "4 -3024 0 3071 zero")), "scalarOpacity: not a list"));
    EXPECT_TRUE(contains(errorFor("dots.xml", with("colorTransfer", "4 0 1 1.0.5 1")), "colorTransfer: not a list"));
    EXPECT_TRUE(contains(errorFor("count.xml", with("scalarOpacity", "6 -3024 0 3071 1")), "the count 6 does not match"));
    EXPECT_TRUE(contains(errorFor("groups.xml", with("colorTransfer", "6 0 1 1 1 10 1")), "groups of 4"));
    EXPECT_TRUE(contains(errorFor("gradcount.xml", with("gradientOpacity", "4 0 1 255")), "gradientOpacity: the count 4"));
    EXPECT_TRUE(contains(errorFor("gradempty.xml", with("gradientOpacity", "0")), "gradientOpacity has no points"));
    EXPECT_TRUE(contains(errorFor("gradhigh.xml", with("gradientOpacity", "4 0 1 255 2")), "opacity 2 outside [0,1]"));
    EXPECT_TRUE(contains(errorFor("gradorder.xml", with("gradientOpacity", "6 0 1 50 0.5 40 1")),
                         "preset 'CT-Good' gradientOpacity: point 3 (x 40) is below point 2 (x 50)"));
    EXPECT_TRUE(contains(errorFor("opacity.xml", with("scalarOpacity", "4 -3024 0 3071 1.5")),
                         "preset 'CT-Good': component 'imported'"));
    EXPECT_TRUE(contains(errorFor("inf.xml", with("scalarOpacity", "4 -3024 0 inf 1")), "non-finite"));
    EXPECT_TRUE(contains(errorFor("shade.xml", with("shade", "2")), "shade must be 0 or 1"));
    EXPECT_TRUE(contains(errorFor("interp.xml", with("interpolation", "2")), "0 (nearest) or 1 (linear)"));
    EXPECT_TRUE(contains(errorFor("ambient.xml", with("ambient", "1.5")), "ambient 1.5 is outside [0,1]"));
    EXPECT_TRUE(contains(errorFor("power.xml", with("specularPower", "200")), "outside [0,128]"));
    EXPECT_TRUE(contains(errorFor("two.xml", with("diffuse", "0.9 0.1")), "diffuse must hold one number"));

    const std::string several = mrml(volumeProperty("CT-AAA") + volumeProperty("CT-AAA2") + volumeProperty("MR-Default"));
    std::string e = errorFor("unknown.xml", several, "CT-Foo");
    EXPECT_TRUE(contains(e, "no preset named 'CT-Foo' among the file's 3 (CT-AAA, CT-AAA2, MR-Default)")) << e;
    e = errorFor("close.xml", several, "aaa");
    EXPECT_TRUE(contains(e, "(CT-AAA, CT-AAA2)")) << e;
    EXPECT_TRUE(contains(errorFor("choose.xml", several), "holds 3 presets; name one as <file>#<name>"));
    EXPECT_TRUE(contains(errorFor("twice.xml", mrml(good + good), "CT-Good"), "2 presets are named 'CT-Good'"));
    EXPECT_TRUE(contains(errorFor("emptyname.xml", several, "#"), "no preset named '#'"));
    EXPECT_TRUE(contains(errorOf([&] { importTransferFunction(dir.path() / "choose.xml#"); }), "no preset name after '#'"));
    // Only presets files hold presets; only .vp and presets files hold lighting.
    exportTransferFunction(richTf(), dir / "tf.vp", TfFormat::slicerVp, false);
    EXPECT_TRUE(contains(errorOf([&] { importTransferFunction((dir / "tf.vp").string() + "#CT-AAA"); }),
                         "only a Slicer presets file"));
    exportTransferFunction(richTf(), dir / "pv.json", TfFormat::paraview, false);
    EXPECT_TRUE(contains(errorOf([&] { importSlicerVolumeProperty(dir / "pv.json"); }), "this is a paraview file"));
    EXPECT_TRUE(contains(errorOf([&] { exportTransferFunction(richTf(), dir / "out.xml", TfFormat::slicerPresets, false); }),
                         "does not write Slicer presets"));
    EXPECT_FALSE(fs::exists(dir / "out.xml"));
}

TEST(TfExchange, VpLightingIsKeptAndChecked) {
    const std::string vp = "1\n0\n0.6\n0.3\n0.5\n40\n4 0 0 100 1\n6 0 1 50 0.5 255 1\n8 0 0 0 0 100 1 1 1\n";
    const SlicerVolumeProperty p = slicerVolumePropertyFromVp(vp, "x.vp");
    EXPECT_EQ(p.shading, (SlicerShading{false, 0.3, 0.6, 0.5, 40}));
    EXPECT_EQ(p.tf.components.at(0).gradientOpacity, (std::vector<GradientOpacityPoint>{{0, 1}, {50, 0.5}, {255, 1}}));
    EXPECT_TRUE(p.linearInterpolation);
    EXPECT_TRUE(contains(errorOf([&] { fromSlicerVp("0\n3" + vp.substr(3), "x.vp"); }), "line 2 (shading) must be 0 or 1"));
    EXPECT_TRUE(contains(errorOf([&] { fromSlicerVp("1\n1\n-0.1" + vp.substr(7), "x.vp"); }),
                         "line 3 (diffuse) -0.1 is outside [0,1]"));
}

TEST(TfExchange, CliListsAndUsesPresets) {
    ScratchDir dir;
    const fs::path file = dir / "presets.xml";
    writeFile(file, mrml(volumeProperty("CT-AAA") +
                         volumeProperty("CT-Flat").replace(volumeProperty("CT-Flat").find("143.556 419.736"), 15, "0 -1")));
    const RunResult list = runCbrtf("tf presets " + file.string());
    ASSERT_EQ(list.exitCode, 0) << list.err;
    EXPECT_EQ(list.out,
              "CT-AAA  effective range 143.556 .. 419.736  shade on ambient 0.1 diffuse 0.9 specular 0.2 power 10\n"
              "CT-Flat  effective range unset  shade on ambient 0.1 diffuse 0.9 specular 0.2 power 10\n");
    const RunResult exported = runCbrtf("tf export --tf '" + file.string() + "#CT-AAA' --out " + (dir / "aaa.vp").string());
    ASSERT_EQ(exported.exitCode, 0) << exported.err;
    expectSameLut(toLut(importTransferFunction(dir / "aaa.vp")), toLut(importTransferFunction(file.string() + "#CT-AAA")));

    expectOneErrorLine(runCbrtf("tf export --tf '" + file.string() + "#CT-Foo' --out " + (dir / "foo.vp").string()),
                       "no preset named 'CT-Foo'");
    EXPECT_FALSE(fs::exists(dir / "foo.vp"));
    expectOneErrorLine(runCbrtf("tf export --tf " + file.string() + " --out " + (dir / "any.vp").string()),
                       "holds 2 presets");
    EXPECT_FALSE(fs::exists(dir / "any.vp"));
    expectOneErrorLine(runCbrtf("tf export --tf " + (dir / "aaa.vp").string() + " --format slicer-presets --out " +
                                (dir / "p2.xml").string()),
                       "does not write Slicer presets");
    EXPECT_FALSE(fs::exists(dir / "p2.xml"));
    writeFile(dir / "bad.xml", "<MRML><VolumeProperty name=\"x\"/></MRML>");
    expectOneErrorLine(runCbrtf("tf presets " + (dir / "bad.xml").string()), "has no interpolation attribute");
    expectOneErrorLine(runCbrtf("tf presets " + (dir / "absent.xml").string()), "absent.xml");
}

// ---- the gradient dimension ----

TEST(TfExchange, SharedGradientOpacityRoundTripsThroughSlicer) {
    const TransferFunction tf = sharedGradientTf();
    EXPECT_TRUE(contains(toSlicerVp(tf), "\n6 0 0.2 40 1 300.5 0.5\n")) << toSlicerVp(tf);
    EXPECT_TRUE(contains(toSlicerVpJson(tf), "{\"x\": 300.5, \"y\": 0.5, \"midpoint\": 0.5, \"sharpness\": 0.0}"));
    const TransferLut lut = toLut(tf);
    ASSERT_EQ(lut.gradientRows, kLutGradientRows);
    const std::size_t bone = 400 + 1024;  // bone's apex, 0.55, alone there
    EXPECT_NEAR(lut.rgba[bone][3], 0.55 * gradientFactor(tf.components[0], lutRowGradient(0, kLutGradientRows)), 1e-6);
    EXPECT_LT(lut.rgba[bone][3], 0.55 * 0.3) << "the gradient opacity acts in the first row";
    for (const auto& [format, name] :
         {std::pair{TfFormat::slicerVp, "tf.vp"}, std::pair{TfFormat::slicerVpJson, "tf.vp.json"}}) {
        ScratchDir dir;
        EXPECT_EQ(exportTransferFunction(tf, dir / name, format, false), std::nullopt) << name;
        const TransferFunction imported = importTransferFunction(dir / name);
        ASSERT_EQ(imported.components.size(), 1u);
        EXPECT_EQ(imported.components[0].gradientOpacity, tf.components[0].gradientOpacity) << name;
        expectSameLut(lut, toLut(imported));
        expectSameLut(toLut(tf, -1000, 1600, 4001), toLut(imported, -1000, 1600, 4001));
        const fs::path again = dir / ("again-" + std::string(name));
        exportTransferFunction(imported, again, format, false);
        EXPECT_EQ(readTextFile(dir / name), readTextFile(again)) << name;
    }
}

TEST(TfExchange, ExportWarnsWhereTheGradientDimensionDoesNotFit) {
    for (const TfFormat f : {TfFormat::cbrtf, TfFormat::slicerVp, TfFormat::slicerVpJson, TfFormat::paraview})
        EXPECT_EQ(exportWarning(richTf(), f), std::nullopt) << "a 1D TF, " << tfFormatName(f);
    const TransferFunction shared = sharedGradientTf();
    for (const TfFormat f : {TfFormat::cbrtf, TfFormat::slicerVp, TfFormat::slicerVpJson})
        EXPECT_EQ(exportWarning(shared, f), std::nullopt) << tfFormatName(f);
    const auto paraview = exportWarning(shared, TfFormat::paraview);
    ASSERT_TRUE(paraview);
    EXPECT_TRUE(contains(*paraview, "ParaView's colour-map JSON has no gradient dimension")) << *paraview;
    EXPECT_EQ(toParaViewJson(shared), toParaViewJson(projectTo1D(shared)));

    TransferFunction banded = richTf();
    banded.components[2].owned = {{100, 300, 0, 50}};  // kidney, at small gradients only
    const std::vector<std::pair<TransferFunction, std::string>> unfit = {
        {differentGradientTf(), "components 'bone' and 'liver' have different gradient opacities"},
        {banded, "component 'kidney' owns intensities only over some gradients"}};
    for (const auto& [tf, why] : unfit) {
        for (const TfFormat f : {TfFormat::slicerVp, TfFormat::slicerVpJson, TfFormat::paraview}) {
            const auto w = exportWarning(tf, f);
            ASSERT_TRUE(w) << why << ", " << tfFormatName(f);
            EXPECT_TRUE(contains(*w, "the file holds the TF projected to 1D, with gradient opacity 1")) << *w;
            EXPECT_TRUE(f == TfFormat::paraview || contains(*w, why)) << *w;
            EXPECT_FALSE(contains(*w, "\n")) << *w;
        }
        EXPECT_EQ(exportWarning(tf, TfFormat::cbrtf), std::nullopt) << "cbrtf's own file holds it all";
        EXPECT_EQ(toSlicerVp(tf), toSlicerVp(projectTo1D(tf))) << why;
        EXPECT_EQ(toSlicerVpJson(tf), toSlicerVpJson(projectTo1D(tf))) << why;
        EXPECT_TRUE(contains(toSlicerVp(tf), "\n4 0 1 255 1\n")) << why;
    }
    ScratchDir dir;
    const TransferFunction differ = differentGradientTf();
    EXPECT_EQ(exportTransferFunction(differ, dir / "d.vp", TfFormat::slicerVp, false),
              exportWarning(differ, TfFormat::slicerVp));
    const TransferFunction imported = importTransferFunction(dir / "d.vp");
    EXPECT_FALSE(hasGradientDimension(imported));
    expectSameLut(toLut(projectTo1D(differ)), toLut(imported));
}

TEST(TfExchange, CliPrintsTheExportWarning) {
    ScratchDir dir;
    const TransferFunction differ = differentGradientTf();
    writeTransferFunctionJson(differ, dir / "2d.json", false);
    writeTransferFunctionJson(sharedGradientTf(), dir / "shared.json", false);
    const fs::path vp = dir / "2d.vp";
    const RunResult lossy = runCbrtf("tf export --tf " + (dir / "2d.json").string() + " --out " + vp.string());
    ASSERT_EQ(lossy.exitCode, 0) << lossy.err;
    EXPECT_EQ(lossy.err, "cbrtf: warning: " + *exportWarning(differ, TfFormat::slicerVp) + " (" + vp.string() + ")\n");
    EXPECT_EQ(readTextFile(vp), toSlicerVp(projectTo1D(differ)));
    const std::string keeps[] = {
        "--tf " + (dir / "2d.json").string() + " --format cbrtf --out " + (dir / "copy.json").string(),
        "--tf " + (dir / "shared.json").string() + " --out " + (dir / "shared.vp").string()};
    for (const std::string& args : keeps) {
        const RunResult kept = runCbrtf("tf export " + args);
        ASSERT_EQ(kept.exitCode, 0) << kept.err;
        EXPECT_EQ(kept.err, "") << args;
    }
    EXPECT_EQ(readTransferFunctionJson(dir / "copy.json"), differ);
}

TEST(TfExchange, SlicerGradientOpacityAsTheTfHoldsIt) {
    using Curve = std::vector<GradientOpacityPoint>;
    auto gradientOf = [](const std::string& line) {
        return fromSlicerVp("1\n1\n0.9\n0.1\n0.2\n10\n4 0 0 100 1\n" + line + "\n8 0 0 0 0 100 1 1 1\n", "x.vp")
            .components.at(0)
            .gradientOpacity;
    };
    EXPECT_EQ(gradientOf("4 0 1 255 1"), Curve{}) << "1 everywhere: no gradient dimension";
    EXPECT_EQ(gradientOf("2 7 1"), Curve{});
    EXPECT_EQ(gradientOf("6 0 1 50 0.5 255 1"), (Curve{{0, 1}, {50, 0.5}, {255, 1}}));
    EXPECT_EQ(gradientOf("2 7 0.25"), (Curve{{7, 0.25}})) << "one point: its value at every gradient";
    // Below gradient 0 nothing applies: the curve is cut at 0, evaluated there linearly.
    EXPECT_EQ(gradientOf("6 -10 0 10 1 20 0.5"), (Curve{{0, 0.5}, {10, 1}, {20, 0.5}}));
    EXPECT_EQ(gradientOf("6 -10 0.2 0 0.7 5 1"), (Curve{{0, 0.7}, {5, 1}}));
    EXPECT_EQ(gradientOf("4 -10 0 -5 0.25"), (Curve{{0, 0.25}})) << "the last value, held beyond";
    EXPECT_EQ(gradientOf("8 -10 0 -1 1 20 1 90 1"), Curve{}) << "US-Fetal's: 1 from 0 on";
    // An x equal to the one before moves to the next double; a smaller one is an error.
    EXPECT_EQ(gradientOf("6 0 1 0 0.5 100 1"), (Curve{{0, 1}, {std::nextafter(0.0, 1.0), 0.5}, {100, 1}}));
    const std::string e = errorOf([&] { gradientOf("6 0 1 50 0.5 40 1"); });
    EXPECT_TRUE(contains(e, "line 8 (gradient opacity): point 3 (x 40) is below point 2 (x 50)")) << e;
    EXPECT_TRUE(contains(e, "(x.vp)")) << e;
    EXPECT_TRUE(contains(errorOf([&] { gradientOf("4 0 1 50 1.5"); }), "opacity 1.5 outside [0,1]"));
    EXPECT_TRUE(contains(errorOf([&] { gradientOf("4 0 1 nan 1"); }), "non-finite"));
}

TEST(TfExchange, SlicerVpJsonGradientOpacity) {
    const TransferFunction tf = sharedGradientTf();
    const std::string vpj = toSlicerVpJson(tf);
    auto replaced = [](std::string s, const std::string& from, const std::string& to) {
        const auto at = s.find(from);
        EXPECT_NE(at, std::string::npos) << from;
        return s.replace(at, from.size(), to);
    };
    auto gradientOf = [](const std::string& text) {
        return fromSlicerVpJson(text, "x.vp.json").components.at(0).gradientOpacity;
    };
    EXPECT_EQ(gradientOf(vpj), tf.components[0].gradientOpacity);
    EXPECT_EQ(gradientOf(replaced(vpj, "\"disableGradientOpacity\": false", "\"disableGradientOpacity\": true")),
              std::vector<GradientOpacityPoint>{});
    EXPECT_EQ(gradientOf(replaced(vpj, "\"gradientOpacity\"", "\"unknown\"")), std::vector<GradientOpacityPoint>{})
        << "optional in Slicer's schema";
    EXPECT_EQ(gradientOf(replaced(vpj, "{\"x\": 0.0, \"y\": 0.2", "{\"x\": -40.0, \"y\": 0.2")),
              (std::vector<GradientOpacityPoint>{{0, std::lerp(0.2, 1.0, 0.5)}, {40, 1}, {300.5, 0.5}}))
        << "cut at 0, half way from -40 to 40";
    std::string e = errorOf([&] { gradientOf(replaced(vpj, "{\"x\": 40.0, \"y\": 1.0", "{\"x\": 500.0, \"y\": 1.0")); });
    EXPECT_TRUE(contains(e, "components[0].gradientOpacity: point 3 (x 300.5) is below point 2 (x 500)")) << e;
    e = errorOf([&] { gradientOf(replaced(vpj, "\"disableGradientOpacity\": false", "\"disableGradientOpacity\": 0")); });
    EXPECT_TRUE(contains(e, "disableGradientOpacity must be true or false")) << e;
    e = errorOf([&] { gradientOf(replaced(vpj, "{\"x\": 40.0, \"y\": 1.0", "{\"x\": 40.0, \"y\": 2")); });
    EXPECT_TRUE(contains(e, "gradientOpacity: opacity 2 outside [0,1]")) << e;
}

TEST(TfExchange, ShippedPresetsGradientOpacities) {
    REQUIRE_PRESETS();
    std::vector<std::string> withGradient;
    for (const SlicerVolumeProperty& p : readSlicerPresets(sharedPresets()))
        if (hasGradientDimension(p.tf)) withGradient.push_back(p.tf.name);
    EXPECT_EQ(withGradient, std::vector<std::string>{"uCT-Skull"}) << "the others' are 1 wherever they apply";
    const auto preset = [](const std::string& name) {
        return importTransferFunction(sharedPresets().string() + "#" + name);
    };
    EXPECT_FALSE(hasGradientDimension(preset("CT-Fat")));  // "6 0 1 985.12 1 988 1"
    EXPECT_FALSE(hasGradientDimension(preset("CT-Bones")));
    EXPECT_EQ(toLut(preset("CT-Bones")).gradientRows, 1u) << "a 1D lookup table";
    // US-Fetal's "8 -10 0 -1 1 20 1 90 1" is 1 at 0 and beyond.
    const TransferFunction fetal = preset("US-Fetal");
    EXPECT_FALSE(hasGradientDimension(fetal));
    EXPECT_EQ(gradientFactor(fetal.components.at(0), 0), 1);
    // uCT-Skull's "10 0 1 0 1 46.96 0.1 128.36 1 255 1": its second x = 0 moves up, as Slicer moves it.
    const TransferFunction skull = preset("uCT-Skull");
    const auto& g = skull.components.at(0).gradientOpacity;
    EXPECT_EQ(g, (std::vector<GradientOpacityPoint>{{0, 1},
                                                    {std::nextafter(0.0, 1.0), 1},
                                                    {46.9644546508789, 0.1},
                                                    {128.360549926758, 1},
                                                    {255, 1}}));
    EXPECT_NEAR(gradientFactor(skull.components[0], (46.9644546508789 + 128.360549926758) / 2), 0.55, 1e-12);
    EXPECT_EQ(toLut(skull).gradientRows, kLutGradientRows);
    // It stays so through cbrtf's JSON and a .vp.
    EXPECT_EQ(parseTransferFunctionJson(formatTransferFunctionJson(skull), "skull.json"), skull);
    EXPECT_EQ(exportWarning(skull, TfFormat::slicerVp), std::nullopt);
    const TransferFunction back = fromSlicerVp(toSlicerVp(skull), "skull.vp");
    EXPECT_EQ(back.components.at(0).gradientOpacity, g);
    expectSameLut(toLut(skull), toLut(back));
}
