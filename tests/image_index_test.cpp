// The image stage's HNSW index (retrieval/image_index.h) on a real phantom KB with builtin
// features: its candidates against the exact scan (recall@40, the SOIs retrieved), its
// round trip through the KB, and every way a stored index can be wrong (stale, another
// KB's, truncated or corrupt bytes) refused in one line with the KB file left as it was;
// and the loaded KB's image features, which the index's nodes point into.
#include <algorithm>
#include <fstream>
#include <set>
#include <sqlite3.h>
#include <sys/wait.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "design/kb_features.h"
#include "design/phantom_population.h"
#include "design/query_context.h"
#include "features/file_hash.h"
#include "kb/kb_build.h"
#include "retrieval/confidence.h"
#include "retrieval/image_index.h"
#include "retrieval/retrieval_kb.h"
#include "test_support.h"
#include "volume/volume_io.h"

namespace fs = std::filesystem;
using namespace cbr;
using namespace cbr::test;

namespace {

// A KB of four phantoms with builtin and band features, and a label map of one more
// phantom (named apart from the four) for `kb add`, made once; tests work on copies of the KB.
struct Fixture {
    fs::path population, extra, kb;
};

const fs::path& dataDir() {
    static ScratchDir dir;
    return dir.path();
}

const Fixture& fixture() {
    static const Fixture f = [] {
        Fixture x{dataDir() / "pop", dataDir() / "more" / "extra.json", dataDir() / "kb.sqlite"};
        writePhantomPopulation(x.population, {4, 21, PhantomLayout::Nifti, false, false, {}});
        writePhantomPopulation(dataDir() / "more", {1, 22, PhantomLayout::Nifti, false, false, {}});
        nlohmann::json map = nlohmann::json::parse(std::ifstream(dataDir() / "more" / "labels.json"));
        map["cases"] = {{"extra_000", map["cases"]["phantom_000"]}};
        std::ofstream(x.extra) << map.dump();
        KbBuildOptions o;
        o.progress = false;
        buildKb({x.population}, x.kb, o);
        KbStore kb = KbStore::open(x.kb, true);
        computeKbFeatures(kb, *makeExtractor(builtinExtractorSpec()), 16, false);
        computeKbBandFeatures(kb, false);
        return x;
    }();
    return f;
}

fs::path copyOfKb(const ScratchDir& tmp, const std::string& name = "kb.sqlite") {
    fs::copy_file(fixture().kb, tmp / name);
    return tmp / name;
}

std::string extractorOf(const fs::path& kb) { return KbStore::open(kb, false).extractors().front().id; }

void sql(const fs::path& db, const std::string& statement) {
    sqlite3* h = nullptr;
    ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(h, statement.c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(h);
    sqlite3_close(h);
}

std::string bytesOf(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

// A KB ray as a query: its own features, with its volume kept out.
IdFilter otherVolumes(const RetrievalKb& kb, std::size_t i) {
    return [&kb, v = kb.rays[i].volumeId](std::size_t id) { return kb.rays[id].volumeId != v; };
}

// The CLI line query both the stale and the damaged cases run.
std::string retrieveLine(const fs::path& kb) {
    const fs::path ct = fixture().extra.parent_path() / "phantom_000_ct.nii.gz";
    const Geometry g = readCtVolume(ct).geom;
    const Vec3 c = g.indexToPhysical({g.dims[0] / 2.0, g.dims[1] / 2.0, g.dims[2] / 2.0});
    return "retrieve --kb " + kb.string() + " --volume " + ct.string() + " --from -120," + std::to_string(c.y) + "," +
           std::to_string(c.z) + " --to 120," + std::to_string(c.y) + "," + std::to_string(c.z);
}

// A refused index: the query fails in one line naming the KB and the fault, the KB's bytes
// stay as they were, `kb check` reports it, and --exact-images still answers.
void expectRefused(const fs::path& kb, const std::string& fault) {
    const std::string before = sha256(bytesOf(kb));
    const RunResult r = runCbrtf(retrieveLine(kb));
    expectOneErrorLine(r, fault);
    EXPECT_NE(r.err.find(kb.string()), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("cbrtf kb index --kb"), std::string::npos) << r.err;
    const RunResult check = runCbrtf("kb check --kb " + kb.string());
    EXPECT_NE(check.exitCode, 0);
    EXPECT_NE(check.out.find(fault), std::string::npos) << check.out;
    EXPECT_EQ(runCbrtf(retrieveLine(kb) + " --exact-images").exitCode, 0);
    EXPECT_EQ(sha256(bytesOf(kb)), before) << "a refused index leaves the KB untouched";
}

}  // namespace

TEST(Retrieval, EachImagesFeaturesAreHeldOnce) {
    // Rays share their co-planar images: the loaded KB keeps one vector per distinct image,
    // and every ray reads exactly its own images' stored vectors.
    const KbStore store = KbStore::open(fixture().kb, false);
    const std::string extractor = extractorOf(fixture().kb);
    const RetrievalKb kb = loadRetrievalKb(store, extractor);
    const auto stored = store.features(extractor);
    std::set<std::int64_t> images;
    for (const KbRay& r : kb.rays) images.insert(r.ray.imageA), images.insert(r.ray.imageB);
    EXPECT_EQ(kb.imageFeatures.size(), images.size() * std::size_t(kb.dim));
    EXPECT_LT(images.size(), kb.size()) << "the fixture's rays share images";
    for (std::size_t i = 0; i < kb.size(); ++i) {
        const std::vector<float>& a = stored.at(kb.rays[i].ray.imageA);
        const std::vector<float>& b = stored.at(kb.rays[i].ray.imageB);
        ASSERT_TRUE(std::equal(a.begin(), a.end(), kb.featureA(i))) << "ray " << i;
        ASSERT_TRUE(std::equal(b.begin(), b.end(), kb.featureB(i))) << "ray " << i;
    }
}

TEST(Retrieval, ProfilesAndBandsAreHeldOnceAsStored) {
    // The loaded KB streams its rays: each intensity profile lives in `profiles` only (its
    // ray keeps no copy), and every ray's profile and band vectors are the stored ones.
    const KbStore store = KbStore::open(fixture().kb, false);
    const RetrievalKb kb = loadRetrievalKb(store, extractorOf(fixture().kb));
    const std::vector<KbRay> stored = store.rays();
    const auto bands = store.rayFeatures(kb.bandExtractorId);
    ASSERT_EQ(kb.size(), stored.size());
    ASSERT_TRUE(kb.hasBandFeatures());
    EXPECT_EQ(kb.profiles.samples.capacity(), kb.profiles.samples.size()) << "reserved, not grown";
    for (std::size_t i = 0; i < kb.size(); ++i) {
        EXPECT_EQ(kb.rays[i].ray.profile.intensity.capacity(), 0u) << "ray " << i;
        const auto p = kb.profiles[i];
        ASSERT_TRUE(std::equal(p.begin(), p.end(), stored[i].ray.profile.intensity.begin(), stored[i].ray.profile.intensity.end()))
            << "ray " << i;
        EXPECT_EQ(kb.rays[i].ray.profile.labels, stored[i].ray.profile.labels);
        const auto& [a, b] = bands.at(kb.rays[i].id);
        ASSERT_TRUE(std::equal(a.begin(), a.end(), kb.bandFeatureA(i))) << "ray " << i;
        ASSERT_TRUE(std::equal(b.begin(), b.end(), kb.bandFeatureB(i))) << "ray " << i;
    }
}

TEST(ImageIndex, RecallAt40AgainstTheExactScan) {
    const KbStore store = KbStore::open(fixture().kb, false);
    Retriever r(loadRetrievalKb(store, extractorOf(fixture().kb)));
    r.setImageIndex(ImageIndex::build(r.kb(), {}));
    const RetrievalKb& kb = r.kb();
    // A breadth well below an axis's 192 allowed rays, so the graph search has work to do.
    constexpr std::size_t kBreadth = 48;
    for (bool bands : {true, false}) {
        double hits = 0, total = 0;
        for (std::size_t i = 0; i < kb.size(); i += 3) {
            const Tiq q = rayTiq(kb, i);
            const auto exact = r.imageStage(q, 40, otherVolumes(kb, i), bands, true);
            const auto indexed = r.imageStage(q, 40, otherVolumes(kb, i), bands, false, kBreadth);
            ASSERT_EQ(indexed.size(), 40u);
            std::set<std::size_t> want;
            for (const auto& e : exact) want.insert(e.second);
            for (const auto& e : indexed) {
                hits += want.count(e.second);
                EXPECT_NE(kb.rays[e.second].volumeId, kb.rays[i].volumeId) << "the filter holds";
                EXPECT_EQ(kb.rays[e.second].ray.axis, q.axis);
            }
            total += 40;
        }
        EXPECT_GE(hits / total, 0.95) << (bands ? "fused" : "two-stage") << " distance";
    }
    Tiq noImages = rayTiq(kb, 0);
    noImages.featureA = nullptr;
    EXPECT_NE(errorOf([&] { r.imageStage(noImages, 40, {}, true); }).find("no image features"), std::string::npos);
}

TEST(ImageIndex, QueriesRetrieveTheExactScansSois) {
    ScratchDir tmp;
    const fs::path path = copyOfKb(tmp);
    {
        KbStore store = KbStore::open(path, true);
        const KbIndexReport rep = indexKb(store, "", {});
        EXPECT_EQ(rep.rays, 4u * 192);
        EXPECT_GT(rep.bytes, 0u);
    }
    const QueryContext c = openQueryContext(path, {true, "", {}, 1});
    const Retriever& r = *c.retriever;
    ASSERT_NE(r.imageIndex(), nullptr) << "a query context uses the stored index";
    EXPECT_EQ(openQueryContext(path, {true, "", {}, 1, true}).retriever->imageIndex(), nullptr) << "unless told not to";
    const RetrievalKb& kb = r.kb();
    for (RetrievalMethod m : {RetrievalMethod::fused, RetrievalMethod::twoStage, RetrievalMethod::cnn}) {
        RetrievalOptions exact{m, 40, 1, false, {}, true};
        RetrievalOptions indexed{m, 40, 1, false, {}, false, 48};
        double queries = 0, hitsExact = 0, hitsIndexed = 0, same = 0;
        for (std::size_t i = 0; i < kb.size(); i += 2) {
            const Tiq q = rayTiq(kb, i);
            const auto a = retrievedSois(kb, r.retrieve(q, exact, otherVolumes(kb, i)));
            const auto b = retrievedSois(kb, r.retrieve(q, indexed, otherVolumes(kb, i)));
            same += a == b;
            for (auto s : kb.rays[i].ray.sois) {
                ++queries;
                hitsExact += std::count(a.begin(), a.end(), s) > 0;
                hitsIndexed += std::count(b.begin(), b.end(), s) > 0;
            }
        }
        EXPECT_NEAR(hitsIndexed / queries, hitsExact / queries, 0.01) << "SOI recall, " << methodName(m);
        EXPECT_GE(same / double(kb.size() / 2), 0.95) << "the same SOI set, " << methodName(m);
    }
}

TEST(ImageIndex, RoundTripThroughTheKbKeepsTheGraph) {
    ScratchDir tmp;
    const fs::path path = copyOfKb(tmp);
    KbStore store = KbStore::open(path, true);
    const RetrievalKb kb = loadRetrievalKb(store, extractorOf(path));
    const auto built = ImageIndex::build(kb, {});
    const std::string uid = store.putImageIndex(built->toStored());
    EXPECT_EQ(uid, store.uid());
    EXPECT_EQ(uid.size(), 32u);
    const auto stored = store.imageIndex(kb.extractorId);
    ASSERT_TRUE(stored);
    EXPECT_EQ(stored->data, built->toStored().data) << "the stored bytes are the built index's";
    EXPECT_EQ(ImageIndex::build(kb, {})->toStored().data, stored->data) << "building is deterministic";
    const auto loaded = ImageIndex::load(*stored, uid, kb, path.string());
    for (std::size_t i = 0; i < kb.size(); i += 17) {
        const Tiq q = rayTiq(kb, i);
        EXPECT_EQ(loaded->candidates(q, true, 40, 48), built->candidates(q, true, 40, 48));
    }
    EXPECT_EQ(store.summary().imageIndexBytes.at(kb.extractorId), stored->data.size());
    EXPECT_DOUBLE_EQ(imageDistanceReference(kb, true, 256, loaded.get()).p99, imageDistanceReference(kb, true).p99)
        << "the far-from-KB yardstick through the index";
    for (const bool withBands : {false, true}) {
        // Stored with the index as the loaded graphs give it, to the bit.
        const DistanceReference want = imageDistanceReference(kb, withBands, kReferenceSamples, loaded.get());
        ASSERT_TRUE(loaded->reference(withBands));
        EXPECT_EQ(loaded->reference(withBands)->samples, want.samples);
        EXPECT_EQ(loaded->reference(withBands)->median, want.median);
        EXPECT_EQ(loaded->reference(withBands)->p99, want.p99);
    }
    EXPECT_GT(loaded->reference(true)->samples, 0u);
    // An index stored before the references were kept loads without them (the retriever then
    // computes them); one whose references are cut short is damaged.
    KbImageIndex older = *stored;
    nlohmann::json params = nlohmann::json::parse(older.params);
    params.erase("reference");
    older.params = params.dump();
    EXPECT_EQ(ImageIndex::load(older, uid, kb, path.string())->reference(true), nullptr);
    params["reference"] = {{"images", {{"samples", 3}, {"median", 1.0}}}};
    older.params = params.dump();
    const std::string e = errorOf([&] { ImageIndex::load(older, uid, kb, path.string()); });
    EXPECT_NE(e.find("distance reference is incomplete"), std::string::npos) << e;
    EXPECT_TRUE(imageIndexFaults(store).empty());
    EXPECT_EQ(store.putImageIndex(built->toStored()), uid) << "the KB keeps its uid";
}

TEST(ImageIndex, TheLoadedFeaturesAreResidentOnlyWhereRead) {
    // The KB's image and band features are mapped, not copied to the heap: loading them, and
    // loading the stored index (whose fingerprint reads every one), leaves them on disk.
    ScratchDir tmp;
    const fs::path path = copyOfKb(tmp);
    ASSERT_EQ(runCbrtf("kb index --quiet --kb " + path.string()).exitCode, 0);
    const KbStore store = KbStore::open(path, false);
    Retriever retriever(loadRetrievalKb(store, extractorOf(path)));
    ASSERT_TRUE(attachStoredImageIndex(retriever, store));
    const RetrievalKb& kb = retriever.kb();
    ASSERT_TRUE(kb.hasBandFeatures());
    // The far-from-KB yardsticks come with the index, not from 2 x 256 searches of the KB.
    EXPECT_GT(retriever.imageReference(true).samples, 0u);
    EXPECT_GT(retriever.imageReference(false).samples, 0u);
    for (const FeatureBlock* b : {&kb.imageFeatures, &kb.bandA, &kb.bandB}) EXPECT_EQ(residentKb(b->data()), 0);
    EXPECT_FALSE(retriever.imageIndex()->candidates(rayTiq(kb, 0), true, 40, 48).empty());
    EXPECT_GT(residentKb(kb.bandA.data()), 0) << "a query reads some bands";
}

TEST(ImageIndex, AnUnusableTemporaryDirectoryFailsTheQueryInOneLine) {
    ScratchDir tmp;
    const fs::path kb = copyOfKb(tmp), err = tmp / "err";
    const int status = std::system(("TMPDIR=/nonexistent/cbrtf-tmp " + cbrtfBinary() + " " + retrieveLine(kb) +
                                    " >/dev/null 2>" + err.string())
                                       .c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_NE(WEXITSTATUS(status), 0);
    const std::string message = bytesOf(err);
    EXPECT_EQ(message.rfind("cbrtf: error: ", 0), 0u) << message;
    EXPECT_EQ(std::count(message.begin(), message.end(), '\n'), 1) << message;
    EXPECT_NE(message.find("temporary directory"), std::string::npos) << message;
    EXPECT_NE(message.find("/nonexistent/cbrtf-tmp"), std::string::npos) << message;
}

TEST(ImageIndex, StaleAfterAddingAVolume) {
    ScratchDir tmp;
    const fs::path kb = copyOfKb(tmp);
    ASSERT_EQ(runCbrtf("kb index --quiet --kb " + kb.string()).exitCode, 0);
    EXPECT_EQ(runCbrtf(retrieveLine(kb)).exitCode, 0);
    const RunResult add = runCbrtf("kb add --quiet --kb " + kb.string() + " " + fixture().extra.string());
    ASSERT_EQ(add.exitCode, 0) << add.err;
    EXPECT_NE(add.err.find("cbrtf kb index --kb"), std::string::npos) << "kb add says the index no longer matches";
    ASSERT_EQ(runCbrtf("kb features --quiet --builtin --kb " + kb.string()).exitCode, 0);
    expectRefused(kb, "is stale");
    // Rebuilt, it is fresh again.
    const RunResult again = runCbrtf("kb index --quiet --kb " + kb.string());
    ASSERT_EQ(again.exitCode, 0) << again.err;
    EXPECT_NE(again.out.find("960 rays"), std::string::npos) << again.out;
    EXPECT_EQ(runCbrtf(retrieveLine(kb)).exitCode, 0);
    EXPECT_EQ(runCbrtf("kb check --kb " + kb.string()).exitCode, 0);
}

TEST(ImageIndex, StaleAfterReplacingFeatures) {
    ScratchDir tmp;
    const fs::path kb = copyOfKb(tmp);
    ASSERT_EQ(runCbrtf("kb index --quiet --kb " + kb.string()).exitCode, 0);
    const std::string id = extractorOf(kb);
    {
        KbStore store = KbStore::open(kb, true);
        const auto features = store.features(id);
        std::vector<std::pair<std::int64_t, std::vector<float>>> rows(features.begin(), features.end());
        rows[3].second[0] += 1;
        store.putFeatures(store.extractors().front(), rows);
    }
    expectRefused(kb, "is stale");
    // So do band features changed behind the index's back.
    ASSERT_EQ(runCbrtf("kb index --quiet --kb " + kb.string()).exitCode, 0);
    sql(kb, "UPDATE ray_features SET vec_a = vec_b WHERE ray_id = (SELECT min(ray_id) FROM ray_features)");
    expectRefused(kb, "is stale");
}

TEST(ImageIndex, AnotherKbsIndexIsRefused) {
    ScratchDir tmp;
    const fs::path mine = copyOfKb(tmp, "mine.sqlite"), other = copyOfKb(tmp, "other.sqlite");
    ASSERT_EQ(runCbrtf("kb index --quiet --kb " + other.string()).exitCode, 0);
    sql(mine, "ATTACH '" + other.string() + "' AS o; INSERT INTO image_index SELECT * FROM o.image_index;");
    expectRefused(mine, "was built for another KB");
    // A copy of an indexed KB is the same KB: its index serves it.
    fs::copy_file(other, tmp / "copy.sqlite");
    EXPECT_EQ(runCbrtf(retrieveLine(tmp / "copy.sqlite")).exitCode, 0);
}

TEST(ImageIndex, TruncatedOrCorruptBytesAreRefused) {
    ScratchDir tmp;
    const fs::path kb = copyOfKb(tmp);
    ASSERT_EQ(runCbrtf("kb index --quiet --kb " + kb.string()).exitCode, 0);
    sql(kb, "CREATE TABLE good AS SELECT data FROM image_index");
    const std::vector<std::pair<std::string, std::string>> damage{
        {"substr(data, 1, length(data) / 2)", "truncated"},
        {"substr(data, 1, 20)", "cut short"},
        {"zeroblob(0)", "cut short"},
        {"substr(data, 1, 1000) || randomblob(1) || substr(data, 1002)", "checksum"},
        {"data || x'00'", "beyond its graphs"},
        {"x'00112233'", "cut short"},
    };
    for (const auto& [expr, fault] : damage) {
        SCOPED_TRACE(expr);
        sql(kb, "UPDATE image_index SET data = (SELECT " + expr + " FROM good)");
        expectRefused(kb, fault);
    }
}

TEST(ImageIndex, BadIndexArgumentsAreOneLine) {
    ScratchDir tmp;
    const fs::path kb = copyOfKb(tmp);
    const std::string before = sha256(bytesOf(kb));
    expectOneErrorLine(runCbrtf("kb index --kb " + (tmp / "missing.sqlite").string()), "missing.sqlite");
    expectOneErrorLine(runCbrtf("kb index --quiet --extractor nope --kb " + kb.string()), "nope");
    EXPECT_NE(runCbrtf("kb index --quiet --links 1 --kb " + kb.string()).exitCode, 0);
    EXPECT_NE(runCbrtf("kb index --quiet --ef-construction 0 --kb " + kb.string()).exitCode, 0);
    EXPECT_NE(runCbrtf("kb index --quiet --links many --kb " + kb.string()).exitCode, 0);
    EXPECT_EQ(sha256(bytesOf(kb)), before);
    KbStore::create(tmp / "bare.sqlite", SoiVocabulary::defaults(), RayParams{});
    expectOneErrorLine(runCbrtf("kb index --quiet --kb " + (tmp / "bare.sqlite").string()), "kb features");
    EXPECT_TRUE(KbStore::open(tmp / "bare.sqlite", false).imageIndexExtractors().empty());
}
