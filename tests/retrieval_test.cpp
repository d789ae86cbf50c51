// Retrieval and the evaluation protocol on a hand-made KB whose answers are known.
#include <gtest/gtest.h>

#include "core/error.h"
#include "retrieval/confidence.h"
#include "retrieval/eval_report.h"
#include "retrieval/evaluation.h"
#include "retrieval/retrieval.h"
#include "test_support.h"

using namespace cbr;
using namespace cbr::test;

namespace {

const SoiVocabulary kVocab = SoiVocabulary::defaults();
std::uint8_t soi(const char* name) { return *kVocab.find(name); }

RayRecord ray(int axis, std::vector<float> profile, std::vector<std::uint8_t> sois) {
    RayRecord r;
    r.axis = axis;
    r.profile.intensity = std::move(profile);
    r.profile.labels.assign(r.profile.intensity.size(), SoiVocabulary::kOther);
    r.profile.labels[0] = sois.empty() ? SoiVocabulary::kOther : sois[0];
    r.sois = std::move(sois);
    r.imageA = 0;
    r.imageB = 1;
    return r;
}

VolumeRays volumeRays(std::vector<RayRecord> rays) {
    VolumeRays v;
    for (int n : {1, 2}) {
        SliceImage im;
        im.width = im.height = 2;
        im.normalAxis = n;
        im.sliceIndex = 0;
        im.pixels.assign(4, 0);
        v.images.push_back(im);
    }
    v.rays = std::move(rays);
    return v;
}

// Two volumes with two rays each: A1 ~ B1 (liver), A2 ~ B2 (bone; B2 also lung).
void makeKb(const std::filesystem::path& path) {
    KbStore kb = KbStore::create(path, kVocab, RayParams{});
    const Geometry g = makeGeometry({4, 4, 4}, {1, 1, 1});
    const std::vector<float> p{0, 100, 100, 100, 0}, q{-800, -800, 500, 500, -800};
    kb.addVolume("A", "a", g, {}, volumeRays({ray(0, p, {soi("liver")}), ray(0, q, {soi("bone")})}));
    kb.addVolume("B", "b", g, {},
                 volumeRays({ray(0, {0, 90, 110, 100, 100, 0}, {soi("liver")}),
                             ray(0, {-800, 480, 520, -800}, {soi("bone"), soi("lung")})}));
}

}  // namespace

TEST(Retrieval, ProfileMethodsFindTheSimilarRayInTheOtherVolume) {
    ScratchDir tmp;
    makeKb(tmp / "kb.sqlite");
    const Retriever r(loadRetrievalKb(KbStore::open(tmp / "kb.sqlite", false), ""));
    ASSERT_EQ(r.kb().size(), 4u);
    for (auto method : {RetrievalMethod::ed, RetrievalMethod::dtw}) {
        const Tiq q{r.kb().profiles[0], 0, nullptr, nullptr, nullptr, nullptr, std::nullopt};
        const auto all = r.retrieve(q, {method, 40, 4, false, {}});
        EXPECT_EQ(all.front().ray, 0u) << "a ray is its own nearest neighbour";
        EXPECT_NEAR(all.front().profileDistance, 0, 1e-9);
        const auto other = r.retrieve(q, {method, 40, 1, false, {}}, [&](std::size_t id) { return r.kb().rays[id].volumeId != r.kb().rays[0].volumeId; });
        ASSERT_EQ(other.size(), 1u);
        EXPECT_EQ(other.front().ray, 2u) << methodName(method);
    }
    const Tiq q{r.kb().profiles[0], 0, nullptr, nullptr, nullptr, nullptr, std::nullopt};
    EXPECT_NE(errorOf([&] { r.retrieve(q, {RetrievalMethod::cnn, 40, 1, false, {}}); }).find("image features"), std::string::npos);
    EXPECT_NE(errorOf([&] { r.retrieve(q, {RetrievalMethod::ed, 40, 1, false, {}}, [](std::size_t) { return false; }); })
                  .find("no KB ray is allowed"),
              std::string::npos);
}

