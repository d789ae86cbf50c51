// ParaView's 2D TF (paraview-2d): the boxes a small hand-made 2D TF becomes, the state file
// that holds them (parsed back with expat), and `cbrtf tf export --format paraview-2d`.
#include <cmath>
#include <cstdlib>
#include <map>

#include <expat.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/paths.h"
#include "test_support.h"
#include "tf/tf_exchange.h"
#include "tf/tf_json.h"
#include "tf/transfer_function.h"
#include "volume/volume_io.h"

namespace fs = std::filesystem;
using namespace cbr;
using namespace cbr::test;

namespace {

// top = 0.25 * 2000 / 1 = 500 HU/mm; a column 2000 / 1024 HU.
const ParaViewVolume kVolume{"CT", -1000, 1000, 1.0, 0.5};

// The mean of ParaView's box Gaussian (sigma 0.3 of the box) over the box's fraction
// [u0, u1] about its centre, by the midpoint rule: no erf, unlike the code under test.
double gaussianMeanNumerically(double u0, double u1) {
    const int n = 100000;
    double sum = 0;
    for (int i = 0; i < n; ++i) {
        const double u = u0 + (u1 - u0) * (i + 0.5) / n;
        sum += std::exp(-u * u / (2 * 0.3 * 0.3));
    }
    return sum / n;
}

// The same tent (0, 100, 200 HU) owned by "interior" below 100 HU/mm and by "border" above.
TransferFunction bandedTf() {
    TransferFunction tf;
    tf.name = "banded";
    tf.components.push_back(tentComponent("interior", {1, 0, 0}, 0, 100, 200, 0.4));
    tf.components.push_back(tentComponent("border", {0, 0, 1}, 0, 100, 200, 0.2));
    tf.components[0].owned = {{0, 200, 0, 100}};
    tf.components[1].owned = {{0, 200, 100, INFINITY}};
    return tf;
}

double perSample(double meanPerMm) { return 1 - std::pow(1 - meanPerMm, kVolume.sampleDistanceMm); }

struct StateScan {
    std::string root, proxyGroup, proxyType, item;
    std::map<std::string, std::vector<double>> properties;
    std::string current;
};

void XMLCALL onStart(void* data, const XML_Char* name, const XML_Char** attrs) {
    auto& s = *static_cast<StateScan*>(data);
    std::map<std::string, std::string> a;
    for (int i = 0; attrs[i]; i += 2) a[attrs[i]] = attrs[i + 1];
    const std::string n = name;
    if (s.root.empty()) s.root = n;
    if (n == "Proxy") s.proxyGroup = a["group"], s.proxyType = a["type"];
    if (n == "Property") s.current = a["name"], s.properties[s.current];
    if (n == "Element") s.properties[s.current].push_back(std::strtod(a["value"].c_str(), nullptr));
    if (n == "Item") s.item = a["name"];
}

StateScan parseState(const std::string& text) {
    StateScan s;
    XML_Parser p = XML_ParserCreate(nullptr);
    XML_SetUserData(p, &s);
    XML_SetStartElementHandler(p, onStart);
    const bool ok = XML_Parse(p, text.data(), int(text.size()), 1) == XML_STATUS_OK;
    XML_ParserFree(p);
    EXPECT_TRUE(ok) << "the state is not well-formed XML";
    return s;
}

}  // namespace

