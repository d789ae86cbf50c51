// Phantom population: determinism, geometry and scan ranges, SOI occurrence, intensity
// overlap between organs, and agreement of labels with intensities (../shared/PHANTOM.md).
#include <algorithm>
#include <array>
#include <cstdio>
#include <iostream>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "phantom/phantom.h"
#include "volume/soi.h"

using namespace cbr;

namespace {

constexpr int kPopulation = 20;
constexpr std::uint64_t kSeed = 1;

// HU histogram with 1 HU bins over the CT range, so percentiles are exact to 1 HU.
struct Histogram {
    static constexpr int kLo = -1024, kHi = 3071;
    std::vector<std::uint64_t> bins = std::vector<std::uint64_t>(kHi - kLo + 1, 0);
    std::uint64_t total = 0;
    void add(float hu) {
        const int b = std::clamp(int(std::lround(hu)), kLo, kHi) - kLo;
        ++bins[b];
        ++total;
    }
    void add(const Histogram& o) {
        for (std::size_t i = 0; i < bins.size(); ++i) bins[i] += o.bins[i];
        total += o.total;
    }
    double percentile(double p) const {
        const std::uint64_t rank = std::uint64_t(p / 100.0 * double(total - 1));
        std::uint64_t seen = 0;
        for (std::size_t i = 0; i < bins.size(); ++i) {
            seen += bins[i];
            if (seen > rank) return double(i) + kLo;
        }
        return kHi;
    }
};

// What the population tests need from one phantom; the volumes themselves are dropped.
struct PatientSummary {
    std::string id, description;
    Geometry geom;
    ContrastPhase phase = ContrastPhase::PortalVenous;
    double noiseSigma = 0;
    std::vector<Histogram> perLabel;        // by SoiVocabulary::defaults() value
    std::size_t labelMismatches = 0;        // labels != structureTable[structures]
    bool bodyTouchesBorder = false;         // any non-background voxel on the in-plane border
    std::uint64_t count(std::uint8_t label) const { return perLabel[label].total; }
};

PatientSummary summarize(const PhantomCase& c) {
    PatientSummary s;
    s.id = c.id;
    s.description = c.info.description;
    s.geom = c.ct.geom;
    s.phase = c.info.phase;
    s.noiseSigma = c.info.noiseSigmaHu;
    s.perLabel.resize(SoiVocabulary::defaults().size());
    const auto& d = c.ct.geom.dims;
    for (int k = 0; k < d[2]; ++k)
        for (int j = 0; j < d[1]; ++j)
            for (int i = 0; i < d[0]; ++i) {
                const std::size_t v = c.ct.index(i, j, k);
                const std::uint8_t label = c.labels.voxels[v];
                const std::uint8_t st = c.structures.voxels[v];
                if (st >= c.structureTable.size() || c.structureTable[st].soiLabel != label) ++s.labelMismatches;
                if (label < s.perLabel.size()) s.perLabel[label].add(c.ct.voxels[v]);
                const bool border = i == 0 || j == 0 || i == d[0] - 1 || j == d[1] - 1;
                if (border && label != SoiVocabulary::kBackground) s.bodyTouchesBorder = true;
            }
    return s;
}

class PhantomPopulation : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        patients_ = new std::vector<PatientSummary>;
        for (int i = 0; i < kPopulation; ++i) {
            patients_->push_back(summarize(generatePhantom(kSeed, i)));
        }
    }
    static void TearDownTestSuite() {
        delete patients_;
        patients_ = nullptr;
    }
    static const std::vector<PatientSummary>& patients() { return *patients_; }
    static std::uint8_t label(const std::string& name) { return *SoiVocabulary::defaults().find(name); }
    static Histogram pooled(std::uint8_t label) {
        Histogram h;
        for (const PatientSummary& p : patients()) h.add(p.perLabel[label]);
        return h;
    }
    static int patientsWith(std::uint8_t label, std::uint64_t minVoxels = 1) {
        int n = 0;
        for (const PatientSummary& p : patients()) n += p.count(label) >= minVoxels;
        return n;
    }

private:
    static std::vector<PatientSummary>* patients_;
};
std::vector<PatientSummary>* PhantomPopulation::patients_ = nullptr;

