// Evaluation with lines as users draw them (issue 10, item 4): seeded random oblique lines,
// each through a voxel of one labelled SOI and a voxel of another, extended through the
// volume, queried end to end (images resampled, features computed, retrieval, label
// transfer). Scores SOI recall and precision against the labels along each line, the
// per-sample label agreement and the calibration of the SOI confidences.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "retrieval/evaluation.h"
#include "retrieval/query.h"
#include "volume/dataset.h"

namespace cbr {

struct UserLine {
    Vec3 fromMm, toMm;
};

// `count` lines for one labelled volume, deterministic in `seed`; the SOIs taken are those
// with at least `minVoxels` voxels. Throws Error when fewer than two SOIs qualify.
std::vector<UserLine> userLines(const LabelVolume& labels, const SoiVocabulary& vocab, int count, std::uint64_t seed,
                                std::size_t minVoxels = 200);

struct LineEvalResult {
    std::string volume;
    std::size_t lines = 0, failed = 0;  // failed: lines the query refused (e.g. only air after trimming)
    std::vector<SoiTally> perSoi;       // by label value
    SoiTally all;
    std::uint64_t labelledSamples = 0, agreeingSamples = 0;
    std::array<ConfidenceBin, kConfidenceBins> calibration{};
    std::size_t far = 0;
    double sampleAgreement() const { return labelledSamples ? double(agreeingSamples) / labelledSamples : 0; }
};

struct LineEvalOptions {
    int linesPerVolume = 50;
    std::uint64_t seed = 1;
    RetrievalOptions retrieval{RetrievalMethod::fused, 40, 1, false, {}};
    bool progress = true;
};

LineEvalResult evaluateLines(const Retriever& retriever, FeatureExtractor* extractor, const LabelledVolume& volume,
                             const LineEvalOptions& options);

// The results of several volumes and their pooled total, as Markdown.
std::string lineEvalMarkdown(const std::string& title, const std::vector<LineEvalResult>& results, const SoiVocabulary& vocab);

}  // namespace cbr