TEST(TfExchangeParaView2d, BandedTentsBecomeOneBoxPerPiecePerBand) {
    const std::vector<ParaViewBox> boxes = paraView2dBoxes(bandedTf(), kVolume);
    ASSERT_EQ(boxes.size(), 4u) << "two gradient bands, each a tent of two pieces";
    const double m = gaussianMeanNumerically(-0.5, 0.5);
    EXPECT_NEAR(gaussianMeanNumerically(0, 0.5), m, 1e-9) << "half a box has the whole box's mean";
    // Band [0, 100) mirrored below 0; band [100, 500] (the image's top) mirrored above it.
    const double y[] = {-100, -100, 100, 100}, h[] = {200, 200, 800, 800};
    const double apex[] = {0.4, 0.4, 0.2, 0.2};
    for (std::size_t i = 0; i < 4; ++i) {
        SCOPED_TRACE(i);
        const ParaViewBox& b = boxes[i];
        EXPECT_EQ(b.hu, i % 2 == 0 ? 0 : 100);
        EXPECT_EQ(b.width, 100);
        EXPECT_EQ(b.gradient, y[i]);
        EXPECT_EQ(b.height, h[i]);
        EXPECT_NEAR(b.alpha, perSample(apex[i] / 2) / (m * m), 1e-9) << "the piece's mean, per 0.5 mm sample";
        const Rgb colour = i < 2 ? Rgb{1, 0, 0} : Rgb{0, 0, 1};
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(b.colour[k], colour[k], 1e-12);
    }
}

TEST(TfExchangeParaView2d, GradientOpacityAtEachBandsMiddleAndA1dTfFlatInGradient) {
    TransferFunction tf;
    tf.components.push_back(tentComponent("soft", {0, 1, 0}, -100, 0, 100, 0.5));
    EXPECT_FALSE(hasGradientDimension(tf));
    const std::vector<ParaViewBox> flat = paraView2dBoxes(tf, kVolume);
    ASSERT_EQ(flat.size(), 2u);
    // One band over every gradient: ten image heights beyond either edge.
    const double flatMean = gaussianMeanNumerically(-0.5 / 21, 0.5 / 21);
    EXPECT_GT(flatMean, 0.996);
    for (const ParaViewBox& b : flat) {
        EXPECT_EQ(b.gradient, -5000);
        EXPECT_EQ(b.height, 10500);
        EXPECT_NEAR(b.alpha, perSample(0.25) / (gaussianMeanNumerically(-0.5, 0.5) * flatMean), 1e-9);
    }

    tf.components[0].gradientOpacity = {{0, 0}, {200, 1}};  // linear to 200 HU/mm, 1 beyond
    const std::vector<ParaViewBox> graded = paraView2dBoxes(tf, kVolume);
    ASSERT_EQ(graded.size(), 4u) << "bands [0, 200) and [200, 500]";
    const double m = gaussianMeanNumerically(-0.5, 0.5);
    EXPECT_NEAR(graded[0].alpha, perSample(0.25 * 0.5) / (m * m), 1e-9) << "factor 0.5 at 100 HU/mm";
    EXPECT_NEAR(graded[2].alpha, perSample(0.25 * 1.0) / (m * m), 1e-9) << "factor 1 at 350 HU/mm";
    EXPECT_EQ(graded[0].gradient, -200);
    EXPECT_EQ(graded[2].gradient, 200);
    EXPECT_EQ(graded[2].height, 600);
}

TEST(TfExchangeParaView2d, NothingForTransparentPiecesPiecesUnderAColumnOrOutsideTheRange) {
    TransferFunction tf;
    TfComponent c;
    c.name = "steps";
    // Transparent from -500 to -400, then 0.5 HU wide (under a column), then a ramp.
    c.points = {{-500, 0, {1, 1, 1}}, {-400, 0, {1, 1, 1}}, {-399.5, 0.3, {1, 1, 1}}, {-300, 0.3, {1, 1, 1}}};
    tf.components.push_back(c);
    tf.components.push_back(tentComponent("beyond", {1, 1, 1}, 1100, 1200, 1300));
    const std::vector<ParaViewBox> boxes = paraView2dBoxes(tf, kVolume);
    ASSERT_EQ(boxes.size(), 1u);
    EXPECT_EQ(boxes[0].hu, -399.5);
    EXPECT_EQ(boxes[0].width, 99.5);
    EXPECT_LE(boxes[0].alpha, 1);
}

