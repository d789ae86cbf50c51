// Bad inputs an adversarial user tried (issue 12): damaged KBs, memory bombs, volumes whose
// header and data disagree, silently wrong geometry, resumes over another input set. Each
// ends in one error line naming the file and the fault, never a crash or a wrong answer.
#include <fstream>
#include <sqlite3.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "kb/kb_build.h"
#include "kb/kb_store.h"
#include "test_support.h"
#include "volume/dicom_series.h"
#include "volume/volume_io.h"

namespace fs = std::filesystem;
using namespace cbr;
using namespace cbr::test;

namespace {

void sql(const fs::path& db, const std::string& statement) {
    sqlite3* h = nullptr;
    ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(h, statement.c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(h);
    sqlite3_close(h);
}

// Three phantoms, their KB with builtin image and band features, and a line across one.
struct Fixture {
    ScratchDir dir;
    fs::path pop = dir / "pop", kb = dir / "kb.sqlite";
    std::string line;
    Fixture() {
        EXPECT_EQ(runCbrtf("phantom --count 3 --seed 6 --quiet --out " + pop.string()).exitCode, 0);
        EXPECT_EQ(runCbrtf("kb build --quiet --out " + kb.string() + " " + pop.string()).exitCode, 0);
        EXPECT_EQ(runCbrtf("kb features --quiet --builtin --kb " + kb.string()).exitCode, 0);
        const fs::path ct = pop / "phantom_001_ct.nii.gz";
        const Geometry g = readCtVolume(ct).geom;
        const Vec3 c = g.indexToPhysical({g.dims[0] / 2.0, g.dims[1] * 0.6, g.dims[2] / 2.0});
        line = " --volume " + ct.string() + " --from -200," + std::to_string(c.y) + "," + std::to_string(c.z) + " --to 200," +
               std::to_string(c.y) + "," + std::to_string(c.z);
    }
};

const Fixture& fixture() {
    static const Fixture f;
    return f;
}

// A copy of the fixture's KB with `statement` applied.
fs::path tampered(const ScratchDir& tmp, const std::string& statement) {
    const fs::path copy = tmp / "kb.sqlite";
    fs::copy_file(fixture().kb, copy, fs::copy_options::overwrite_existing);
    sql(copy, statement);
    return copy;
}

}  // namespace

TEST(Hardening, DamagedKbRowsAreOneErrorNamingTheTable) {
    const struct {
        const char* statement;
        const char* table;
    } cases[] = {
        {"update features set vec = x'010203' where rowid = (select min(rowid) from features)", "table features"},
        {"update rays set labels = x'01' where id = (select min(id) from rays)", "table rays"},
        {"update rays set intensity = substr(intensity, 1, 4) where id = (select min(id) from rays)", "table rays"},
        {"update rays set labels = x'fa' || substr(labels, 2) where id = (select min(id) from rays)", "vocabulary"},
        {"update ray_features set vec_a = x'00' where rowid = (select min(rowid) from ray_features)", "table ray_features"},
        {"update volumes set geometry = '{}' where id = (select min(id) from volumes)", "table volumes"},
        {"update rays set sois = 'nerve' where id = (select min(id) from rays)", "'nerve'"},
    };
    for (const auto& c : cases) {
        ScratchDir tmp;
        const fs::path kb = tampered(tmp, c.statement);
        const fs::path tf = tmp / "tf.json";
        const RunResult r = runCbrtf("query --kb " + kb.string() + fixture().line + " --out " + tf.string());
        expectOneErrorLine(r, c.table);
        EXPECT_NE(r.err.find(kb.string()), std::string::npos) << r.err;
        EXPECT_FALSE(fs::exists(tf)) << c.statement;
        const RunResult check = runCbrtf("kb check --kb " + kb.string());
        EXPECT_NE(check.exitCode, 0) << c.statement;
        EXPECT_NE(check.out.find(c.table), std::string::npos) << check.out;
    }
}

TEST(Hardening, KbCheckPassesAnIntactKbAndFindsZeroedPages) {
    const RunResult ok = runCbrtf("kb check --kb " + fixture().kb.string());
    EXPECT_EQ(ok.exitCode, 0) << ok.err;
    EXPECT_NE(ok.out.find("no faults"), std::string::npos) << ok.out;

    ScratchDir tmp;
    const fs::path kb = tmp / "kb.sqlite";
    fs::copy_file(fixture().kb, kb);
    {
        std::fstream f(kb, std::ios::in | std::ios::out | std::ios::binary);
        const std::string zeros(4096, '\0');
        const std::uintmax_t pages = fs::file_size(kb) / 4096;
        for (std::uintmax_t p = pages / 3; p < pages / 3 + 50; ++p) {
            f.seekp(std::streamoff(p * 4096));
            f.write(zeros.data(), std::streamsize(zeros.size()));
        }
    }
    const RunResult q = runCbrtf("query --kb " + kb.string() + fixture().line + " --out " + (tmp / "tf.json").string());
    expectOneErrorLine(q, "damaged");
    const RunResult check = runCbrtf("kb check --kb " + kb.string());
    EXPECT_NE(check.exitCode, 0);
    EXPECT_NE(check.out.find("SQLite"), std::string::npos) << check.out;
}

TEST(Hardening, AddThenFeaturesCoversTheNewRays) {
    ScratchDir tmp;
    const fs::path kb = tmp / "kb.sqlite";
    ASSERT_EQ(runCbrtf("phantom --count 1 --seed 8 --quiet --out " + (tmp / "more").string()).exitCode, 0);
    {  // the new patient under a name of its own (the fixture has a phantom_000 too)
        nlohmann::json labels = nlohmann::json::parse(std::ifstream(tmp / "more" / "labels.json"));
        labels["cases"]["extra_patient"] = labels["cases"]["phantom_000"];
        labels["cases"].erase("phantom_000");
        std::ofstream(tmp / "more" / "labels.json") << labels.dump();
    }
    fs::copy_file(fixture().kb, kb);
    ASSERT_EQ(runCbrtf("kb add --quiet --kb " + kb.string() + " " + (tmp / "more").string()).exitCode, 0);
    ASSERT_EQ(runCbrtf("kb features --quiet --builtin --kb " + kb.string()).exitCode, 0);
    const RunResult check = runCbrtf("kb check --kb " + kb.string());
    EXPECT_EQ(check.exitCode, 0) << check.out << check.err;
    const RunResult r = runCbrtf("retrieve --kb " + kb.string() + fixture().line);
    EXPECT_EQ(r.exitCode, 0) << r.err;
}

TEST(Hardening, AResumeNeverMixesInAnotherInputSet) {
    ScratchDir tmp;
    const fs::path kb = tmp / "kb.sqlite", other = tmp / "other";
    ASSERT_EQ(runCbrtf("phantom --count 1 --seed 9 --quiet --out " + other.string()).exitCode, 0);
    // What a build of the fixture's phantoms killed part-way leaves: a partial KB of one of them.
    fs::copy_file(fixture().kb, partialPath(kb));
    KbBuildOptions o;
    o.progress = false;
    o.force = true;
    buildKb({other}, kb, o);
    const auto volumes = KbStore::open(kb, false).volumes();
    ASSERT_EQ(volumes.size(), 1u);
    EXPECT_NE(volumes[0].source.find("other"), std::string::npos) << volumes[0].source;
}

TEST(Hardening, ALabelMapOfThousandsOfCasesStaysSmall) {
    ScratchDir tmp;
    nlohmann::json j = {{"soi", {{"1", "liver"}}}, {"cases", nlohmann::json::object()}};
    for (int i = 0; i < 5000; ++i)
        j["cases"]["case_" + std::to_string(i)] = {{"files", {{"ct", "ct_" + std::to_string(i) + ".nii.gz"}, {"soi", "l.nii.gz"}}}};
    std::ofstream(tmp / "labels.json") << j.dump();
    // Under a 3 GB address-space limit: a copy of the map per case needed more than 7.8 GB.
    const RunResult r = runCbrtf("kb build --quiet --out " + (tmp / "kb.sqlite").string() + " " + (tmp / "labels.json").string());
    expectOneErrorLine(r, "no such file");
    const std::string limited = "prlimit --as=3000000000 " + cbrtfBinary() + " kb build --quiet --out " +
                                (tmp / "kb2.sqlite").string() + " " + (tmp / "labels.json").string() + " 2>&1";
    FILE* p = popen(limited.c_str(), "r");
    ASSERT_NE(p, nullptr);
    std::string out;
    for (char buf[512]; fgets(buf, sizeof buf, p);) out += buf;
    pclose(p);
    EXPECT_NE(out.find("no such file"), std::string::npos) << out;
    EXPECT_EQ(out.find("memory"), std::string::npos) << out;
}

TEST(Hardening, LabelMapAndTfFilesOfTheWrongShapeNameTheirFault) {
    ScratchDir tmp;
    std::ofstream(tmp / "labels.json") << R"({"soi": {"1": "liver"}, "cases": {"a": {"files": {"ct": 7, "soi": "l.nii.gz"}}}})";
    expectOneErrorLine(runCbrtf("kb build --out " + (tmp / "kb.sqlite").string() + " " + (tmp / "labels.json").string()),
                       "files.ct must be a file name");
    nlohmann::json tf = {{"format", "cbrtf-transfer-function"}, {"version", 1}, {"components", nlohmann::json::array()}};
    for (int i = 0; i < 100000; ++i) tf["components"].push_back(i);
    std::ofstream(tmp / "tf.json") << tf.dump();
    expectOneErrorLine(runCbrtf("tf export --tf " + (tmp / "tf.json").string() + " --out " + (tmp / "tf.vp").string()),
                       "at most 256 components");
}

namespace {

// A small CT written as uncompressed NIfTI, its header then patched at `offset`.
fs::path patchedNifti(const ScratchDir& tmp, std::size_t offset, float value) {
    const fs::path p = tmp / "v.nii";
    writeVolume(rampVolume(makeGeometry({8, 8, 8}, {1, 1, 1}), {1, 0, 0}, 0), p);
    std::fstream f(p, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(std::streamoff(offset));
    f.write(reinterpret_cast<const char*>(&value), sizeof value);
    return p;
}

void writeText(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

}  // namespace

TEST(Hardening, NiftiSpacingAndOffsetMustBeSane) {
    for (const float bad : {0.0f, -1.0f, std::numeric_limits<float>::quiet_NaN()}) {
        ScratchDir tmp;
        EXPECT_NE(errorOf([&] { readCtVolume(patchedNifti(tmp, 80, bad)); }).find("pixdim[1]"), std::string::npos) << bad;
    }
    ScratchDir tmp;
    EXPECT_NE(errorOf([&] { readCtVolume(patchedNifti(tmp, 108, -1000)); }).find("vox_offset"), std::string::npos);
    ScratchDir huge;  // bench/fuzz.sh's first find: the conversion of this offset overflowed
    EXPECT_NE(errorOf([&] { readCtVolume(patchedNifti(huge, 108, 2.5353e30f)); }).find("past any plausible"), std::string::npos);
    ScratchDir good;
    EXPECT_EQ(errorOf([&] { readCtVolume(patchedNifti(good, 80, 2.0f)); }), "");
}

TEST(Hardening, RawDataMustBeWholeAndBesideItsHeader) {
    ScratchDir tmp;
    writeText(tmp / "data.raw", std::string(8192, '\0'));
    const std::string head = "ObjectType = Image\nNDims = 3\nDimSize = 200 200 200\nElementType = MET_SHORT\n";
    writeText(tmp / "short.mhd", head + "ElementDataFile = data.raw\n");
    EXPECT_NE(errorOf([&] { readCtVolume(tmp / "short.mhd"); }).find("cut short"), std::string::npos);
    writeText(tmp / "elsewhere.mhd", head + "ElementDataFile = /etc/passwd\n");
    EXPECT_NE(errorOf([&] { readCtVolume(tmp / "elsewhere.mhd"); }).find("not a file beside it"), std::string::npos);
    writeText(tmp / "up.mhd", head + "ElementDataFile = ../data.raw\n");
    EXPECT_NE(errorOf([&] { readCtVolume(tmp / "up.mhd"); }).find("not a file beside it"), std::string::npos);
    writeText(tmp / "local.mha", head + "ElementDataFile = LOCAL\n" + std::string(100, '\0'));
    EXPECT_NE(errorOf([&] { readCtVolume(tmp / "local.mha"); }).find("cut short"), std::string::npos);
}

TEST(Hardening, VolumesOverTheVoxelLimitAreRefusedBeforeReading) {
    ScratchDir tmp;
    writeText(tmp / "big.mhd",
              "ObjectType = Image\nNDims = 3\nDimSize = 1024 1024 512\nElementType = MET_SHORT\nElementDataFile = big.raw\n");
    writeText(tmp / "big.raw", std::string(1024, '\0'));
    const std::string convert = "convert --in " + (tmp / "big.mhd").string() + " --out " + (tmp / "o.nii.gz").string();
    expectOneErrorLine(runCbrtf(convert), "more than the limit");
    // Raised, the limit lets the header through to the next check.
    expectOneErrorLine(runCbrtf(convert + " --max-voxels 600000000"), "cut short");
    const fs::path nii = tmp / "v.nii.gz";
    writeVolume(rampVolume(makeGeometry({20, 20, 20}, {1, 1, 1}), {1, 0, 0}, 0), nii);
    const RunResult r = runCbrtf("convert --max-voxels 7999 --in " + nii.string() + " --out " + (tmp / "o.nii.gz").string());
    expectOneErrorLine(r, "8000 voxels");
    EXPECT_FALSE(fs::exists(tmp / "o.nii.gz"));
}

TEST(Hardening, DicomFoldersWithTwoSeriesOrMissingSlicesAreRefused) {
    const CtVolume ct = rampVolume(makeGeometry({16, 16, 24}, {1, 1, 2}), {0, 0, 1}, 0);
    ScratchDir tmp;
    for (const char* s : {"a", "b"}) {
        fs::create_directories(tmp / s);
        writeDicomSeries(ct, tmp / s, {"P", "P", std::uint64_t(s[0]), s});
    }
    fs::create_directories(tmp / "two");
    for (const char* s : {"a", "b"})
        for (const auto& f : fs::directory_iterator(tmp / s)) fs::copy_file(f.path(), tmp / "two" / (std::string(s) + f.path().filename().string()));
    EXPECT_NE(errorOf([&] { readCtVolume(tmp / "two"); }).find("2 DICOM series"), std::string::npos);
    EXPECT_EQ(errorOf([&] { readCtVolume(tmp / "a"); }), "");
    for (int k = 8; k < 19; ++k) fs::remove(tmp / "a" / ("image_" + std::to_string(k)));
    EXPECT_NE(errorOf([&] { readCtVolume(tmp / "a"); }).find("slices are missing"), std::string::npos);
}

TEST(Hardening, ItkAndGdcmPrintNoWarningsOnCbrtfsOwnDicom) {
    ScratchDir tmp;
    ASSERT_EQ(runCbrtf("phantom --count 1 --seed 3 --layout ircadb --quiet --out " + (tmp / "ir").string()).exitCode, 0);
    const RunResult r = runCbrtf("kb build --quiet --out " + (tmp / "kb.sqlite").string() + " " + (tmp / "ir").string());
    EXPECT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(r.err.find("WARNING"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("Warning"), std::string::npos) << r.err;
}
