// Top-k search over a collection of intensity profiles, hnswlib-style: a space (what the
// distance is: ED or DTW, distances.h) and algorithms behind one interface: the
// exhaustive scan, the reference for everything, and the lower-bound-pruned DTW search,
// which returns exactly what the exhaustive scan returns. A filter keeps ids out (the query's
// own volume in cross-validation, or everything but the image stage's top N when
// re-ranking). Ids are positions in the ProfileStore; mapping them to KB rays is the
// caller's.
#pragma once

#include <cstddef>
#include <functional>
#include <span>
#include <vector>

#include "profile/bounds.h"
#include "profile/distances.h"

namespace cbr {

// Profiles back to back in one array: profile id is samples[offsets[id], offsets[id + 1]).
struct ProfileStore {
    std::vector<float> samples;
    std::vector<std::size_t> offsets{0};

    std::size_t size() const { return offsets.size() - 1; }
    std::span<const float> operator[](std::size_t id) const {
        return std::span<const float>(samples).subspan(offsets[id], offsets[id + 1] - offsets[id]);
    }
    std::size_t add(std::span<const float> profile);  // the new id; throws on an empty profile
};

struct Neighbour {
    std::size_t id = 0;
    double distance = 0;
    bool operator==(const Neighbour&) const = default;
};

// True when the id may be returned; an empty filter allows every id. Called once per id,
// from the calling thread.
using IdFilter = std::function<bool(std::size_t id)>;

enum class ProfileMetric { ed, dtw };

struct ProfileSpace {
    ProfileMetric metric = ProfileMetric::dtw;
    DtwOptions dtw;            // for ProfileMetric::dtw
    std::size_t edLength = 0;  // ED's common length, 0: the query's (see edDistance)
    double distance(std::span<const float> query, std::span<const float> candidate) const;
};

class ProfileSearch {
public:
    virtual ~ProfileSearch() = default;
    // The k nearest allowed profiles, ascending by distance, ties by id.
    virtual std::vector<Neighbour> searchKnn(std::span<const float> query, std::size_t k,
                                             const IdFilter& allow = {}) const = 0;
};

// Both algorithms keep a reference to the store, which must outlive them and not change.
// `threads` as in core/parallel.h (0: all cores).
class ExhaustiveSearch final : public ProfileSearch {
public:
    ExhaustiveSearch(const ProfileStore& store, ProfileSpace space, unsigned threads = 1);
    std::vector<Neighbour> searchKnn(std::span<const float> query, std::size_t k,
                                     const IdFilter& allow = {}) const override;

private:
    const ProfileStore& store_;
    ProfileSpace space_;
    unsigned threads_;  // resolved (core/parallel.h): one part of each search per thread
};

// Where the pruned search's candidates went.
struct PruneStats {
    std::size_t allowed = 0;
    std::size_t valueBound = 0;  // never looked at again: their value bound exceeded tau
    std::size_t abandoned = 0;   // the penalised programme proved them farther
    std::size_t computed = 0;    // full exact distance
    std::size_t staircases = 0;  // upper bounds computed (not a fate: abandoned or computed later)
};

// Exact DTW (DtwObjective::exact, any band) with the bounds of bounds.h, in two rounds
// around tau, the k-th least of the upper bounds and exact distances found so far (which k
// candidates are no farther than). First candidates go in ascending order of their
// histogram value bound, the scan stops at the first bound above tau, the abandoning test
// drops those proven farther, and each one left gets its staircase distance, an upper bound
// that costs one dynamic programme instead of several (when the first candidate's is within
// 5% of its distance, as with far neighbours; otherwise its exact distance at once). Then
// the ones left, nearest upper bound first, meet the abandoning test again with the final
// tau, which leaves few more than k for the full exact distance. Threads share tau.
// Keeps sorted samples and a value histogram per candidate (about 9 bytes a sample).
class PrunedDtwSearch final : public ProfileSearch {
public:
    PrunedDtwSearch(const ProfileStore& store, DtwOptions options = {}, unsigned threads = 1);
    std::vector<Neighbour> searchKnn(std::span<const float> query, std::size_t k,
                                     const IdFilter& allow = {}) const override;
    std::vector<Neighbour> search(std::span<const float> query, std::size_t k, const IdFilter& allow,
                                  PruneStats* stats) const;

private:
    const ProfileStore& store_;
    DtwOptions options_;
    unsigned threads_;  // resolved (core/parallel.h): one part of each search per thread
    ValueBinning binning_;                    // over the store's samples
    std::vector<ValueHistogram> histograms_;  // per candidate, for the first bound
    std::vector<SortedProfile> sorted_;       // per candidate, for the exact floors
};

}  // namespace cbr