TEST(TfExchangeParaView2d, SampleDistanceAsParaViewMeasuredIt) {
    // The slabs of the header's measurement (8-bit screenshots: about 1% apart), and VTK's
    // formula by hand.
    EXPECT_NEAR(paraViewSampleDistance({1, 1, 1}, {64, 64, 20}), 0.214, 0.002);
    EXPECT_NEAR(paraViewSampleDistance({1, 1, 1}, {64, 64, 40}), 0.269, 0.002);
    EXPECT_NEAR(paraViewSampleDistance({0.5, 0.5, 1}, {64, 64, 20}), 0.142, 0.002);
    const double c = std::pow(63.0 * 63 * 19, 0.333);
    EXPECT_DOUBLE_EQ(paraViewSampleDistance({1, 1, 1}, {64, 64, 20}), 0.5 * (0.01 + 0.99 * c / 100));
    EXPECT_DOUBLE_EQ(paraViewSampleDistance({0.8, 0.8, 2}, {512, 512, 200}), (0.8 + 0.8 + 2) / 6)
        << "100 cells a side or more: half the mean spacing";
}

TEST(TfExchangeParaView2d, AlphaAtMostOne) {
    TransferFunction tf;
    tf.components.push_back(tentComponent("dense", {1, 1, 1}, 0, 100, 200, 1.0));
    const ParaViewVolume coarse{"CT", -1000, 1000, 4.0, 4.0};  // a 4 mm sample: 1 - (1 - 0.5)^4
    for (const ParaViewBox& b : paraView2dBoxes(tf, coarse)) EXPECT_EQ(b.alpha, 1);
}

TEST(TfExchangeParaView2d, TheStateHoldsTheBoxesAndTheVolumesRanges) {
    const TransferFunction tf = bandedTf();
    const StateScan s = parseState(toParaView2dState(tf, kVolume));
    EXPECT_EQ(s.root, "GenericParaViewApplication");
    EXPECT_EQ(s.proxyGroup, "transfer_2d_functions");
    EXPECT_EQ(s.proxyType, "TransferFunction2D");
    EXPECT_EQ(s.item, "CT.TransferFunction2D") << "where ParaView looks for the array's 2D TF";
    std::vector<double> expected;
    for (const ParaViewBox& b : paraView2dBoxes(tf, kVolume))
        expected.insert(expected.end(), {b.hu, b.gradient, b.width, b.height, b.colour[0], b.colour[1], b.colour[2],
                                         b.alpha});
    EXPECT_EQ(s.properties.at("Boxes"), expected) << "every number exactly";
    EXPECT_EQ(s.properties.at("Range"), (std::vector<double>{-1000, 1000, 0, 500}));
    EXPECT_EQ(s.properties.at("OutputDimensions"), (std::vector<double>{1024, 256}));
    EXPECT_EQ(s.properties.at("AutomaticRescaleRangeMode"), std::vector<double>{-1});
    // Names are attribute-escaped.
    ParaViewVolume odd = kVolume;
    odd.array = "a<\"&>b";
    EXPECT_EQ(parseState(toParaView2dState(tf, odd)).item, "a<\"&>b.TransferFunction2D");
}