TEST(Retrieval, EvaluationCountsRecallAndPrecisionPerSoi) {
    ScratchDir tmp;
    makeKb(tmp / "kb.sqlite");
    const Retriever r(loadRetrievalKb(KbStore::open(tmp / "kb.sqlite", false), ""));
    EvalOptions o;
    o.folds = 2;
    o.progress = false;
    o.methods = {{"ed", RetrievalMethod::ed, 40, 1, {}, false}, {"dtw", RetrievalMethod::dtw, 40, 1, {}, false}};
    const EvalReport rep = evaluate(r, o);
    ASSERT_EQ(rep.results.size(), 2u);
    for (const MethodResult& m : rep.results) {
        EXPECT_EQ(m.perSoi[soi("liver")].queries, 2u);
        EXPECT_EQ(m.perSoi[soi("liver")].hits, 2u) << m.method.label;
        EXPECT_EQ(m.perSoi[soi("bone")].hits, 2u);
        EXPECT_EQ(m.perSoi[soi("lung")].queries, 1u);
        EXPECT_EQ(m.perSoi[soi("lung")].hits, 0u);
        EXPECT_EQ(m.perSoi[soi("lung")].retrieved, 1u) << "A2 retrieves B2, which holds lung";
        EXPECT_DOUBLE_EQ(m.all.recall(), 4.0 / 5.0);
        EXPECT_DOUBLE_EQ(m.perSoi[soi("lung")].precision(), 0.0);
        EXPECT_EQ(m.queryMs.size(), 4u);
        for (std::uint8_t s = 2; s < kVocab.size(); ++s) {
            SoiTally sum;
            for (const SoiTally& t : m.perSoiByRun[s]) sum.queries += t.queries, sum.hits += t.hits;
            EXPECT_EQ(sum.queries, m.perSoi[s].queries) << "every query lands in one run-length bucket";
            EXPECT_EQ(sum.hits, m.perSoi[s].hits);
        }
        EXPECT_EQ(m.perSoiByRun[soi("liver")][0].queries, 2u) << "the liver rays label a single sample";
    }
    const std::string md = evalMarkdown({"t", {rep}, kVocab});
    EXPECT_NE(md.find("| ed | 0.000 | 1.000 | 0.000 | 1.000 | 0.000 | 0.000 | 0.800 |"), std::string::npos) << md;
}

TEST(Retrieval, MicroRecallReproducesThePapersEdRow) {
    // Table 1's ED row weighted by the paper's occurrence counts gives its All value.
    const double recall[] = {0.453, 0.491, 0.344, 0.649, 0.552, 0.363};
    const std::uint64_t count[] = {1058, 1824, 506, 1645, 1101, 306};
    SoiTally all;
    for (int s = 0; s < 6; ++s) {
        all.queries += count[s];
        all.hits += std::uint64_t(std::lround(recall[s] * count[s]));
    }
    EXPECT_NEAR(all.recall(), 0.518, 0.0015);
}

TEST(Retrieval, BadInputs) {
    ScratchDir tmp;
    KbStore::create(tmp / "empty.sqlite", kVocab, RayParams{});
    EXPECT_NE(errorOf([&] { loadRetrievalKb(KbStore::open(tmp / "empty.sqlite", false), ""); }).find("holds no rays"),
              std::string::npos);
    makeKb(tmp / "kb.sqlite");
    const KbStore kb = KbStore::open(tmp / "kb.sqlite", false);
    EXPECT_NE(errorOf([&] { loadRetrievalKb(kb, "mobilenet"); }).find("no features for extractor 'mobilenet'"), std::string::npos);
    const Retriever r(loadRetrievalKb(kb, ""));
    EvalOptions o;
    o.folds = 3;
    o.methods = {{"ed", RetrievalMethod::ed, 40, 1, {}, false}};
    EXPECT_NE(errorOf([&] { evaluate(r, o); }).find("fewer than the 3 folds"), std::string::npos);
    EXPECT_NE(errorOf([&] { parseMethod("cosine"); }).find("unknown retrieval method"), std::string::npos);
}

TEST(Retrieval, LabelTransferFollowsTheWarpingPath) {
    KbRay match;
    match.ray.profile.intensity = {0, 0, 500, 500, 500, 0};
    match.ray.profile.labels = {1, 1, 3, 3, 3, 1};
    const std::vector<float> query{0, 500, 500, 0, 0};
    const auto labels = transferLabels(query, match.ray.profile.intensity, match.ray.profile.labels, {});
    EXPECT_EQ(labels, (std::vector<std::uint8_t>{1, 3, 3, 1, 1}));
}