std::uint64_t fnv1a(const void* data, std::size_t bytes) {
    std::uint64_t h = 1469598103934665603ull;
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < bytes; ++i) {
        h ^= p[i];
        h *= 1099511628211ull;
    }
    return h;
}

}  // namespace

// Two generations running at once share the cores differently from one alone; the voxels
// must not notice.
TEST(Phantom, SameSeedGivesIdenticalVolumesWhateverTheScheduling) {
    const PhantomCase a = generatePhantom(kSeed, 3);
    PhantomCase b, c;
    std::thread tb([&] { b = generatePhantom(kSeed, 3); });
    std::thread tc([&] { c = generatePhantom(kSeed, 3); });
    tb.join();
    tc.join();
    EXPECT_EQ(a.id, "phantom_003");
    for (const PhantomCase* o : {&b, &c}) {
        EXPECT_EQ(a.ct.geom, o->ct.geom);
        EXPECT_TRUE(a.ct.voxels == o->ct.voxels) << "CT voxels differ between runs";
        EXPECT_TRUE(a.labels.voxels == o->labels.voxels) << "labels differ between runs";
        EXPECT_TRUE(a.structures.voxels == o->structures.voxels);
        EXPECT_EQ(a.info.description, o->info.description);
        EXPECT_EQ(a.info.seed, o->info.seed);
    }
}

// The generator uses only IEEE-exact arithmetic, so its bytes are the same on every machine
// and thread count. When the anatomy is changed on purpose, update these fingerprints.
TEST(Phantom, BytesMatchTheRecordedFingerprint) {
    const PhantomCase c = generatePhantom(kSeed, 5);  // abdomen and pelvis: most of the anatomy
    const std::uint64_t ct = fnv1a(c.ct.voxels.data(), c.ct.voxels.size() * sizeof(float));
    const std::uint64_t labels = fnv1a(c.labels.voxels.data(), c.labels.voxels.size());
    std::printf("fingerprint of phantom (1, 5): ct %016llx labels %016llx\n", (unsigned long long)ct,
                (unsigned long long)labels);
    EXPECT_EQ(ct, 0x6711f6a759f100cfull);
    EXPECT_EQ(labels, 0xcf840c619228d6deull);
}

TEST(Phantom, DifferentSeedsAndIndicesGiveDifferentPatients) {
    const PhantomCase a = generatePhantom(kSeed, 2);
    const PhantomCase b = generatePhantom(kSeed + 1, 2);
    const PhantomCase c = generatePhantom(kSeed, 6);
    for (const PhantomCase* o : {&b, &c}) {
        EXPECT_NE(a.info.seed, o->info.seed);
        EXPECT_NE(a.info.description, o->info.description);
        if (a.ct.geom.dims != o->ct.geom.dims) continue;
        std::size_t differ = 0;
        for (std::size_t i = 0; i < a.labels.voxels.size(); ++i) differ += a.labels.voxels[i] != o->labels.voxels[i];
        EXPECT_GT(double(differ), 0.05 * double(a.labels.voxels.size())) << o->id << " has nearly the same labels";
    }
}

TEST(Phantom, NegativeIndexIsRefused) { EXPECT_THROW(generatePhantom(kSeed, -1), Error); }

TEST(Phantom, StructureTableNamesIrcadbMasksAndMapsToLabels) {
    const PhantomCase c = generatePhantom(kSeed, 1);
    const SoiVocabulary voc = SoiVocabulary::defaults();
    std::map<std::string, std::uint8_t> byName;
    for (const PhantomStructure& s : c.structureTable) {
        EXPECT_TRUE(byName.emplace(s.name, s.soiLabel).second) << "duplicate structure " << s.name;
        EXPECT_LT(s.soiLabel, voc.size()) << s.name;
    }
    ASSERT_FALSE(c.structureTable.empty());
    EXPECT_EQ(c.structureTable[0].soiLabel, SoiVocabulary::kBackground) << "structure 0 is the air outside the body";
    const std::map<std::string, std::string> required{
        {"artery", "artery"}, {"bone", "bone"},       {"leftkidney", "kidney"}, {"rightkidney", "kidney"},
        {"liver", "liver"},   {"leftlung", "lung"},   {"rightlung", "lung"},    {"spleen", "spleen"},
        {"portalvein", "other"}, {"venoussystem", "other"}};
    for (const auto& [name, soi] : required) {
        ASSERT_TRUE(byName.count(name)) << "missing structure " << name;
        EXPECT_EQ(byName[name], *voc.find(soi)) << name;
    }
    for (const PhantomStructure& s : c.structureTable) {
        if (required.count(s.name) || s.soiLabel == SoiVocabulary::kBackground) continue;
        EXPECT_EQ(s.soiLabel, SoiVocabulary::kOther) << s.name << " is not an IRCADb SOI mask, so it is other";
    }
}

