// Volume readers and adapters: the real CTs of ../shared/data/realct (geometry and per-SOI
// voxel counts as its README lists), format round trips, and bad input.
#include <fstream>
#include <map>

#include <gtest/gtest.h>

#include "core/error.h"
#include "test_support.h"
#include "volume/dataset.h"
#include "volume/dicom_series.h"
#include "volume/ircadb.h"
#include "volume/label_map.h"
#include "volume/patient_frame.h"
#include "volume/volume_io.h"

namespace fs = std::filesystem;
using namespace cbr;
using namespace cbr::test;

namespace {

std::map<std::string, std::size_t> soiCounts(const LabelVolume& labels) {
    const SoiVocabulary vocab = SoiVocabulary::defaults();
    std::map<std::string, std::size_t> out;
    for (auto l : labels.voxels)
        if (vocab.isSoi(l)) ++out[vocab.names[l]];
    return out;
}

LabelledVolume loadRealCase(const std::string& name) {
    for (const auto& c : discoverCases(sharedDir() / "data" / "realct"))
        if (c.name == name) return loadCase(c, SoiVocabulary::defaults(), StructureTable::defaults());
    throw std::runtime_error("case not found: " + name);
}

}  // namespace

TEST(RealCt, NiftiGeometryMatchesReadme) {
    REQUIRE_SHARED();
    const CtVolume ct = readCtVolume(sharedDir() / "data/realct/example_ct.nii.gz");
    EXPECT_EQ(ct.geom.dims, (std::array<int, 3>{122, 101, 112}));
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(ct.geom.spacing[a], 3.0, 1e-6);
    // The README's RAS affine, seen in ITK's LPS (x and y change sign) and re-stored in the
    // patient frame: the first voxel is now the file's voxel (121, 100, 0), the right-most,
    // most anterior one of the lowest slice.
    EXPECT_NEAR(ct.geom.origin.x, 177.9563 - 121 * 3.0, 1e-3);
    EXPECT_NEAR(ct.geom.origin.y, -11.319 - 100 * 3.0, 1e-3);
    EXPECT_NEAR(ct.geom.origin.z, 94.3018, 1e-3);
    EXPECT_EQ(ct.geom.direction, (std::array<double, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1}));
    const auto [lo, hi] = std::minmax_element(ct.voxels.begin(), ct.voxels.end());
    EXPECT_EQ(*lo, -1207);
    EXPECT_EQ(*hi, 3382);
}

TEST(RealCt, LabelMapCaseHasReadmeSoiCounts) {
    REQUIRE_SHARED();
    const LabelledVolume v = loadRealCase("example_ct");
    const std::map<std::string, std::size_t> expected{{"artery", 3221}, {"bone", 58378}, {"kidney", 12224},
                                                      {"liver", 41692}, {"lung", 4115},  {"spleen", 9668}};
    EXPECT_EQ(soiCounts(v.labels), expected);
    // "background_or_other" splits by intensity: air outside the body becomes background.
    const auto bg = std::count(v.labels.voxels.begin(), v.labels.voxels.end(), SoiVocabulary::kBackground);
    const auto other = std::count(v.labels.voxels.begin(), v.labels.voxels.end(), SoiVocabulary::kOther);
    EXPECT_GT(bg, 100000);
    EXPECT_GT(other, 100000);
}