TEST(TfExchangeParaView2d, FormatNamesDetectionAndErrors) {
    EXPECT_EQ(parseTfFormat("paraview-2d"), TfFormat::paraview2d);
    EXPECT_EQ(tfFormatName(TfFormat::paraview2d), "paraview-2d");
    EXPECT_EQ(tfFormatForPath("a/b.PVSM"), TfFormat::paraview2d);
    EXPECT_EQ(detectTfFormat("b.xml", " <GenericParaViewApplication>"), TfFormat::paraview2d);
    EXPECT_EQ(detectTfFormat("b", "<ServerManagerState version=\"5.11.0\">"), TfFormat::paraview2d);
    EXPECT_EQ(detectTfFormat("b.xml", "<MRML/>"), TfFormat::slicerPresets);
    EXPECT_EQ(exportWarning(bandedTf(), TfFormat::paraview2d), std::nullopt) << "it holds the gradient dimension";
    ASSERT_TRUE(exportWarning(bandedTf(), TfFormat::paraview)) << "the colour map still cannot";

    ScratchDir dir;
    std::string e = errorOf([&] { exportTransferFunction(bandedTf(), dir / "x.pvsm", TfFormat::paraview2d, false); });
    EXPECT_NE(e.find("give the volume"), std::string::npos) << e;
    EXPECT_FALSE(fs::exists(dir / "x.pvsm"));
    for (const ParaViewVolume& bad : {ParaViewVolume{"CT", 5, 5, 1, 1}, ParaViewVolume{"CT", 0, 1, 0, 1},
                                      ParaViewVolume{"CT", 0, NAN, 1, 1}, ParaViewVolume{"", 0, 1, 1, 1}}) {
        e = errorOf([&] { exportParaView2d(bandedTf(), bad, dir / "x.pvsm", false); });
        EXPECT_NE(e, "");
        EXPECT_FALSE(fs::exists(dir / "x.pvsm")) << e;
    }
    exportParaView2d(bandedTf(), kVolume, dir / "x.pvsm", false);
    EXPECT_EQ(readTextFile(dir / "x.pvsm"), toParaView2dState(bandedTf(), kVolume));
    e = errorOf([&] { importTransferFunction(dir / "x.pvsm"); });
    EXPECT_NE(e.find("does not read them"), std::string::npos) << e;
}

TEST(TfExchangeParaView2d, CliWritesTheStateForTheVolumeGiven) {
    ScratchDir dir;
    writeTransferFunctionJson(bandedTf(), dir / "2d.json", false);
    const fs::path ct = dir / "ct.mha", out = dir / "tf.pvsm";
    // Values -1000 + 40 x over 0.8 x 0.8 x 2 mm voxels: -1000 .. -1000 + 40 * 0.8 * 11.
    writeVolume(rampVolume(makeGeometry({12, 10, 6}, {0.8, 0.8, 2}), {40, 0, 0}, -1000), ct);
    const std::string tf = " --tf " + (dir / "2d.json").string();

    expectOneErrorLine(runCbrtf("tf export" + tf + " --out " + out.string()), "--volume");
    expectOneErrorLine(runCbrtf("tf export" + tf + " --format slicer-vp --volume " + ct.string() + " --out " +
                                (dir / "x.vp").string()),
                       "paraview-2d format only");
    expectOneErrorLine(runCbrtf("tf export --tf " + ct.string() + " --volume " + ct.string() + " --out " + out.string()),
                       ct.string());
    expectOneErrorLine(runCbrtf("tf export" + tf + " --volume " + (dir / "none.mha").string() + " --out " +
                                out.string()),
                       "none.mha");
    EXPECT_FALSE(fs::exists(out));
    EXPECT_FALSE(fs::exists(dir / "x.vp"));

    const RunResult ok = runCbrtf("tf export" + tf + " --volume " + ct.string() + " --array Scalars --out " +
                                  out.string());
    ASSERT_EQ(ok.exitCode, 0) << ok.err;
    EXPECT_EQ(ok.err, "");
    const CtVolume read = readCtVolume(ct);
    const double hi = read.voxels.back();
    EXPECT_NEAR(hi, -1000 + 40 * 0.8 * 11, 1e-3);
    const ParaViewVolume expected{"Scalars", -1000, hi, (0.8 + 0.8 + 2) / 3,
                                  paraViewSampleDistance({0.8, 0.8, 2}, {12, 10, 6})};
    EXPECT_EQ(readTextFile(out), toParaView2dState(bandedTf(), expected));
    expectOneErrorLine(runCbrtf("tf export" + tf + " --volume " + ct.string() + " --out " + out.string()),
                       "already exists");
    expectOneErrorLine(runCbrtf("tf export --tf " + out.string() + " --out " + (dir / "back.json").string()),
                       "does not read them");
}