TEST_F(PhantomPopulation, GeometryIsLikeADownsampledAbdominalCt) {
    for (const PatientSummary& p : patients()) {
        SCOPED_TRACE(p.id + ": " + p.description);
        const Geometry& g = p.geom;
        EXPECT_GE(g.dims[0], 256);
        EXPECT_LE(g.dims[0], 320);
        EXPECT_EQ(g.dims[0], g.dims[1]);
        EXPECT_GE(g.dims[2], 80);
        EXPECT_LE(g.dims[2], 200);
        EXPECT_GE(g.spacing.x, 1.2);
        EXPECT_LE(g.spacing.x, 1.8);
        EXPECT_DOUBLE_EQ(g.spacing.x, g.spacing.y);
        EXPECT_GE(g.spacing.z, 1.5);
        EXPECT_LE(g.spacing.z, 4.0);
        EXPECT_EQ(g.direction, (std::array<double, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1}));
        EXPECT_FALSE(p.bodyTouchesBorder) << "the field of view must hold the whole body";
        EXPECT_EQ(p.labelMismatches, 0u) << "labels must be structureTable[structures].soiLabel";
        EXPECT_GE(p.noiseSigma, 8.0);
        EXPECT_LE(p.noiseSigma, 25.0);
    }
    std::set<double> spacings, slices;
    for (const PatientSummary& p : patients()) {
        spacings.insert(p.geom.spacing.x);
        slices.insert(p.geom.spacing.z);
    }
    EXPECT_GT(spacings.size(), 10u) << "in-plane spacing varies between patients";
    EXPECT_GT(slices.size(), 10u) << "slice spacing varies between patients";
}

TEST_F(PhantomPopulation, EverySoiOccursWithPaperLikeFrequencies) {
    const SoiVocabulary voc = SoiVocabulary::defaults();
    std::cout << "patients holding each label (>= 1000 voxels):";
    for (std::uint8_t l = 2; l < voc.size(); ++l) {
        std::cout << " " << voc.names[l] << " " << patientsWith(l, 1000);
        EXPECT_GE(patientsWith(l, 1000), 1) << voc.names[l] << " never occurs";
    }
    std::cout << "\n";
    const int bone = patientsWith(label("bone")), liver = patientsWith(label("liver"), 1000);
    EXPECT_EQ(bone, kPopulation);
    EXPECT_GE(liver, 15);
    EXPECT_LT(patientsWith(label("kidney")), kPopulation) << "some scans must miss the kidneys";
    EXPECT_LT(patientsWith(label("lung")), kPopulation) << "some scans must miss the lungs";
    EXPECT_LT(patientsWith(label("spleen"), 1000), bone);
    EXPECT_GT(patientsWith(label("artery"), 1000), kPopulation / 2);
}

TEST_F(PhantomPopulation, PatientsVaryInPhaseAndSize) {
    std::map<ContrastPhase, int> phases;
    std::uint64_t minLiver = ~0ull, maxLiver = 0;
    for (const PatientSummary& p : patients()) {
        ++phases[p.phase];
        const std::uint64_t liver = p.count(label("liver"));
        if (liver > 0) {
            minLiver = std::min(minLiver, liver);
            maxLiver = std::max(maxLiver, liver);
        }
    }
    for (ContrastPhase ph : {ContrastPhase::NonContrast, ContrastPhase::Arterial, ContrastPhase::PortalVenous, ContrastPhase::Delayed})
        EXPECT_GE(phases[ph], 2) << contrastPhaseName(ph) << " scans occur";
    EXPECT_GE(phases[ContrastPhase::NonContrast], kPopulation / 4) << "non-contrast scans are common in practice";
    EXPECT_GT(maxLiver, 3 * minLiver) << "liver coverage varies with the scan range";
}