TEST(RealCt, DicomSeriesMatchesDerivedNiftiAndLabels) {
    REQUIRE_SHARED();
    const fs::path dir = sharedDir() / "data/realct";
    const CtVolume dicom = readCtVolume(dir / "example_ct_dicom");
    EXPECT_EQ(dicom.geom.dims, (std::array<int, 3>{512, 512, 20}));
    EXPECT_NEAR(dicom.geom.spacing.x, 0.9765625, 1e-6);
    EXPECT_NEAR(dicom.geom.spacing.z, 2.0, 1e-6);
    // The derived NIfTI holds the same HU on a flipped (LAS) grid: compare through physical space.
    const CtVolume hu = readCtVolume(dir / "example_ct_dicom_hu.nii.gz");
    int compared = 0;
    for (int k = 0; k < 20; k += 3)
        for (int j = 0; j < 512; j += 37)
            for (int i = 0; i < 512; i += 41) {
                const Vec3 idx = hu.geom.physicalToIndex(dicom.geom.indexToPhysical({double(i), double(j), double(k)}));
                const int a = int(std::lround(idx.x)), b = int(std::lround(idx.y)), c = int(std::lround(idx.z));
                ASSERT_NEAR(idx.x, a, 1e-3);
                ASSERT_NEAR(idx.y, b, 1e-3);
                ASSERT_NEAR(idx.z, c, 1e-3);
                EXPECT_EQ(dicom.at(i, j, k), hu.at(a, b, c));
                ++compared;
            }
    EXPECT_GT(compared, 500);
    const LabelledVolume v = loadRealCase("example_ct_dicom");
    EXPECT_EQ(v.labels.geom.dims, dicom.geom.dims);
    const std::map<std::string, std::size_t> expected{{"artery", 11723}, {"bone", 77250}, {"liver", 366708}, {"spleen", 130634}};
    EXPECT_EQ(soiCounts(v.labels), expected);
}

TEST(VolumeIo, RoundTripsEveryWritableFormatWithGeometry) {
    ScratchDir tmp;
    Geometry g = makeGeometry({7, 5, 4}, {0.7, 1.3, 2.9}, {-12.5, 40.25, 3});
    g.direction = {0, 1, 0, -1, 0, 0, 0, 0, 1};  // a rotation about z
    const CtVolume ramp = rampVolume(g, {3, -2, 5}, 10);
    // Reading re-stores in the patient frame: index axis 1 (towards L) becomes axis 0, and
    // index axis 0 (towards A) becomes axis 1, reversed.
    const CtVolume expected = toPatientFrame(ramp, "ramp");
    EXPECT_EQ(expected.geom.dims, (std::array<int, 3>{5, 7, 4}));
    EXPECT_EQ(expected.geom.direction, (std::array<double, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1}));
    EXPECT_EQ(expected.at(0, 0, 0), ramp.at(6, 0, 0));
    EXPECT_EQ(expected.at(3, 2, 1), ramp.at(4, 3, 1));
    for (const char* name : {"v.nii.gz", "v.nii", "v.nrrd", "v.mha"}) {
        writeVolume(ramp, tmp / name, CtPixel::Float32);
        const CtVolume back = readCtVolume(tmp / name);
        EXPECT_TRUE(back.geom.sameGrid(expected.geom, 1e-5)) << name;
        ASSERT_EQ(back.voxels.size(), ramp.voxels.size());
        for (std::size_t i = 0; i < ramp.voxels.size(); ++i) ASSERT_FLOAT_EQ(back.voxels[i], expected.voxels[i]) << name;
    }
    LabelVolume labels(g, 3);
    labels.at(1, 2, 3) = 250;
    writeVolume(labels, tmp / "l.nii.gz");
    EXPECT_EQ(readLabelVolume(tmp / "l.nii.gz").voxels, toPatientFrame(labels, "labels").voxels);
}

TEST(VolumeIo, DicomSeriesRoundTrip) {
    ScratchDir tmp;
    const Geometry g = makeGeometry({16, 12, 6}, {0.8, 0.8, 2.5}, {-30, 20, -100});
    CtVolume ct = rampVolume(g, {4, 2, 7}, -500);
    for (auto& v : ct.voxels) v = std::round(v);
    fs::create_directories(tmp / "dcm");
    writeDicomSeries(ct, tmp / "dcm", {"P", "P", 42, "test"});
    const CtVolume back = readCtVolume(tmp / "dcm");
    EXPECT_TRUE(back.geom.sameGrid(g, 1e-4));
    EXPECT_EQ(back.voxels, ct.voxels);
}

