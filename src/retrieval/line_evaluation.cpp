// User-style line evaluation.
#include "retrieval/line_evaluation.h"

#include <algorithm>
#include <cstdio>
#include <random>
#include <sstream>

#include "core/error.h"
#include "core/progress.h"
#include "rays/profile_sampling.h"

namespace cbr {

std::vector<UserLine> userLines(const LabelVolume& labels, const SoiVocabulary& vocab, int count, std::uint64_t seed,
                                std::size_t minVoxels) {
    std::vector<std::vector<std::uint32_t>> voxels(vocab.size());
    for (std::size_t i = 0; i < labels.voxels.size(); ++i)
        if (vocab.isSoi(labels.voxels[i])) voxels[labels.voxels[i]].push_back(std::uint32_t(i));
    std::vector<std::uint8_t> sois;
    for (std::size_t s = 0; s < voxels.size(); ++s)
        if (voxels[s].size() >= minVoxels) sois.push_back(std::uint8_t(s));
    if (sois.size() < 2) throw Error("user-style lines need two SOIs with at least " + std::to_string(minVoxels) + " voxels each");
    // mt19937_64's sequence is fixed by the standard; the modulo keeps the draws portable.
    std::mt19937_64 rng(seed);
    const auto& d = labels.geom.dims;
    auto point = [&](std::uint8_t soi) {
        const std::uint32_t i = voxels[soi][rng() % voxels[soi].size()];
        const double x = i % d[0], y = (i / d[0]) % d[1], z = i / (std::size_t(d[0]) * d[1]);
        return labels.geom.indexToPhysical({x, y, z});
    };
    std::vector<UserLine> out;
    while (int(out.size()) < count) {
        const std::uint8_t a = sois[rng() % sois.size()];
        std::uint8_t b = sois[rng() % sois.size()];
        if (a == b) continue;
        const UserLine line{point(a), point(b)};
        if (norm(line.toMm - line.fromMm) > 5) out.push_back(line);
    }
    return out;
}

LineEvalResult evaluateLines(const Retriever& retriever, FeatureExtractor* extractor, const LabelledVolume& v,
                             const LineEvalOptions& o) {
    const RetrievalKb& kb = retriever.kb();
    LineEvalResult r;
    r.volume = v.name;
    r.perSoi.assign(kb.vocab.size(), {});
    const auto lines = userLines(v.labels, kb.vocab, o.linesPerVolume, o.seed);
    const BodyBox body = bodyBoxOfVolume(v.ct);
    QueryOptions qo;
    qo.extendToVolume = true;
    Progress bar("lines " + v.name, lines.size(), o.progress);
    for (const UserLine& line : lines) {
        QueryResult q;
        try {
            q = runQuery(retriever, extractor, v.ct, line.fromMm, line.toMm, o.retrieval, 1, qo, &body);
        } catch (const Error&) {
            ++r.failed;
            bar.step();
            continue;
        }
        bar.step();
        ++r.lines;
        const RayProfile truth = sampleSegment(v.ct, &v.labels, q.ray.profile.entryMm, q.ray.profile.exitMm, q.ray.profile.stepMm);
        const std::size_t n = std::min(truth.labels.size(), q.sampleLabels.size());
        for (std::size_t i = 0; i < n; ++i)
            if (truth.labels[i] != SoiVocabulary::kBackground) {
                ++r.labelledSamples;
                r.agreeingSamples += truth.labels[i] == q.sampleLabels[i];
            }
        const auto onLine = soisAlong(truth.labels, kb.vocab, kb.params.minRun);
        auto has = [](const std::vector<std::uint8_t>& set, std::uint8_t s) { return std::count(set.begin(), set.end(), s) > 0; };
        for (std::uint8_t s = 2; s < kb.vocab.size(); ++s) {
            r.perSoi[s].count(has(onLine, s), has(q.sois, s));
        }
        for (const SoiConfidence& c : q.confidence) {
            ConfidenceBin& bin = r.calibration[std::min(kConfidenceBins - 1, std::size_t(c.confidence * kConfidenceBins))];
            ++bin.retrieved;
            bin.correct += has(onLine, c.soi);
        }
        r.far += q.familiarity.far;
    }
    bar.finish();
    for (std::uint8_t s = 2; s < kb.vocab.size(); ++s) {
        r.all.queries += r.perSoi[s].queries;
        r.all.hits += r.perSoi[s].hits;
        r.all.retrieved += r.perSoi[s].retrieved;
    }
    return r;
}

namespace {

std::string fmt(const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

LineEvalResult pooled(const std::vector<LineEvalResult>& results, std::size_t sois) {
    LineEvalResult t;
    t.volume = "all";
    t.perSoi.assign(sois, {});
    for (const LineEvalResult& r : results) {
        t.lines += r.lines;
        t.failed += r.failed;
        t.far += r.far;
        t.labelledSamples += r.labelledSamples;
        t.agreeingSamples += r.agreeingSamples;
        for (std::size_t s = 0; s < sois && s < r.perSoi.size(); ++s) {
            t.perSoi[s].queries += r.perSoi[s].queries;
            t.perSoi[s].hits += r.perSoi[s].hits;
            t.perSoi[s].retrieved += r.perSoi[s].retrieved;
        }
        t.all.queries += r.all.queries;
        t.all.hits += r.all.hits;
        t.all.retrieved += r.all.retrieved;
        for (std::size_t b = 0; b < kConfidenceBins; ++b) {
            t.calibration[b].retrieved += r.calibration[b].retrieved;
            t.calibration[b].correct += r.calibration[b].correct;
        }
    }
    return t;
}

}  // namespace

std::string lineEvalMarkdown(const std::string& title, const std::vector<LineEvalResult>& results, const SoiVocabulary& vocab) {
    std::ostringstream md;
    md << "# " << title << "\n\nSeeded random lines, each through a voxel of one labelled SOI and a voxel of another, "
          "extended through the volume and queried end to end. Truth: the labels along the line (an SOI is on it with a run "
          "of the KB's minimum length).\n\n| volume | lines | per-sample agreement | All recall | All precision | far |";
    for (std::size_t s = 2; s < vocab.size(); ++s) md << " " << vocab.names[s] << " recall (lines) |";
    md << "\n|---|---|---|---|---|---|";
    for (std::size_t s = 2; s < vocab.size(); ++s) md << "---|";
    md << "\n";
    std::vector<LineEvalResult> rows = results;
    if (results.size() > 1) rows.push_back(pooled(results, vocab.size()));
    for (const LineEvalResult& r : rows) {
        md << "| " << r.volume << " | " << r.lines << (r.failed ? " (+" + std::to_string(r.failed) + " refused)" : "") << " | "
           << fmt("%.3f", r.sampleAgreement()) << " | " << fmt("%.3f", r.all.recall()) << " | " << fmt("%.3f", r.all.precision())
           << " | " << r.far << " |";
        for (std::size_t s = 2; s < vocab.size(); ++s)
            md << " " << (r.perSoi[s].queries ? fmt("%.2f", r.perSoi[s].recall()) : std::string("-")) << " (" << r.perSoi[s].queries
               << ") |";
        md << "\n";
    }
    const LineEvalResult& total = rows.back();
    md << "\nCalibration (all lines): hit rate of the retrieved SOIs by confidence (SOIs).\n\n| 0.0-0.2 | 0.2-0.4 | 0.4-0.6 | "
          "0.6-0.8 | 0.8-1.0 |\n|---|---|---|---|---|\n|";
    for (const ConfidenceBin& b : total.calibration)
        md << " " << (b.retrieved ? fmt("%.3f", b.hitRate()) : std::string("-")) << " (" << b.retrieved << ") |";
    md << "\n";
    return md.str();
}

}  // namespace cbr
