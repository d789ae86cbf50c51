// Retrieval methods. The image stage scans every ray, or re-scores an image index's
// candidates; DTW over all rays goes through the exact pruned search.
#include "retrieval/retrieval.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "core/error.h"
#include "core/parallel.h"
#include "retrieval/confidence.h"
#include "retrieval/image_index.h"

namespace cbr {
namespace {

double euclidean(const float* a, const float* b, int n) {
    double s = 0;
    for (int i = 0; i < n; ++i) {
        const double d = double(a[i]) - b[i];
        s += d * d;
    }
    return std::sqrt(s);
}

bool byDistanceThenId(const std::pair<double, std::size_t>& a, const std::pair<double, std::size_t>& b) {
    return a.first < b.first || (a.first == b.first && a.second < b.second);
}

double median(std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
}

// The fused method's re-ranking (FusionWeights): every candidate's exact DTW distance,
// then the combined score; ties by image rank.
std::vector<Match> fusedRerank(const RetrievalKb& kb, const Tiq& q, const std::vector<std::pair<double, std::size_t>>& cands,
                               const DtwOptions& dtwOptions, const FusionWeights& w, std::size_t keep, unsigned threads) {
    if (cands.empty()) return {};
    std::vector<double> image, profile(cands.size());
    for (const auto& c : cands) image.push_back(c.first);
    // Interleaved over the threads, so each gets candidates from the whole image ranking.
    const std::size_t parts = threadCount(threads, cands.size());
    parallelFor(parts, threads, [&](std::size_t first) {
        for (std::size_t k = first; k < cands.size(); k += parts)
            profile[k] = dtwDistance(q.profile, kb.profiles[cands[k].second], dtwOptions);
    });
    const double mi = std::max(median(image), 1e-12), mp = std::max(median(profile), 1e-12);
    std::vector<std::pair<double, std::size_t>> scored;
    for (std::size_t k = 0; k < cands.size(); ++k) {
        const std::size_t i = cands[k].second;
        double score = profile[k] / mp + w.image * image[k] / mi;
        if (q.location) score += w.location * locationDistance(*q.location, kb.locations[i], q.axis);
        scored.push_back({score, k});
    }
    keep = std::min(keep, scored.size());
    std::partial_sort(scored.begin(), scored.begin() + keep, scored.end(), byDistanceThenId);
    std::vector<Match> out;
    for (std::size_t r = 0; r < keep; ++r) {
        const std::size_t k = scored[r].second;
        out.push_back({cands[k].second, image[k], profile[k]});
    }
    return out;
}

IdFilter withAxis(const RetrievalKb& kb, int axis, const IdFilter& allow) {
    return [&kb, axis, allow](std::size_t id) { return kb.rays[id].ray.axis == axis && (!allow || allow(id)); };
}

}  // namespace

std::string methodName(RetrievalMethod m) {
    switch (m) {
        case RetrievalMethod::ed: return "ed";
        case RetrievalMethod::dtw: return "dtw";
        case RetrievalMethod::cnn: return "cnn";
        case RetrievalMethod::twoStage: return "two-stage";
        case RetrievalMethod::fused: return "fused";
    }
    return "?";
}

RetrievalMethod parseMethod(const std::string& name) {
    for (auto m : {RetrievalMethod::ed, RetrievalMethod::dtw, RetrievalMethod::cnn, RetrievalMethod::twoStage,
                   RetrievalMethod::fused})
        if (methodName(m) == name) return m;
    throw Error("unknown retrieval method '" + name + "' (ed, dtw, cnn, two-stage, fused)", "method");
}

bool usesImages(RetrievalMethod m) {
    return m == RetrievalMethod::cnn || m == RetrievalMethod::twoStage || m == RetrievalMethod::fused;
}

double imageDistance(const RetrievalKb& kb, const Tiq& q, std::size_t ray, bool withBands) {
    double d = euclidean(q.featureA, kb.featureA(ray), kb.dim) + euclidean(q.featureB, kb.featureB(ray), kb.dim);
    if (withBands && kb.hasBandFeatures() && q.bandA && q.bandB)
        d += euclidean(q.bandA, kb.bandFeatureA(ray), kb.bandDim) + euclidean(q.bandB, kb.bandFeatureB(ray), kb.bandDim);
    return d;
}

Retriever::Retriever(RetrievalKb kb, DtwOptions dtw, unsigned threads)
    : kb_(std::move(kb)),
      dtwOptions_(dtw),
      threads_(threads),
      ed_(kb_.profiles, ProfileSpace{ProfileMetric::ed, {}, 0}, threads) {}

const PrunedDtwSearch& Retriever::dtwSearch() const {
    std::call_once(dtwOnce_, [&] { dtw_ = std::make_unique<PrunedDtwSearch>(kb_.profiles, dtwOptions_, threads_); });
    return *dtw_;
}

void Retriever::setImageIndex(std::shared_ptr<const ImageIndex> index) {
    if (index && &index->kb() != &kb_) throw Error("an image index must be built or loaded over the retriever's own KB");
    index_ = std::move(index);
}

std::vector<std::pair<double, std::size_t>> Retriever::imageStage(const Tiq& q, std::size_t n, const IdFilter& allow,
                                                                  bool withBands, bool exact, std::size_t breadth) const {
    const RetrievalKb& kb = kb_;
    if (!kb.hasFeatures()) throw Error("this method needs image features; load the KB with an extractor");
    if (!q.featureA || !q.featureB) throw Error("the query has no image features");
    std::vector<std::pair<double, std::size_t>> all;
    if (index_ && !exact) {
        for (std::size_t i : index_->candidates(q, withBands, n, breadth ? breadth : kDefaultIndexBreadth, allow))
            all.push_back({imageDistance(kb, q, i, withBands), i});
    } else {
        for (std::size_t i = 0; i < kb.size(); ++i) {
            if (kb.rays[i].ray.axis != q.axis || (allow && !allow(i))) continue;
            all.push_back({imageDistance(kb, q, i, withBands), i});
        }
    }
    n = std::min(n, all.size());
    std::partial_sort(all.begin(), all.begin() + n, all.end(), byDistanceThenId);
    all.resize(n);
    return all;
}

const DistanceReference& Retriever::imageReference(bool withBands) const {
    const int k = withBands ? 1 : 0;
    std::call_once(referenceOnce_[k], [&] {
        const DistanceReference* stored = index_ ? index_->reference(withBands) : nullptr;
        reference_[k] = stored ? *stored : imageDistanceReference(kb_, withBands, kReferenceSamples, index_.get());
    });
    return reference_[k];
}

std::vector<Match> Retriever::retrieve(const Tiq& q, const RetrievalOptions& o, const IdFilter& allow) const {
    const RetrievalKb& kb = kb_;
    if (q.profile.size() < 2) throw Error("the query profile has fewer than 2 samples");
    const std::size_t keep = std::max<std::size_t>(1, o.keep);
    std::vector<Match> out;
    switch (o.method) {
        case RetrievalMethod::ed:
        case RetrievalMethod::dtw: {
            const IdFilter filter = o.profileSameAxis ? withAxis(kb, q.axis, allow) : allow;
            const ProfileSearch& search = o.method == RetrievalMethod::ed ? static_cast<const ProfileSearch&>(ed_) : dtwSearch();
            for (const Neighbour& n : search.searchKnn(q.profile, keep, filter)) out.push_back({n.id, -1, n.distance});
            break;
        }
        case RetrievalMethod::cnn:
            for (const auto& [d, i] : imageStage(q, keep, allow, false, o.exactImages, o.indexBreadth)) out.push_back({i, d, -1});
            break;
        case RetrievalMethod::twoStage: {
            // Re-rank the image stage's N by exact DTW; the pruned search restricted to them
            // returns exactly what computing all N distances would, with fewer of them.
            std::vector<double> imageDist(kb.size(), -1);
            for (const auto& [d, i] : imageStage(q, std::max<std::size_t>(1, o.topN), allow, false, o.exactImages, o.indexBreadth))
                imageDist[i] = d;
            for (const Neighbour& n : dtwSearch().searchKnn(q.profile, keep, [&](std::size_t id) { return imageDist[id] >= 0; }))
                out.push_back({n.id, imageDist[n.id], n.distance});
            break;
        }
        case RetrievalMethod::fused:
            out = fusedRerank(kb, q, imageStage(q, std::max<std::size_t>(1, o.topN), allow, true, o.exactImages, o.indexBreadth),
                              dtwOptions_, o.fusion, keep, threads_);
            break;
    }
    if (out.empty()) throw Error("no KB ray is allowed for this query (empty KB, or every volume excluded)");
    return out;
}

Tiq rayTiq(const RetrievalKb& kb, std::size_t ray) {
    return {kb.profiles[ray],
            kb.rays[ray].ray.axis,
            kb.hasFeatures() ? kb.featureA(ray) : nullptr,
            kb.hasFeatures() ? kb.featureB(ray) : nullptr,
            kb.hasBandFeatures() ? kb.bandFeatureA(ray) : nullptr,
            kb.hasBandFeatures() ? kb.bandFeatureB(ray) : nullptr,
            kb.locations[ray]};
}

std::vector<std::uint8_t> retrievedSois(const RetrievalKb& kb, const std::vector<Match>& matches, std::size_t votes) {
    if (matches.empty()) return {};
    if (votes <= 1) return kb.rays[matches.front().ray].ray.sois;
    const std::size_t n = std::min(votes, matches.size());
    std::map<std::uint8_t, std::size_t> count;
    for (std::size_t i = 0; i < n; ++i)
        for (auto s : kb.rays[matches[i].ray].ray.sois) ++count[s];
    std::vector<std::uint8_t> out;
    for (const auto& [s, c] : count)
        if (2 * c > n) out.push_back(s);
    return out;
}

std::vector<std::uint8_t> transferLabels(std::span<const float> query, std::span<const float> matchProfile,
                                         std::span<const std::uint8_t> matchLabels, const DtwOptions& dtwOptions) {
    if (matchLabels.size() != matchProfile.size()) throw Error("label transfer needs one label per sample of the match");
    const DtwResult r = dtw(query, matchProfile, dtwOptions, true);
    std::vector<std::uint8_t> labels(query.size(), 0);
    std::vector<bool> set(query.size(), false);
    for (const auto& [qi, ci] : r.path)
        if (!set[qi]) {
            labels[qi] = matchLabels[ci];
            set[qi] = true;
        }
    return labels;
}

std::vector<std::uint8_t> transferLabelsVoted(std::span<const float> query, const RetrievalKb& kb,
                                              const std::vector<Match>& matches, std::size_t k, const DtwOptions& dtw,
                                              unsigned threads) {
    k = std::min(k, matches.size());
    if (k == 0) throw Error("label transfer needs at least one match");
    std::vector<std::vector<std::uint8_t>> each(k);
    parallelFor(k, threads, [&](std::size_t i) {
        const std::size_t ray = matches[i].ray;
        each[i] = transferLabels(query, kb.profiles[ray], kb.rays[ray].ray.profile.labels, dtw);
    });
    std::vector<std::uint8_t> out(query.size());
    std::array<std::uint16_t, 256> votes{};
    for (std::size_t s = 0; s < query.size(); ++s) {
        for (const auto& labels : each) ++votes[labels[s]];
        std::uint8_t best = each[0][s];
        for (const auto& labels : each)
            if (votes[labels[s]] > votes[best]) best = labels[s];
        out[s] = best;
        for (const auto& labels : each) votes[labels[s]] = 0;
    }
    return out;
}

}  // namespace cbr