TEST(VolumeIo, BadFilesGiveOneClearError) {
    ScratchDir tmp;
    EXPECT_NE(errorOf([&] { readCtVolume(tmp / "missing.nii.gz"); }).find("no such file"), std::string::npos);
    std::ofstream(tmp / "empty.nii.gz").close();
    EXPECT_NE(errorOf([&] { readCtVolume(tmp / "empty.nii.gz"); }).find("empty"), std::string::npos);
    std::ofstream(tmp / "junk.nii") << "this is not a NIfTI file at all, just words";
    EXPECT_NE(errorOf([&] { readCtVolume(tmp / "junk.nii"); }).find("junk.nii"), std::string::npos);
    std::ofstream(tmp / "notes.txt") << "text";
    EXPECT_NE(errorOf([&] { readCtVolume(tmp / "notes.txt"); }).find("not an image format"), std::string::npos);

    const Geometry g = makeGeometry({40, 40, 30}, {1, 1, 1});
    writeVolume(rampVolume(g, {1, 2, 3}, 0), tmp / "whole.nii.gz");
    const auto bytes = fs::file_size(tmp / "whole.nii.gz");
    fs::copy_file(tmp / "whole.nii.gz", tmp / "cut.nii.gz");
    fs::resize_file(tmp / "cut.nii.gz", bytes / 2);
    const std::string cut = errorOf([&] { readCtVolume(tmp / "cut.nii.gz"); });
    EXPECT_NE(cut.find("cut.nii.gz"), std::string::npos) << cut;
    EXPECT_TRUE(cut.find("cut short") != std::string::npos || cut.find("truncated") != std::string::npos) << cut;
    writeVolume(rampVolume(g, {1, 2, 3}, 0), tmp / "plain.nii");
    fs::resize_file(tmp / "plain.nii", fs::file_size(tmp / "plain.nii") - 100);
    const std::string plain = errorOf([&] { readCtVolume(tmp / "plain.nii"); });
    EXPECT_NE(plain.find("truncated: 100 bytes"), std::string::npos) << plain;

    writeVolume(CtVolume(makeGeometry({1, 1, 1}, {1, 1, 1}), 5), tmp / "one.nii.gz");
    EXPECT_NE(errorOf([&] { readCtVolume(tmp / "one.nii.gz"); }).find("at least 2"), std::string::npos);

    CtVolume nan = rampVolume(makeGeometry({4, 4, 4}, {1, 1, 1}), {1, 0, 0}, 0);
    nan.at(1, 2, 3) = std::numeric_limits<float>::quiet_NaN();
    nan.at(2, 2, 3) = std::numeric_limits<float>::infinity();
    writeVolume(nan, tmp / "nan.nii.gz", CtPixel::Float32);
    const std::string nanErr = errorOf([&] { readCtVolume(tmp / "nan.nii.gz"); });
    EXPECT_NE(nanErr.find("2 voxels are NaN or Inf (first at voxel 1,2,3)"), std::string::npos) << nanErr;
    writeVolume(nan, tmp / "nan.mha", CtPixel::Float32);  // checked after ITK reads it
    const std::string mhaErr = errorOf([&] { readCtVolume(tmp / "nan.mha"); });
    EXPECT_NE(mhaErr.find("2 voxels are NaN or Inf (first at voxel 1,2,3)"), std::string::npos) << mhaErr;

    CtVolume frac(makeGeometry({3, 3, 3}, {1, 1, 1}), 1.5f);
    writeVolume(frac, tmp / "frac.nii.gz", CtPixel::Float32);
    EXPECT_NE(errorOf([&] { readLabelVolume(tmp / "frac.nii.gz"); }).find("not an integer"), std::string::npos);
    fs::create_directories(tmp / "nodicom");
    EXPECT_NE(errorOf([&] { readCtVolume(tmp / "nodicom"); }).find("no DICOM series"), std::string::npos);
}

namespace {

// A labelled pair on disk with a label map naming `names`.
fs::path writePair(const ScratchDir& tmp, const Geometry& imageGeom, const Geometry& labelGeom,
                   const std::string& valueNames) {
    writeVolume(rampVolume(imageGeom, {1, 1, 1}, 0), tmp / "ct.nii.gz");
    LabelVolume l(labelGeom, 1);
    l.at(0, 0, 0) = 0;
    writeVolume(l, tmp / "seg.nii.gz");
    std::ofstream(tmp / "labels.json") << R"({"soi": )" << valueNames
                                       << R"(, "cases": {"a": {"files": {"ct": "ct.nii.gz", "soi": "seg.nii.gz"}}}})";
    return tmp / "labels.json";
}

}  // namespace

