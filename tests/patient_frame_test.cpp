// Patient-frame geometry (issue 10, item 1): how a file stores its voxels (LPS, RAS, permuted
// axes, DICOM slices head- or feet-first) changes no KB ray, no retrieval result and no TF;
// a line and its reverse are the same query; bad direction matrices are refused.
#include <algorithm>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "kb/kb_store.h"
#include "rays/coplanar_images.h"
#include "test_support.h"
#include "volume/dicom_series.h"
#include "volume/patient_frame.h"
#include "volume/volume_io.h"

namespace fs = std::filesystem;
using namespace cbr;
using namespace cbr::test;

namespace {

const std::array<double, 9> kIdentity{1, 0, 0, 0, 1, 0, 0, 0, 1};

CtVolume labelledRamp() {
    return rampVolume(makeGeometry({9, 7, 5}, {0.8, 1.1, 2.5}, {-20, 35, -300}), {1, 10, 100}, 0);
}

nlohmann::json readJson(const fs::path& p) { return nlohmann::json::parse(std::ifstream(p)); }

// Equal structure and strings; numbers within `tol` (NIfTI keeps the affine in float32, so
// a file re-stored with another origin samples a few micrometres off).
void expectJsonNear(const nlohmann::json& a, const nlohmann::json& b, double tol, const std::string& at = "") {
    if (a.is_number() && b.is_number()) {
        EXPECT_NEAR(a.get<double>(), b.get<double>(), tol) << at;
    } else if (a.is_structured() && b.is_structured() && a.type() == b.type() && a.size() == b.size()) {
        if (a.is_array())
            for (std::size_t i = 0; i < a.size(); ++i) expectJsonNear(a[i], b[i], tol, at + "/" + std::to_string(i));
        else
            for (const auto& [k, v] : a.items()) {
                ASSERT_TRUE(b.contains(k)) << at << "/" << k;
                expectJsonNear(v, b[k], tol, at + "/" + k);
            }
    } else {
        EXPECT_EQ(a, b) << at;
    }
}

}  // namespace

TEST(PatientFrame, ReStoringKeepsEveryVoxelWhereItIs) {
    const CtVolume lps = labelledRamp();
    for (const char* order : {"RAS", "PIL", "SRA", "LPI"}) {
        const CtVolume stored = storedAs(lps, order, "test");
        EXPECT_EQ(storageOrder(stored.geom), order);
        const CtVolume back = toPatientFrame(stored, order);
        EXPECT_EQ(storageOrder(back.geom), "LPS") << order;
        EXPECT_EQ(back.geom.direction, kIdentity) << order;
        EXPECT_TRUE(back.geom.sameGrid(lps.geom, 1e-9)) << order;
        EXPECT_EQ(back.voxels, lps.voxels) << order;
    }
}

TEST(PatientFrame, ObliqueScanKeepsItsResidualRotation) {
    CtVolume v = labelledRamp();
    const double c = std::cos(0.2), s = std::sin(0.2);  // a 11.5 degree gantry tilt, stored feet-first
    v.geom.direction = {1, 0, 0, 0, c, s, 0, s, -c};
    const CtVolume back = toPatientFrame(v, "tilted");
    EXPECT_EQ(storageOrder(back.geom), "LPS");
    EXPECT_NEAR(back.geom.direction[8], c, 1e-12);
    // Every voxel keeps its physical position.
    const auto& d = v.geom.dims;
    EXPECT_NEAR(norm(back.geom.indexToPhysical({0, 0, 0}) - v.geom.indexToPhysical({0, 0, double(d[2] - 1)})), 0, 1e-9);
    EXPECT_EQ(back.at(3, 2, 0), v.at(3, 2, d[2] - 1));
}

TEST(PatientFrame, DegenerateOrNonOrthogonalDirectionIsRefused) {
    CtVolume v = labelledRamp();
    v.geom.direction = {1, 0, 0, 0, 0, 0, 0, 0, 1};
    EXPECT_NE(errorOf([&] { toPatientFrame(v, "zero.nii"); }).find("degenerate"), std::string::npos);
    v.geom.direction = {1, 0.5, 0, 0, 0.866025403784, 0, 0, 0, 1};
    EXPECT_NE(errorOf([&] { toPatientFrame(v, "skew.nii"); }).find("not orthogonal"), std::string::npos);
    v.geom.direction = {2, 0, 0, 0, 1, 0, 0, 0, 1};
    EXPECT_NE(errorOf([&] { toPatientFrame(v, "scaled.nii"); }).find("orthonormal"), std::string::npos);
}

