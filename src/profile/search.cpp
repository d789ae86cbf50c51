// Exhaustive and pruned profile search; see search.h.
#include "profile/search.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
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
// How close the first candidate's staircase distance must be to its distance for the
// staircase round: a staircase path costs about a third of an exact search, but the looser
// tau costs the abandoning tests more. Oblique lines against the 3840-ray KB mostly give
// 1.00-1.09 (a few 1.2-1.7), the synthetic near neighbours of profile_bench 2.4-5.3 and one
// 1.097, whose staircase round ran 20% more instructions than the exact one.
constexpr double kCloseStaircase = 1.05;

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

// One query's state shared by the threads: the k least exact distances and the k least
// upper bounds found so far, each list one entry per id. Either list's k-th value, once it
// has k entries, is at least the k-th distance of the collection (k candidates are no
// farther), and so is tau, the smaller of the two: a candidate proven farther than tau is
// not among the k nearest, and one at tau or nearer is never pruned.
class Progress {
public:
    explicit Progress(std::size_t k) : exact_(k), upper_(k) {}
    double tau() const { return tau_.load(std::memory_order_relaxed); }
    void offerUpper(const Neighbour& n) { offer(upper_, n); }
    void offerExact(const Neighbour& n) { offer(exact_, n); }
    std::vector<Neighbour> nearest() const {
        std::vector<Neighbour> all = exact_.items();
        std::sort(all.begin(), all.end(), nearer);
        return all;
    }

private:
    void offer(TopK& list, const Neighbour& n) {
        const std::lock_guard<std::mutex> lock(mutex_);
        list.offer(n);
        tau_.store(std::min(exact_.kth(), upper_.kth()), std::memory_order_relaxed);
    }
    std::mutex mutex_;
    TopK exact_, upper_;
    std::atomic<double> tau_{kInf};
};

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
    if (stats) *stats = {ids.size(), ids.size(), 0, 0, 0};
    if (k == 0) return {};
    const SortedProfile sortedQuery = sortProfile(query);
    const ValueHistogram queryBins = valueHistogram(query, binning_);

    // Histogram bounds first, so that the scan meets the likely neighbours early and can
    // stop at the first bound beyond tau.
    std::vector<std::pair<double, std::size_t>> order(ids.size());
    parallelFor(threads_, threads_, [&](std::size_t t) {
        for (std::size_t p = t; p < ids.size(); p += threads_) {
            const std::size_t id = ids[p];
            order[p] = {leastDistance(valueBound(query, store_[id], queryBins, histograms_[id])), id};
        }
    });
    std::sort(order.begin(), order.end());

    Progress progress(k);
    std::vector<PruneStats> counts(threads_);
    struct Left {
        StaircasePath staircase;
        std::size_t id;
        bool operator<(const Left& o) const {
            return staircase.distance < o.staircase.distance || (staircase.distance == o.staircase.distance && id < o.id);
        }
    };
    std::vector<std::vector<Left>> found(threads_);
    // Every test and distance below takes the candidate's floors, computed once per round.
    auto floorsOf = [&](std::size_t id, CellFloors& floors) { cellFloors(sortedQuery, sorted_[id], floors); };
    // Proven farther than tau: the candidate cannot be among the k nearest.
    auto farther = [&](std::size_t id, double tau, const CellFloors& floors) {
        return dtwExceeds(query, store_[id], floors, tau, options_);
    };
    // The exact distance is only needed below this, where a candidate at tau (which ties go
    // to by id) still counts; tau only falls, so one found beyond it stays out.
    auto admitting = [](double tau) { return std::nextafter(tau, kInf); };
    // Scan: each candidate that the bounds leave gets its staircase path, an upper bound
    // that tightens tau almost as the exact distance would for a fraction of its cost, when
    // staircase paths are close to the distances: far neighbours, as oblique lines have
    // among axis-aligned rays. Near neighbours' best paths take many diagonal steps, their
    // staircase paths are far longer and costlier, and tau must come from exact distances.
    // The first candidate, computed both ways, tells which kind the query has.
    bool byStaircase = false;
    std::size_t start = 0;
    if (!order.empty()) {
        const std::size_t id = order[0].second;
        CellFloors floors;
        floorsOf(id, floors);
        const StaircasePath staircase = dtwStaircase(query, store_[id], options_);
        const double distance = dtwDistance(query, store_[id], options_, floors, staircase);
        progress.offerExact({id, distance});
        ++counts[0].computed;
        byStaircase = staircase.distance <= distance * kCloseStaircase;
        start = 1;
    }
    std::atomic<std::size_t> next{start};
    parallelFor(threads_, threads_, [&](std::size_t t) {
        CellFloors floors;
        for (std::size_t p; (p = next.fetch_add(1, std::memory_order_relaxed)) < order.size();) {
            const auto [bound, id] = order[p];
            const double tau = progress.tau();
            if (bound > tau * kBoundSlack) break;  // and so are all later bounds
            floorsOf(id, floors);
            if (tau < kInf && farther(id, tau, floors)) {
                ++counts[t].abandoned;
                continue;
            }
            if (!byStaircase) {
                progress.offerExact({id, dtwDistance(query, store_[id], options_, floors, {kInf, kInf}, admitting(tau))});
                ++counts[t].computed;
                continue;
            }
            // Only one below tau tightens it; an infinite one means "not known" below.
            const StaircasePath staircase = tau < kInf ? staircaseBelow(query, store_[id], floors, tau, options_)
                                                       : dtwStaircase(query, store_[id], options_);
            if (staircase.distance < kInf) progress.offerUpper({id, staircase.distance});
            found[t].push_back({staircase, id});
        }
    });
    // The candidates left, nearest upper bound first, against the final tau of the scan,
    // lowered further by each exact distance. One whose upper bound is at most tau cannot
    // be proven farther, so it goes straight to the exact search.
    std::vector<Left> left;
    for (const auto& f : found) left.insert(left.end(), f.begin(), f.end());
    std::sort(left.begin(), left.end());
    next = 0;
    parallelFor(threads_, threads_, [&](std::size_t t) {
        CellFloors floors;
        for (std::size_t p; (p = next.fetch_add(1, std::memory_order_relaxed)) < left.size();) {
            const auto& [staircase, id] = left[p];
            const double tau = progress.tau();
            floorsOf(id, floors);
            if (staircase.distance > tau && farther(id, tau, floors)) {
                ++counts[t].abandoned;
                continue;
            }
            progress.offerExact({id, dtwDistance(query, store_[id], options_, floors, staircase, admitting(tau))});
            ++counts[t].computed;
        }
    });
    if (stats) {
        for (const PruneStats& c : counts) {
            stats->abandoned += c.abandoned;
            stats->computed += c.computed;
        }
        stats->staircases = left.size();
        stats->valueBound = ids.size() - stats->abandoned - stats->computed;
    }
    return progress.nearest();
}

}  // namespace cbr