TEST(LabelMap, LabelGeometryDifferentFromImageIsRefused) {
    ScratchDir tmp;
    const Geometry g = makeGeometry({6, 6, 6}, {1, 1, 1});
    const fs::path json = writePair(tmp, g, makeGeometry({6, 6, 6}, {1, 1, 2}), R"({"0": "background", "1": "liver"})");
    const auto cases = discoverCases(json);
    const std::string err = errorOf([&] { loadCase(cases.at(0), SoiVocabulary::defaults(), StructureTable::defaults()); });
    EXPECT_NE(err.find("geometry differs"), std::string::npos) << err;
    EXPECT_NE(err.find("seg.nii.gz"), std::string::npos) << err;
}

TEST(LabelMap, FlippedLabelGridIsAligned) {
    ScratchDir tmp;
    const Geometry g = makeGeometry({5, 4, 3}, {1, 2, 3}, {10, 20, 30});
    Geometry flipped = g;  // same voxel centres, j axis reversed
    flipped.direction = {1, 0, 0, 0, -1, 0, 0, 0, 1};
    flipped.origin.y = g.origin.y + (g.dims[1] - 1) * g.spacing.y;
    LabelVolume l(flipped, 0);
    l.at(1, 0, 2) = 7;  // physical y = 20 + 3*2 in the image grid: j = 3
    const LabelVolume a = alignToImageGrid(l, g, "seg");
    EXPECT_EQ(a.at(1, 3, 2), 7);
    EXPECT_EQ(std::count(a.voxels.begin(), a.voxels.end(), 7), 1);
}

TEST(LabelMap, UnknownStructureNameIsAnError) {
    ScratchDir tmp;
    const Geometry g = makeGeometry({6, 6, 6}, {1, 1, 1});
    const fs::path json = writePair(tmp, g, g, R"({"0": "background", "1": "livr"})");
    const std::string err = errorOf([&] {
        loadCase(discoverCases(json).at(0), SoiVocabulary::defaults(), StructureTable::defaults());
    });
    EXPECT_NE(err.find("unknown structure name 'livr'"), std::string::npos) << err;
    EXPECT_NE(err.find("labels.json"), std::string::npos) << err;
}

TEST(LabelMap, StructureNamesMapToSois) {
    ScratchDir tmp;
    const Geometry g = makeGeometry({6, 6, 6}, {1, 1, 1});
    const fs::path json = writePair(tmp, g, g, R"({"0": "background", "1": "kidney_left"})");
    const LabelledVolume v = loadCase(discoverCases(json).at(0), SoiVocabulary::defaults(), StructureTable::defaults());
    EXPECT_EQ(v.labels.at(3, 3, 3), *SoiVocabulary::defaults().find("kidney"));
    EXPECT_EQ(v.labels.at(0, 0, 0), SoiVocabulary::kBackground);
}

TEST(Ircadb, UnknownMaskFolderCountsAsOtherWithWarning) {
    ScratchDir tmp;
    const Geometry g = makeGeometry({8, 8, 4}, {1, 1, 2});
    CtVolume ct(g, 40);
    Volume<std::uint8_t> liver(g, 0), mystery(g, 0), skin(g, 1);
    for (int i = 2; i < 6; ++i) liver.at(i, 3, 1) = 1;
    mystery.at(1, 1, 1) = 1;
    writeIrcadbPatient(tmp / "p1", ct, {{"skin", skin}, {"liver", liver}, {"zzstructure", mystery}}, {"p", "p", 1, "t"});
    const auto cases = discoverCases(tmp.path());
    ASSERT_EQ(cases.size(), 1u);
    const LabelledVolume v = loadCase(cases[0], SoiVocabulary::defaults(), StructureTable::defaults());
    EXPECT_EQ(v.labels.at(3, 3, 1), *SoiVocabulary::defaults().find("liver"));
    EXPECT_EQ(v.labels.at(1, 1, 1), SoiVocabulary::kOther);
    ASSERT_EQ(v.warnings.size(), 1u);
    EXPECT_NE(v.warnings[0].find("zzstructure"), std::string::npos);
}