TEST(PatientFrame, CliRefusesASkewedVolumeInOneLine) {
    ScratchDir tmp;
    std::ofstream(tmp / "skew.raw", std::ios::binary) << std::string(4 * 4 * 4 * 2, '\0');
    std::ofstream(tmp / "skew.mhd") << "ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\nElementType = MET_SHORT\n"
                                       "ElementSpacing = 1 1 1\nOffset = 0 0 0\n"
                                       "TransformMatrix = 1 0 0 0.6 0.8 0 0 0 1\nElementDataFile = skew.raw\n";
    std::ofstream(tmp / "tf.json") << R"({"format": "cbrtf-transfer-function", "version": 1, "components": [
        {"name": "bone", "colour": [1, 1, 1], "apex": 1, "points": [{"hu": 100, "opacity": 0, "colour": [0, 0, 0]},
         {"hu": 300, "opacity": 0.3, "colour": [1, 1, 1]}, {"hu": 500, "opacity": 0, "colour": [0, 0, 0]}]}]})";
    const RunResult r = runCbrtf("render --volume " + (tmp / "skew.mhd").string() + " --tf " + (tmp / "tf.json").string() +
                                 " --out " + (tmp / "out.png").string());
    expectOneErrorLine(r, "skew.mhd");
    EXPECT_NE(r.err.find("direction"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(tmp / "out.png"));
}

TEST(PatientFrame, ImagesAreCutAsRadiologistsViewThem) {
    const CtVolume ct = labelledRamp();
    const SliceImage axial = axisSlice(ct, 2, 2), coronal = axisSlice(ct, 1, 3), sagittal = axisSlice(ct, 0, 4);
    const Vec3 lo = ct.geom.indexToPhysical({0, 0, 0});
    const Vec3 hi = ct.geom.indexToPhysical({8, 6, 4});
    // Axial from the feet: top-left pixel is right-anterior; columns towards L, rows towards P.
    EXPECT_NEAR(axial.origin.x, lo.x, 1e-9);
    EXPECT_NEAR(axial.origin.y, lo.y, 1e-9);
    EXPECT_NEAR(axial.u.x, 1, 1e-12);
    EXPECT_NEAR(axial.v.y, 1, 1e-12);
    // Coronal from the front: top-left is right-superior; rows run down towards I.
    EXPECT_NEAR(coronal.origin.x, lo.x, 1e-9);
    EXPECT_NEAR(coronal.origin.z, hi.z, 1e-9);
    EXPECT_NEAR(coronal.v.z, -1, 1e-12);
    // Sagittal from the patient's left: top-left is anterior-superior; columns towards P.
    EXPECT_NEAR(sagittal.origin.y, lo.y, 1e-9);
    EXPECT_NEAR(sagittal.origin.z, hi.z, 1e-9);
    EXPECT_NEAR(sagittal.u.y, 1, 1e-12);
    EXPECT_NEAR(sagittal.v.z, -1, 1e-12);
    for (const SliceImage* s : {&axial, &coronal, &sagittal})
        for (int r = 0; r < s->height; r += 2)
            for (int c = 0; c < s->width; c += 3) {
                const Vec3 ijk = ct.geom.physicalToIndex(s->pixelToPhysical(c, r));
                ASSERT_EQ(s->pixels[std::size_t(r) * s->width + c],
                          ct.at(int(std::lround(ijk.x)), int(std::lround(ijk.y)), int(std::lround(ijk.z))));
            }
}

