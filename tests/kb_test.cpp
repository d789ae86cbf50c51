// The knowledge database: round trip of volumes, images and rays; refusing files that are
// not KBs or of another schema; and a build killed mid-way leaving the previous KB intact.
#include <csignal>
#include <fstream>
#include <sqlite3.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#include <gtest/gtest.h>

#include "core/error.h"
#include "design/kb_features.h"
#include "features/band_features.h"
#include "retrieval/retrieval_kb.h"
#include "kb/kb_build.h"
#include "kb/kb_info.h"
#include "design/phantom_population.h"
#include "rays/ray_grid.h"
#include "test_support.h"
#include "volume/dataset.h"
#include "volume/intensity_stats.h"

namespace fs = std::filesystem;
using namespace cbr;
using namespace cbr::test;

namespace {

// A small population on disk, made once for the whole suite.
const fs::path& population() {
    static ScratchDir dir;
    static const fs::path p = [] {
        writePhantomPopulation(dir / "pop", {4, 11, PhantomLayout::Nifti, false, false, {}});
        return dir / "pop";
    }();
    return p;
}

void sql(const fs::path& db, const char* statement) {
    sqlite3* h = nullptr;
    ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(h, statement, nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(h);
    sqlite3_close(h);
}

}  // namespace

TEST(Kb, RoundTripKeepsRaysImagesAndStatistics) {
    ScratchDir tmp;
    KbBuildOptions opt;
    opt.progress = false;
    const auto report = buildKb({population()}, tmp / "kb.sqlite", opt);
    EXPECT_EQ(report.added, 4);
    EXPECT_FALSE(fs::exists(partialPath(tmp / "kb.sqlite")));
    const KbStore kb = KbStore::open(tmp / "kb.sqlite", false);
    const KbSummary s = kb.summary();
    EXPECT_EQ(s.volumes, 4);
    EXPECT_EQ(s.rays, 4 * 192);
    EXPECT_EQ(s.schemaVersion, kKbSchemaVersion);

    const auto cases = discoverCases(population());
    const LabelledVolume v = loadCase(cases.at(2), kb.vocab(), StructureTable::defaults());
    const VolumeRays expected = extractRays(v.ct, v.labels, kb.vocab(), kb.params());
    const auto record = kb.findVolume(v.name);
    ASSERT_TRUE(record);
    EXPECT_TRUE(record->geom.sameGrid(v.ct.geom, 1e-9));
    const auto stats = intensityStatsByLabel(v.ct, v.labels);
    ASSERT_EQ(record->stats.size(), stats.size());
    for (std::size_t i = 0; i < stats.size(); ++i) {
        EXPECT_EQ(record->stats[i].voxels, stats[i].voxels);
        EXPECT_DOUBLE_EQ(record->stats[i].p50, stats[i].p50);
    }
    std::vector<KbRay> rays;
    for (auto& r : kb.rays())
        if (r.volumeId == record->id) rays.push_back(std::move(r));
    ASSERT_EQ(rays.size(), expected.rays.size());
    for (std::size_t i = 0; i < rays.size(); ++i) {
        const RayRecord& a = rays[i].ray;
        const RayRecord& b = expected.rays[i];
        EXPECT_EQ(a.axis, b.axis);
        EXPECT_EQ(a.profile.intensity, b.profile.intensity);
        EXPECT_EQ(a.profile.labels, b.profile.labels);
        EXPECT_EQ(a.sois, b.sois);
        EXPECT_NEAR(norm(a.profile.entryMm - b.profile.entryMm), 0, 1e-9);
        const SliceImage im = kb.image(a.imageB);
        const SliceImage& ref = expected.images[b.imageB];
        EXPECT_EQ(im.normalAxis, ref.normalAxis);
        EXPECT_EQ(im.sliceIndex, ref.sliceIndex);
        ASSERT_EQ(im.pixels.size(), ref.pixels.size());
        for (std::size_t p = 0; p < im.pixels.size(); p += 97) ASSERT_EQ(im.pixels[p], std::round(ref.pixels[p]));
    }
    // kb add of a volume already present changes nothing.
    const auto again = addToKb({population()}, tmp / "kb.sqlite", false);
    EXPECT_EQ(again.added, 0);
    EXPECT_EQ(again.skipped, 4);
    EXPECT_EQ(KbStore::open(tmp / "kb.sqlite", false).summary().rays, 4 * 192);
    EXPECT_NE(soiOccurrenceLine(s).find("artery "), std::string::npos);
}

TEST(Kb, AddExtendsAnExistingKb) {
    ScratchDir tmp;
    KbStore::create(tmp / "kb.sqlite", SoiVocabulary::defaults(), RayParams{});
    EXPECT_EQ(KbStore::open(tmp / "kb.sqlite", false).summary().volumes, 0);
    EXPECT_EQ(addToKb({population()}, tmp / "kb.sqlite", false).added, 4);
    EXPECT_EQ(KbStore::open(tmp / "kb.sqlite", false).summary().volumes, 4);
}

TEST(Kb, RefusesFilesThatAreNotKbs) {
    ScratchDir tmp;
    EXPECT_NE(errorOf([&] { KbStore::open(tmp / "none.sqlite", false); }).find("no such KB file"), std::string::npos);
    std::ofstream(tmp / "text.sqlite") << "just some text that is long enough to look like a header................";
    EXPECT_NE(errorOf([&] { KbStore::open(tmp / "text.sqlite", false); }).find("not an SQLite database"), std::string::npos);
    sql(tmp / "other.sqlite", "CREATE TABLE t(x)");
    EXPECT_NE(errorOf([&] { KbStore::open(tmp / "other.sqlite", false); }).find("not a cbrtf KB"), std::string::npos);
    KbStore::create(tmp / "old.sqlite", SoiVocabulary::defaults(), RayParams{});
    sql(tmp / "old.sqlite", "UPDATE meta SET value = '99' WHERE key = 'schema_version'");
    const std::string e = errorOf([&] { KbStore::open(tmp / "old.sqlite", false); });
    EXPECT_NE(e.find("schema version 99"), std::string::npos) << e;
    EXPECT_NE(e.find("old.sqlite"), std::string::npos) << e;
    // A KB of schema 2 holds rays in voxel order: it must be rebuilt, and the message says how.
    sql(tmp / "old.sqlite", "UPDATE meta SET value = '2' WHERE key = 'schema_version'");
    const std::string v2 = errorOf([&] { KbStore::open(tmp / "old.sqlite", false); });
    EXPECT_NE(v2.find("schema version 2"), std::string::npos) << v2;
    EXPECT_NE(v2.find("cbrtf kb build --force"), std::string::npos) << v2;
}

TEST(Kb, BuildRefusesAnExistingOutputUnlessForced) {
    ScratchDir tmp;
    std::ofstream(tmp / "kb.sqlite") << "keep me";
    KbBuildOptions opt;
    opt.progress = false;
    EXPECT_NE(errorOf([&] { buildKb({population()}, tmp / "kb.sqlite", opt); }).find("--force"), std::string::npos);
    std::ifstream in(tmp / "kb.sqlite");
    std::string content;
    std::getline(in, content);
    EXPECT_EQ(content, "keep me");
}

TEST(Kb, KilledBuildLeavesThePreviousKbAndResumes) {
    ScratchDir tmp;
    const fs::path kb = tmp / "kb.sqlite";
    // The previous KB: one volume.
    const auto cases = discoverCases(population());
    {
        KbBuildOptions opt;
        opt.progress = false;
        KbStore first = KbStore::create(kb, opt.vocab, opt.params);
        const LabelledVolume v = loadCase(cases[0], first.vocab(), StructureTable::defaults());
        first.addVolume(v.name, v.source, v.ct.geom, intensityStatsByLabel(v.ct, v.labels),
                        extractRays(v.ct, v.labels, first.vocab(), first.params()));
    }
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
        const std::string bin = cbrtfBinary();
        const std::string pop = population().string();
        const std::string out = kb.string();
        ::freopen("/dev/null", "w", stderr);
        ::freopen("/dev/null", "w", stdout);
        execl(bin.c_str(), bin.c_str(), "kb", "build", "--force", "--quiet", "--out", out.c_str(), pop.c_str(), nullptr);
        _exit(127);
    }
    // Kill it as soon as the partial KB holds a committed volume.
    const fs::path partial = partialPath(kb);
    bool killed = false, exited = false;
    int status = 0;
    for (int i = 0; i < 60000 && !killed && !exited; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        exited = waitpid(child, &status, WNOHANG) == child;
        if (!fs::exists(partial)) continue;
        try {
            if (KbStore::open(partial, false).summary().volumes >= 1) {
                ::kill(child, SIGKILL);
                killed = true;
            }
        } catch (const Error&) {  // busy or still being created
        }
    }
    if (!exited) waitpid(child, &status, 0);
    ASSERT_TRUE(killed) << "the build ended (status " << status << ") before it could be killed";
    ASSERT_TRUE(WIFSIGNALED(status));

