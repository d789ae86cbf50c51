// Retrieval methods. Exhaustive scans are cheap here (a few thousand rays); DTW over all
// rays goes through the exact pruned search.
#include "retrieval/retrieval.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "core/error.h"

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

// The best `n` rays by image distance among those of the query's axis that `allow` admits.
std::vector<std::pair<double, std::size_t>> imageStage(const RetrievalKb& kb, const Tiq& q, std::size_t n,
                                                       const IdFilter& allow) {
    if (!kb.hasFeatures()) throw Error("this method needs image features; load the KB with an extractor");
    if (!q.featureA || !q.featureB) throw Error("the query has no image features");
    std::vector<std::pair<double, std::size_t>> all;
    for (std::size_t i = 0; i < kb.size(); ++i) {
        if (kb.rays[i].ray.axis != q.axis || (allow && !allow(i))) continue;
        all.push_back({imageDistance(kb, q, i), i});
    }
    n = std::min(n, all.size());
    std::partial_sort(all.begin(), all.begin() + n, all.end(), byDistanceThenId);
    all.resize(n);
    return all;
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
    }
    return "?";
}

RetrievalMethod parseMethod(const std::string& name) {
    for (auto m : {RetrievalMethod::ed, RetrievalMethod::dtw, RetrievalMethod::cnn, RetrievalMethod::twoStage})
        if (methodName(m) == name) return m;
    throw Error("unknown retrieval method '" + name + "' (ed, dtw, cnn, two-stage)", "--method");
}

double imageDistance(const RetrievalKb& kb, const Tiq& q, std::size_t ray) {
    return euclidean(q.featureA, kb.featureA(ray), kb.dim) + euclidean(q.featureB, kb.featureB(ray), kb.dim);
}

Retriever::Retriever(RetrievalKb kb, DtwOptions dtw, int threads)
    : kb_(std::move(kb)),
      dtwOptions_(dtw),
      ed_(kb_.profiles, ProfileSpace{ProfileMetric::ed, {}, 0}, threads),
      dtw_(kb_.profiles, dtw, threads) {}

std::vector<Match> Retriever::retrieve(const Tiq& q, const RetrievalOptions& o, const IdFilter& allow) const {
    const RetrievalKb& kb = kb_;
    if (q.profile.size() < 2) throw Error("the query profile has fewer than 2 samples");
    const std::size_t keep = std::max<std::size_t>(1, o.keep);
    std::vector<Match> out;
    switch (o.method) {
        case RetrievalMethod::ed:
        case RetrievalMethod::dtw: {
            const IdFilter filter = o.profileSameAxis ? withAxis(kb, q.axis, allow) : allow;
            const ProfileSearch& search = o.method == RetrievalMethod::ed ? static_cast<const ProfileSearch&>(ed_) : dtw_;
            for (const Neighbour& n : search.searchKnn(q.profile, keep, filter)) out.push_back({n.id, -1, n.distance});
            break;
        }
        case RetrievalMethod::cnn:
            for (const auto& [d, i] : imageStage(kb, q, keep, allow)) out.push_back({i, d, -1});
            break;
        case RetrievalMethod::twoStage: {
            // Re-rank the image stage's N by exact DTW; the pruned search restricted to them
            // returns exactly what computing all N distances would, with fewer of them.
            std::vector<double> imageDist(kb.size(), -1);
            for (const auto& [d, i] : imageStage(kb, q, std::max<std::size_t>(1, o.topN), allow)) imageDist[i] = d;
            for (const Neighbour& n : dtw_.searchKnn(q.profile, keep, [&](std::size_t id) { return imageDist[id] >= 0; }))
                out.push_back({n.id, imageDist[n.id], n.distance});
            break;
        }
    }
    if (out.empty()) throw Error("no KB ray is allowed for this query (empty KB, or every volume excluded)");
    return out;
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

std::vector<std::uint8_t> transferLabels(std::span<const float> query, const KbRay& match, const DtwOptions& dtwOptions) {
    const DtwResult r = dtw(query, match.ray.profile.intensity, dtwOptions, true);
    std::vector<std::uint8_t> labels(query.size(), 0);
    std::vector<bool> set(query.size(), false);
    for (const auto& [qi, ci] : r.path)
        if (!set[qi]) {
            labels[qi] = match.ray.profile.labels[ci];
            set[qi] = true;
        }
    return labels;
}

}  // namespace cbr