TEST(PatientFrame, DicomSeriesHeadFirstAndFeetFirstReadTheSame) {
    ScratchDir tmp;
    CtVolume ct = labelledRamp();
    for (auto& v : ct.voxels) v = std::round(v);
    fs::create_directories(tmp / "head_first");
    fs::create_directories(tmp / "feet_first");
    writeDicomSeries(ct, tmp / "head_first", {"P", "P", 1, "head first"});
    // Feet first: image rows flipped left-right and slices stacked towards the feet.
    writeDicomSeries(storedAs(ct, "RPI", "test"), tmp / "feet_first", {"P", "P", 2, "feet first"});
    const CtVolume a = readCtVolume(tmp / "head_first"), b = readCtVolume(tmp / "feet_first");
    EXPECT_TRUE(a.geom.sameGrid(ct.geom, 1e-5));
    EXPECT_TRUE(b.geom.sameGrid(ct.geom, 1e-5));
    EXPECT_EQ(a.voxels, ct.voxels);
    EXPECT_EQ(b.voxels, ct.voxels);
}

// End to end through the CLI: one population stored LPS, and the same population re-stored
// RAS, PIL and LPI, give the same KB rays, the same query result and the same TF.
TEST(PatientFrame, StorageOrderChangesNoRayNoResultNoTf) {
    ScratchDir tmp;
    ASSERT_EQ(runCbrtf("phantom --count 3 --seed 6 --quiet --out " + (tmp / "lps").string()).exitCode, 0);
    fs::create_directories(tmp / "mixed");
    fs::copy_file(tmp / "lps" / "labels.json", tmp / "mixed" / "labels.json");
    const char* orders[] = {"RAS", "PIL", "LPI"};
    for (int i = 0; i < 3; ++i) {
        const std::string id = "phantom_00" + std::to_string(i);
        writeVolume(storedAs(readCtVolume(tmp / "lps" / (id + "_ct.nii.gz")), orders[i], "test"), tmp / "mixed" / (id + "_ct.nii.gz"));
        writeVolume(storedAs(readLabelVolume(tmp / "lps" / (id + "_labels.nii.gz")), orders[(i + 1) % 3], "test"),
                    tmp / "mixed" / (id + "_labels.nii.gz"));
    }
    for (const char* set : {"lps", "mixed"}) {
        const std::string kb = (tmp / (std::string(set) + ".sqlite")).string();
        ASSERT_EQ(runCbrtf("kb build --quiet --out " + kb + " " + (tmp / set).string()).exitCode, 0) << set;
        ASSERT_EQ(runCbrtf("kb features --quiet --builtin --kb " + kb).exitCode, 0) << set;
    }
    const auto raysA = KbStore::open(tmp / "lps.sqlite", false).rays();
    const auto raysB = KbStore::open(tmp / "mixed.sqlite", false).rays();
    ASSERT_EQ(raysA.size(), raysB.size());
    for (std::size_t i = 0; i < raysA.size(); ++i) {
        const RayRecord &a = raysA[i].ray, &b = raysB[i].ray;
        ASSERT_EQ(a.axis, b.axis);
        ASSERT_EQ(a.profile.labels, b.profile.labels) << "ray " << i;
        ASSERT_EQ(a.sois, b.sois) << "ray " << i;
        ASSERT_EQ(a.profile.intensity.size(), b.profile.intensity.size()) << "ray " << i;
        for (std::size_t s = 0; s < a.profile.intensity.size(); ++s)
            ASSERT_NEAR(a.profile.intensity[s], b.profile.intensity[s], 0.51) << "ray " << i;  // int16 storage
        ASSERT_NEAR(norm(a.profile.entryMm - b.profile.entryMm), 0, 1e-3) << "ray " << i;
    }

    // The query volume is phantom_000 (stored RAS in "mixed"); a line across its middle.
    const Geometry g = readCtVolume(tmp / "lps" / "phantom_000_ct.nii.gz").geom;
    const Vec3 c = g.indexToPhysical({g.dims[0] / 2.0, g.dims[1] * 0.45, g.dims[2] / 2.0});
    const std::string y = std::to_string(c.y), z = std::to_string(c.z);
    auto query = [&](const std::string& set, const std::string& from, const std::string& to, const std::string& tag) {
        const RunResult r = runCbrtf("query --kb " + (tmp / (set + ".sqlite")).string() + " --volume " +
                                     (tmp / set / "phantom_000_ct.nii.gz").string() + " --from " + from + "," + y + "," + z +
                                     " --to " + to + "," + y + "," + z + " --out " + (tmp / (tag + ".json")).string() +
                                     " --report " + (tmp / (tag + "_report.json")).string());
        EXPECT_EQ(r.exitCode, 0) << r.err;
        return readJson(tmp / (tag + "_report.json"));
    };
    const nlohmann::json lps = query("lps", "-120", "120", "lps"), mixed = query("mixed", "-120", "120", "mixed");
    EXPECT_EQ(lps["sois"], mixed["sois"]);
    EXPECT_EQ(lps["sample_labels"], mixed["sample_labels"]);
    expectJsonNear(lps["tf"], mixed["tf"], 0.01);
    expectJsonNear(readJson(tmp / "lps.json"), readJson(tmp / "mixed.json"), 0.01);
    ASSERT_FALSE(lps["sois"].empty());

    // Drawn from the other end: the same SOIs and TF, the labels in the user's order.
    const nlohmann::json reversed = query("mixed", "120", "-120", "reversed");
    EXPECT_EQ(reversed["sois"], lps["sois"]);
    expectJsonNear(reversed["tf"], lps["tf"], 0.01);
    auto labels = lps["sample_labels"].get<std::vector<std::string>>();
    std::reverse(labels.begin(), labels.end());
    EXPECT_EQ(reversed["sample_labels"].get<std::vector<std::string>>(), labels);
    EXPECT_NEAR(reversed["query"]["entry_mm"][0].get<double>(), lps["query"]["exit_mm"][0].get<double>(), 1e-6);
}

