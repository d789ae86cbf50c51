// Phantom population on disk: both layouts read back to the generator's labels exactly.
#include <fstream>

#include <gtest/gtest.h>

#include "core/error.h"
#include "design/phantom_population.h"
#include "test_support.h"
#include "volume/dataset.h"

namespace fs = std::filesystem;
using namespace cbr;
using namespace cbr::test;

TEST(PhantomLayout, IrcadbRoundTripGivesIdenticalLabels) {
    ScratchDir tmp;
    const PhantomCase c = generatePhantom(5, 1);
    writePhantomIrcadb(c, tmp / c.id);
    ASSERT_TRUE(fs::is_directory(tmp / c.id / "PATIENT_DICOM"));
    ASSERT_TRUE(fs::is_directory(tmp / c.id / "MASKS_DICOM" / "skin"));
    ASSERT_TRUE(fs::is_directory(tmp / c.id / "MASKS_DICOM" / "liver"));
    const auto cases = discoverCases(tmp.path());
    ASSERT_EQ(cases.size(), 1u);
    EXPECT_EQ(cases[0].layout, CaseSpec::Layout::Ircadb);
    const LabelledVolume v = loadCase(cases[0], SoiVocabulary::defaults(), StructureTable::defaults());
    EXPECT_TRUE(v.warnings.empty()) << v.warnings.front();
    EXPECT_TRUE(v.ct.geom.sameGrid(c.ct.geom, 1e-4));
    EXPECT_TRUE(v.labels.voxels == c.labels.voxels) << "labels differ after the 3D-IRCADb round trip";
    for (std::size_t i = 0; i < c.ct.voxels.size(); i += 101) ASSERT_EQ(v.ct.voxels[i], std::round(c.ct.voxels[i]));
}

TEST(PhantomLayout, NiftiPopulationReadsBackWithSummary) {
    ScratchDir tmp;
    writePhantomPopulation(tmp / "pop", {2, 9, PhantomLayout::Nifti, false, false, {}});
    EXPECT_TRUE(fs::exists(tmp / "pop" / "population.md"));
    const auto cases = discoverCases(tmp / "pop");
    ASSERT_EQ(cases.size(), 2u);
    for (int i = 0; i < 2; ++i) {
        const PhantomCase c = generatePhantom(9, i);
        const LabelledVolume v = loadCase(cases[i], SoiVocabulary::defaults(), StructureTable::defaults());
        EXPECT_EQ(v.name, c.id);
        EXPECT_TRUE(v.labels.voxels == c.labels.voxels);
        EXPECT_TRUE(v.ct.geom.sameGrid(c.ct.geom, 1e-5));
    }
}

TEST(PhantomLayout, ExistingOutputIsRefusedAndLeftAlone) {
    ScratchDir tmp;
    fs::create_directories(tmp / "pop");
    std::ofstream(tmp / "pop" / "mine.txt") << "mine";
    try {
        writePhantomPopulation(tmp / "pop", {1, 1, PhantomLayout::Nifti, false, false, {}});
        FAIL() << "an existing output folder must be refused";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("--force"), std::string::npos);
    }
    EXPECT_TRUE(fs::exists(tmp / "pop" / "mine.txt"));
    EXPECT_EQ(std::distance(fs::directory_iterator(tmp.path()), fs::directory_iterator()), 1) << "no staging left behind";
}
