// Exhaustive and pruned profile search; see search.h.
#include "profile/search.h"

#include <algorithm>
#include <atomic>
#include <limits>
#include <string>
#include <utility>

#include "core/error.h"
#include "core/parallel.h"

namespace cbr {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A bound this close to the k-th distance might be a tie that rounding pushed up.
constexpr double kBoundSlack = 1 + 1e-9;
// Enough bins that tissue classes fall apart (about 32 HU over a CT's range), few enough
// that a histogram bound costs a fraction of a microsecond.
constexpr int kValueBins = 128;

bool nearer(const Neighbour& a, const Neighbour& b) {
    return a.distance < b.distance || (a.distance == b.distance && a.id < b.id);
}

// The k nearest offered so far, as a max-heap on (distance, id).
class TopK {
public:
    explicit TopK(std::size_t k) : k_(k) {}
    void offer(const Neighbour& n) {
        if (heap_.size() < k_) {
            heap_.push_back(n);
            std::push_heap(heap_.begin(), heap_.end(), nearer);
        } else if (k_ > 0 && nearer(n, heap_.front())) {
            std::pop_heap(heap_.begin(), heap_.end(), nearer);
            heap_.back() = n;
            std::push_heap(heap_.begin(), heap_.end(), nearer);
        }
    }
    double kth() const { return heap_.size() < k_ || k_ == 0 ? kInf : heap_.front().distance; }
    const std::vector<Neighbour>& items() const { return heap_; }

private:
    std::size_t k_;
    std::vector<Neighbour> heap_;
};

std::vector<Neighbour> merged(const std::vector<TopK>& parts, std::size_t k) {
    std::vector<Neighbour> all;
    for (const TopK& p : parts) all.insert(all.end(), p.items().begin(), p.items().end());
    std::sort(all.begin(), all.end(), nearer);
    if (all.size() > k) all.resize(k);
    return all;
}

std::vector<std::size_t> allowedIds(std::size_t count, const IdFilter& allow) {
    std::vector<std::size_t> ids;
    ids.reserve(count);
    for (std::size_t id = 0; id < count; ++id)
        if (!allow || allow(id)) ids.push_back(id);
    return ids;
}

void checkQuery(std::span<const float> query) {
    if (query.empty()) throw Error("cannot search with an empty query profile", "profile search");
}

// Distances throw on empty profiles; better at set-up than in the middle of a search.
void checkSetup(const ProfileStore& store) {
    for (std::size_t id = 0; id < store.size(); ++id)
        if (store[id].empty()) throw Error("profile " + std::to_string(id) + " is empty", "ProfileStore");
}

void lowerTo(std::atomic<double>& shared, double value) {
    double seen = shared.load(std::memory_order_relaxed);
    while (value < seen && !shared.compare_exchange_weak(seen, value, std::memory_order_relaxed)) {
    }
}

}  // namespace

std::size_t ProfileStore::add(std::span<const float> profile) {
    if (profile.empty()) throw Error("cannot store an empty profile", "ProfileStore");
    samples.insert(samples.end(), profile.begin(), profile.end());
    offsets.push_back(samples.size());
    return size() - 1;
}

double ProfileSpace::distance(std::span<const float> query, std::span<const float> candidate) const {
    return metric == ProfileMetric::ed ? edDistance(query, candidate, edLength) : dtwDistance(query, candidate, dtw);
}

ExhaustiveSearch::ExhaustiveSearch(const ProfileStore& store, ProfileSpace space, unsigned threads)
    : store_(store), space_(space), threads_(threadCount(threads, store.size())) {
    checkSetup(store);
}

std::vector<Neighbour> ExhaustiveSearch::searchKnn(std::span<const float> query, std::size_t k,
                                                   const IdFilter& allow) const {
    checkQuery(query);
    const std::vector<std::size_t> ids = allowedIds(store_.size(), allow);
    std::vector<TopK> parts(threads_, TopK(k));
    parallelFor(threads_, threads_, [&](std::size_t t) {
        for (std::size_t p = t; p < ids.size(); p += threads_)
            parts[t].offer({ids[p], space_.distance(query, store_[ids[p]])});
    });
    return merged(parts, k);
}

PrunedDtwSearch::PrunedDtwSearch(const ProfileStore& store, DtwOptions options, unsigned threads)
    : store_(store), options_(options), threads_(threadCount(threads, store.size())) {
    if (options.objective != DtwObjective::exact)
        throw Error("the pruned search's bounds hold for the exact DTW objective only", "PrunedDtwSearch");
    checkSetup(store);
    binning_ = ValueBinning::spanning(store.samples, kValueBins);
    sorted_.reserve(store.size());
    histograms_.reserve(store.size());
    for (std::size_t id = 0; id < store.size(); ++id) {
        sorted_.push_back(sortProfile(store[id]));
        histograms_.push_back(valueHistogram(store[id], binning_));
    }
}

std::vector<Neighbour> PrunedDtwSearch::searchKnn(std::span<const float> query, std::size_t k,
                                                  const IdFilter& allow) const {
    return search(query, k, allow, nullptr);
}

std::vector<Neighbour> PrunedDtwSearch::search(std::span<const float> query, std::size_t k, const IdFilter& allow,
                                               PruneStats* stats) const {
    checkQuery(query);
    const std::vector<std::size_t> ids = allowedIds(store_.size(), allow);
    const SortedProfile sortedQuery = sortProfile(query);
    const ValueHistogram queryBins = valueHistogram(query, binning_);

    // Histogram bounds first, so that the scan meets the likely neighbours early and can
    // stop at the first bound beyond the k-th distance.
    std::vector<std::pair<double, std::size_t>> order(ids.size());
    parallelFor(threads_, threads_, [&](std::size_t t) {
        for (std::size_t p = t; p < ids.size(); p += threads_) {
            const std::size_t id = ids[p];
            order[p] = {leastDistance(valueBound(query, store_[id], queryBins, histograms_[id])), id};
        }
    });
    std::sort(order.begin(), order.end());

    std::vector<TopK> parts(threads_, TopK(k));
    std::vector<PruneStats> counts(threads_);
    std::atomic<double> kth{k == 0 ? -kInf : kInf};
    std::atomic<std::size_t> next{0};
    parallelFor(threads_, threads_, [&](std::size_t t) {
        CellFloors floors;
        for (std::size_t p; (p = next.fetch_add(1, std::memory_order_relaxed)) < order.size();) {
            const auto [bound, id] = order[p];
            const double tau = kth.load(std::memory_order_relaxed);
            if (bound > tau * kBoundSlack) break;  // and so are all later bounds
            const std::span<const float> candidate = store_[id];
            if (tau < kInf) {
                cellFloors(sortedQuery, sorted_[id], floors);
                if (dtwExceeds(query, candidate, floors, tau, options_)) {
                    ++counts[t].abandoned;
                    continue;
                }
            }
            parts[t].offer({id, dtwDistance(query, candidate, options_)});
            ++counts[t].computed;
            lowerTo(kth, parts[t].kth());
        }
    });
    if (stats) {
        *stats = {};
        stats->allowed = ids.size();
        for (const PruneStats& c : counts) {
            stats->abandoned += c.abandoned;
            stats->computed += c.computed;
        }
        stats->valueBound = ids.size() - stats->abandoned - stats->computed;
    }
    return merged(parts, k);
}

}  // namespace cbr