    const KbSummary previous = KbStore::open(kb, false).summary();
    EXPECT_EQ(previous.volumes, 1) << "the previous KB must be untouched";
    EXPECT_EQ(previous.rays, 192);
    const std::int64_t done = KbStore::open(partial, false).summary().volumes;
    EXPECT_GE(done, 1);
    EXPECT_LT(done, 4);

    KbBuildOptions opt;
    opt.force = true;
    opt.progress = false;
    const auto report = buildKb({population()}, kb, opt);
    EXPECT_EQ(report.skipped, done);
    EXPECT_EQ(report.added, 4 - done);
    EXPECT_EQ(KbStore::open(kb, false).summary().volumes, 4);
    EXPECT_FALSE(fs::exists(partial));
}

namespace {

// A new KB holding the second patient of the shared test population.
KbStore kbWithOnePatient(const fs::path& path) {
    KbStore kb = KbStore::create(path, SoiVocabulary::defaults(), RayParams{});
    const auto cases = discoverCases(population());
    const LabelledVolume v = loadCase(cases[1], kb.vocab(), StructureTable::defaults());
    kb.addVolume(v.name, v.source, v.ct.geom, intensityStatsByLabel(v.ct, v.labels),
                 extractRays(v.ct, v.labels, kb.vocab(), kb.params()));
    return kb;
}

}  // namespace