TEST(PatientFrame, LabelsThatCannotBeMatchedToTheirImageAreRefused) {
    ScratchDir tmp;
    ASSERT_EQ(runCbrtf("phantom --count 1 --seed 6 --quiet --out " + (tmp / "pop").string()).exitCode, 0);
    const fs::path labels = tmp / "pop" / "phantom_000_labels.nii.gz";
    LabelVolume l = readLabelVolume(labels);
    l.geom.direction = {-1, 0, 0, 0, -1, 0, 0, 0, 1};  // the voxels claimed to run the other way
    writeVolume(l, labels);
    const std::string kb = (tmp / "kb.sqlite").string();
    expectOneErrorLine(runCbrtf("kb build --quiet --out " + kb + " " + (tmp / "pop").string()), "phantom_000_labels.nii.gz");
    EXPECT_FALSE(fs::exists(kb));
}

TEST(PatientFrame, ConvertReStoresAVolumeAndRefusesABadOrder) {
    ScratchDir tmp;
    ASSERT_EQ(runCbrtf("phantom --count 1 --seed 8 --quiet --out " + (tmp / "pop").string()).exitCode, 0);
    const fs::path ct = tmp / "pop" / "phantom_000_ct.nii.gz", labels = tmp / "pop" / "phantom_000_labels.nii.gz";
    const RunResult r = runCbrtf("convert --in " + ct.string() + " --out " + (tmp / "pil.nii.gz").string() + " --order PIL");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    ASSERT_EQ(runCbrtf("convert --labels --in " + labels.string() + " --out " + (tmp / "pil_labels.nii.gz").string() +
                       " --order ras")
                  .exitCode,
              0);
    const CtVolume original = readCtVolume(ct), restored = readCtVolume(tmp / "pil.nii.gz");
    EXPECT_TRUE(restored.geom.sameGrid(original.geom, 1e-4));
    EXPECT_EQ(restored.voxels, original.voxels);
    EXPECT_EQ(readLabelVolume(tmp / "pil_labels.nii.gz").voxels, readLabelVolume(labels).voxels);
    expectOneErrorLine(runCbrtf("convert --in " + ct.string() + " --out " + (tmp / "bad.nii.gz").string() + " --order LPL"),
                       "--order");
    EXPECT_FALSE(fs::exists(tmp / "bad.nii.gz"));
    expectOneErrorLine(runCbrtf("convert --in " + ct.string() + " --out " + (tmp / "pil.nii.gz").string()), "pil.nii.gz");
}