TEST(Retrieval, ExternalQueriesUseTheWholeKb) {
    ScratchDir tmp;
    makeKb(tmp / "kb.sqlite");
    const KbStore kb = KbStore::open(tmp / "kb.sqlite", false);
    const Retriever r(loadRetrievalKb(kb, ""));
    const RetrievalKb queries = loadRetrievalKb(kb, "");
    EvalOptions o;
    o.progress = false;
    o.queries = &queries;
    o.methods = {{"dtw", RetrievalMethod::dtw, 40, 1, {}, false}};
    const EvalReport rep = evaluate(r, o);
    EXPECT_TRUE(rep.externalQueries);
    EXPECT_TRUE(rep.folds.empty());
    EXPECT_DOUBLE_EQ(rep.results[0].all.recall(), 1.0) << "with no folds, each query finds itself";
    EXPECT_DOUBLE_EQ(rep.results[0].all.precision(), 1.0);
}

TEST(Retrieval, FusedReRankingWeighsImagesProfilesAndLocation) {
    ScratchDir tmp;
    makeKb(tmp / "kb.sqlite");
    RetrievalKb kb = loadRetrievalKb(KbStore::open(tmp / "kb.sqlite", false), "");
    // Slice features tell nothing apart; band features put ray 0 next to ray 3 (B's bone
    // ray), while its profile is nearest ray 2 (B's liver ray).
    kb.dim = kb.bandDim = 1;
    kb.imageFeatures = FeatureBlock({0});
    kb.imageA.assign(4, 0);
    kb.imageB.assign(4, 0);
    const std::vector<float> bands{0, 5, 40, 0.1f};
    kb.bandA = FeatureBlock(bands);
    kb.bandB = FeatureBlock(bands);
    kb.locations = {{0.5f, 0.5f, 0}, {0.5f, 0.5f, 0}, {0.5f, 0.5f, 0}, {0.5f, 0.9f, 0}};
    const Retriever r(std::move(kb));
    const RetrievalKb& k = r.kb();
    const float zero = 0, band = 0;
    Tiq q{k.profiles[0], 0, &zero, &zero, &band, &band, std::nullopt};
    const IdFilter otherVolume = [&](std::size_t id) { return k.rays[id].volumeId != k.rays[0].volumeId; };
    RetrievalOptions o{RetrievalMethod::fused, 40, 2, false, {1.0, 0.0}};
    auto m = r.retrieve(q, o, otherVolume);
    ASSERT_EQ(m.size(), 2u);
    EXPECT_EQ(m[0].ray, 3u) << "the image term wins at weight 1";
    EXPECT_NEAR(m[0].imageDistance, 0.2, 1e-6) << "the band distances are part of the fused image distance";
    EXPECT_GT(m[0].profileDistance, m[1].profileDistance);
    o.fusion = {0.0, 0.0};
    EXPECT_EQ(r.retrieve(q, o, otherVolume)[0].ray, 2u) << "with no image weight the DTW order remains";
    EXPECT_EQ(r.retrieve(q, {RetrievalMethod::twoStage, 40, 1, false, {}}, otherVolume)[0].ray, 2u)
        << "the paper's two-stage method ignores bands";
    // The location prior: the query runs where ray 2 runs, 0.4 of the body away from ray 3.
    o.fusion = {1.0, 10.0};
    q.location = RayLocation{0.5f, 0.5f, 0};
    EXPECT_EQ(r.retrieve(q, o, otherVolume)[0].ray, 2u);
    q.location = RayLocation{0.5f, 0.9f, 0};
    EXPECT_EQ(r.retrieve(q, o, otherVolume)[0].ray, 3u);
    EXPECT_NE(errorOf([&] { r.retrieve(q, o, [](std::size_t) { return false; }); }).find("no KB ray is allowed"),
              std::string::npos);
}