TEST(Kb, FeaturesAreStoredPerExtractor) {
    ScratchDir tmp;
    KbStore kb = kbWithOnePatient(tmp / "kb.sqlite");
    const auto ids = kb.imageIds();
    ASSERT_FALSE(ids.empty());
    EXPECT_NE(errorOf([&] { kb.features("cnn-a"); }).find("no features for extractor 'cnn-a'"), std::string::npos);
    std::vector<std::pair<std::int64_t, std::vector<float>>> a, b;
    for (auto id : ids) {
        a.push_back({id, {float(id), 1, 2}});
        b.push_back({id, {float(-id)}});
    }
    kb.putFeatures({"cnn-a", 3, "test a", "{}"}, a);
    kb.putFeatures({"cnn-b", 1, "test b", "{}"}, b);
    EXPECT_EQ(kb.features("cnn-a").at(ids[0]), (std::vector<float>{float(ids[0]), 1, 2}));
    EXPECT_EQ(kb.features("cnn-b").at(ids.back()), (std::vector<float>{-float(ids.back())}));
    a[0].second = {0, 0};
    EXPECT_NE(errorOf([&] { kb.putFeatures({"cnn-a", 3, "", "{}"}, a); }).find("has 2 values"), std::string::npos);
    EXPECT_EQ(kb.features("cnn-a").size(), ids.size()) << "a refused write changes nothing";
    EXPECT_EQ(kb.summary().featuresPerExtractor.at("cnn-b"), std::int64_t(ids.size()));
}

TEST(Kb, RayFeaturesAreStoredPerRayAndKeptApartFromImageFeatures) {
    ScratchDir tmp;
    KbStore kb = kbWithOnePatient(tmp / "kb.sqlite");
    EXPECT_TRUE(storedBandExtractor(kb).empty());
    const std::size_t n = computeKbBandFeatures(kb, false);
    EXPECT_EQ(n, kb.rays().size());
    const std::string id = storedBandExtractor(kb);
    EXPECT_EQ(id, BandExtractor().info().id);
    EXPECT_TRUE(kb.extractors().empty()) << "band features are not an image extractor";
    const auto stored = kb.rayFeatures(id);
    ASSERT_EQ(stored.size(), n);
    const KbRay first = kb.rays().front();
    EXPECT_EQ(stored.at(first.id).first.size(), std::size_t(BuiltinExtractor::kDim));
    EXPECT_NE(stored.at(first.id).first, stored.at(first.id).second) << "the two co-planar bands differ";
    EXPECT_NE(stored.at(first.id).first, stored.at(kb.rays()[1].id).first) << "each ray gets its own bands";
    EXPECT_NE(errorOf([&] { kb.putRayFeatures({"x", 3, "", "{}"}, {{first.id, {1, 2}, {1, 2, 3}}}); }).find("do not have"),
              std::string::npos);
    EXPECT_EQ(kb.summary().featuresPerExtractor.at(id), std::int64_t(n));
}