TEST_F(PhantomPopulation, IntensityRangesOverlapBetweenOrgans) {
    const SoiVocabulary voc = SoiVocabulary::defaults();
    std::printf("\n%-11s %9s %12s %7s %7s %7s\n", "label", "patients", "voxels", "p5", "p50", "p95");
    for (std::uint8_t l = 0; l < voc.size(); ++l) {
        const Histogram h = pooled(l);
        if (h.total == 0) continue;
        std::printf("%-11s %9d %12llu %7.0f %7.0f %7.0f\n", voc.names[l].c_str(), patientsWith(l),
                    (unsigned long long)h.total, h.percentile(5), h.percentile(50), h.percentile(95));
    }
    auto interval = [&](const std::string& n) {
        const Histogram h = pooled(label(n));
        return std::array<double, 2>{h.percentile(5), h.percentile(95)};
    };
    auto overlap = [](std::array<double, 2> a, std::array<double, 2> b) {
        return std::min(a[1], b[1]) - std::max(a[0], b[0]);
    };
    const auto liver = interval("liver"), spleen = interval("spleen"), kidney = interval("kidney");
    const auto artery = interval("artery");
    EXPECT_GT(overlap(liver, spleen), 20) << "liver and spleen must not be separable by intensity";
    EXPECT_GT(overlap(liver, kidney), 10) << "liver and kidney must not be separable by intensity";
    EXPECT_GT(overlap(spleen, kidney), 10) << "spleen and kidney must not be separable by intensity";
    EXPECT_GT(overlap(artery, kidney), 10) << "contrast-filled arteries overlap the kidneys";
}

TEST_F(PhantomPopulation, LabelsAgreeWithIntensities) {
    auto median = [&](const std::string& n) { return pooled(label(n)).percentile(50); };
    EXPECT_LT(median("background"), -900);
    EXPECT_LT(median("lung"), -600);
    EXPECT_GT(median("bone"), 150);
    for (const char* organ : {"liver", "spleen"}) {
        EXPECT_GT(median(organ), 35) << organ;
        EXPECT_LT(median(organ), 135) << organ;
    }
    EXPECT_GT(median("other"), -150) << "other is soft tissue and fat, not air";
    EXPECT_LT(median("other"), 100);
    for (const PatientSummary& p : patients()) {
        if (p.count(label("liver")) < 5000) continue;
        const double liver = p.perLabel[label("liver")].percentile(50);
        EXPECT_GT(liver, 35) << p.id;
        EXPECT_LT(liver, 135) << p.id;
        if (p.count(label("artery")) < 2000) continue;
        const double artery = p.perLabel[label("artery")].percentile(50);
        if (p.phase == ContrastPhase::NonContrast) {
            EXPECT_GT(artery, 20) << p.id << ": unenhanced blood";
            EXPECT_LT(artery, 65) << p.id << ": unenhanced blood";
        } else {
            EXPECT_GT(artery, 90) << p.id << ": contrast-filled artery";
        }
    }
}

TEST_F(PhantomPopulation, ContrastPhaseShiftsOrganIntensities) {
    // Mean over patients of the per-patient median HU, by phase.
    auto phaseMean = [&](const std::string& n, ContrastPhase phase) {
        double sum = 0;
        int count = 0;
        for (const PatientSummary& p : patients()) {
            if (p.phase != phase || p.count(label(n)) < 5000) continue;
            sum += p.perLabel[label(n)].percentile(50);
            ++count;
        }
        EXPECT_GT(count, 0) << n << " in the " << contrastPhaseName(phase) << " phase";
        return count ? sum / count : 0.0;
    };
    using P = ContrastPhase;
    EXPECT_GT(phaseMean("artery", P::Arterial), phaseMean("artery", P::PortalVenous) + 50) << "arteries are brightest in the arterial phase";
    EXPECT_GT(phaseMean("artery", P::PortalVenous), phaseMean("artery", P::NonContrast) + 80) << "unenhanced blood is dark";
    EXPECT_GT(phaseMean("liver", P::PortalVenous), phaseMean("liver", P::Arterial) + 15) << "the liver enhances in the portal venous phase";
    EXPECT_GT(phaseMean("liver", P::PortalVenous), phaseMean("liver", P::NonContrast) + 30) << "by 50 HU or so over the native scan";
    EXPECT_GT(phaseMean("liver", P::NonContrast), phaseMean("spleen", P::NonContrast)) << "native liver is brighter than spleen";
}