TEST(Confidence, SoiConfidenceIsTheShareOfTheBestMatchesHoldingIt) {
    ScratchDir tmp;
    makeKb(tmp / "kb.sqlite");
    const RetrievalKb kb = loadRetrievalKb(KbStore::open(tmp / "kb.sqlite", false), "");
    // Rays: 0 liver, 1 bone, 2 liver, 3 bone+lung.
    const std::vector<Match> matches{{3, -1, 0}, {1, -1, 0}, {2, -1, 0}, {0, -1, 0}};
    const auto c = soiConfidences(kb, matches, {soi("bone"), soi("lung")});
    ASSERT_EQ(c.size(), 2u);
    EXPECT_EQ(c[0].soi, soi("bone"));
    EXPECT_DOUBLE_EQ(c[0].confidence, 0.5);
    EXPECT_DOUBLE_EQ(c[1].confidence, 0.25);
    EXPECT_TRUE(soiConfidences(kb, {}, {soi("bone")})[0].confidence == 0);
}

TEST(Confidence, FarFromTheKbIsBeyondItsOwnNearestDistances) {
    ScratchDir tmp;
    makeKb(tmp / "kb.sqlite");
    RetrievalKb kb = loadRetrievalKb(KbStore::open(tmp / "kb.sqlite", false), "");
    kb.dim = 1;
    kb.imageFeatures = FeatureBlock({0, 10, 1, 13, 0});  // A's rays at 0 and 10, B's at 1 and 13
    kb.imageA = {0, 1, 2, 3};
    kb.imageB = {4, 4, 4, 4};
    // Leave one volume out: 0 -> 1 (1), 1 -> 13 (3), 2 -> 0 (1), 3 -> 10 (3).
    const DistanceReference ref = imageDistanceReference(kb, false, 4);
    EXPECT_EQ(ref.samples, 4u);
    EXPECT_DOUBLE_EQ(ref.median, 3);
    EXPECT_DOUBLE_EQ(ref.p99, 3);
    const Familiarity near = assessFamiliarity(ref, 2.5);
    EXPECT_TRUE(near.assessed);
    EXPECT_FALSE(near.far);
    EXPECT_TRUE(near.message.empty());
    const Familiarity far = assessFamiliarity(ref, 6);
    EXPECT_TRUE(far.far);
    EXPECT_DOUBLE_EQ(far.ratio, 2);
    EXPECT_EQ(far.message.rfind("far from the knowledge base: ", 0), 0u) << far.message;
    EXPECT_FALSE(assessFamiliarity(ref, -1).assessed) << "no image distance: not assessed";
    EXPECT_FALSE(assessFamiliarity(DistanceReference{}, 6).assessed) << "a one-volume KB has no yardstick";
    // The retriever computes the same yardstick once and keeps it.
    const Retriever r(std::move(kb));
    EXPECT_DOUBLE_EQ(r.imageReference(false).median, 3);
    EXPECT_EQ(&r.imageReference(false), &r.imageReference(false));
}

TEST(Retrieval, VotedLabelTransferTakesTheMajorityOfTheBestMatches) {
    ScratchDir tmp;
    makeKb(tmp / "kb.sqlite");
    const RetrievalKb kb = loadRetrievalKb(KbStore::open(tmp / "kb.sqlite", false), "");
    const std::vector<float> q{0, 100, 100, 100, 0};
    const auto fromRay0 = transferLabels(q, kb.profiles[0], kb.rays[0].ray.profile.labels, {}),
               fromRay1 = transferLabels(q, kb.profiles[1], kb.rays[1].ray.profile.labels, {});
    ASSERT_NE(fromRay0, fromRay1) << "the two rays must label the query differently for this test";
    EXPECT_EQ(transferLabelsVoted(q, kb, {{1, -1, 0}}, 1, {}), fromRay1) << "k = 1 is the best match's transfer";
    EXPECT_EQ(transferLabelsVoted(q, kb, {{1, -1, 0}, {0, -1, 0}}, 2, {}), fromRay1) << "a tie goes to the better rank";
    EXPECT_EQ(transferLabelsVoted(q, kb, {{1, -1, 0}, {0, -1, 0}, {0, -1, 0}}, 3, {}), fromRay0) << "two votes beat one";
    EXPECT_EQ(transferLabelsVoted(q, kb, {{1, -1, 0}, {0, -1, 0}, {0, -1, 0}}, 9, {}), fromRay0) << "k beyond the matches";
    EXPECT_NE(errorOf([&] { transferLabelsVoted(q, kb, {}, 3, {}); }).find("at least one match"), std::string::npos);
}
