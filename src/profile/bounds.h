// Lower bounds on the exact DTW distance sqrt(S)/K (distances.h), for pruning a search:
// the value bound A(d) <= S of every path with d diagonal steps, from the samples' values
// alone (exact per-sample floors in O(Lq + Lc) from sorted samples, or coarser ones in
// O(bins) from value histograms), and an abandoning test "distance > tau" on the penalised
// DTW programme. bounds.cpp proves them for profiles of different lengths and every path
// length K; they hold with or without a band (a band only removes paths). The classic
// LB_Keogh says nothing without a band and LB_Kim bounds S rather than S/K: these are
// their counterparts for this objective.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "profile/distances.h"

namespace cbr {

// A profile's samples in ascending order, with their positions.
struct SortedProfile {
    std::vector<float> values;
    std::vector<std::uint32_t> positions;
};

SortedProfile sortProfile(std::span<const float> profile);

// row[i] = min over j of (q_i - c_j)^2 and col[j] = min over i: every cell of row i
// (column j) costs at least that. Found by merging the two sorted sample lists.
struct CellFloors {
    std::vector<double> row, col;
};

void cellFloors(const SortedProfile& query, const SortedProfile& candidate, CellFloors& out);

// Equal-width value bins shared by the profiles of one search.
struct ValueBinning {
    double lo = 0, width = 1;
    int count = 1;
    int index(float v) const;
    static ValueBinning spanning(std::span<const float> samples, int count);
};

// A profile's samples per non-empty bin: the bin's extremes and the sums of the samples'
// distances (and squared distances) to them, which keep the bound free of cancellation.
struct ValueHistogram {
    struct Bin {
        int index = 0;
        double count = 0, min = 0, max = 0;
        double aboveMin = 0, aboveMin2 = 0, belowMax = 0, belowMax2 = 0;
    };
    std::vector<Bin> bins;  // ascending index
};

ValueHistogram valueHistogram(std::span<const float> profile, const ValueBinning& binning);

// A(d) = max(flat, sloped - d * slope) <= S for every path with d diagonals.
struct ValueBound {
    double flat = 0, sloped = 0, slope = 0;
    int longestPath = 0, maxDiagonals = 0;  // K without diagonals; d at most
    double at(int d) const { return sloped - d * slope > flat ? sloped - d * slope : flat; }
};

ValueBound valueBound(std::span<const float> query, std::span<const float> candidate, const CellFloors& floors);
ValueBound valueBound(std::span<const float> query, std::span<const float> candidate, const ValueHistogram& queryBins,
                      const ValueHistogram& candidateBins);

// min over d of sqrt(A(d)) / K(d): a lower bound on the exact distance.
double leastDistance(const ValueBound& bound);

// True only if dtwDistance(query, candidate, options) > tau is proven (a few relative
// 1e-9 of slack absorb rounding); false means "maybe not". Abandons as soon as it can.
bool dtwExceeds(std::span<const float> query, std::span<const float> candidate, const CellFloors& floors, double tau,
                const DtwOptions& options);

// dtwStaircase(query, candidate, options) to the bit when its distance is below tau, else
// a path of infinite cost and distance; abandons as soon as it can.
StaircasePath staircaseBelow(std::span<const float> query, std::span<const float> candidate,
                             const CellFloors& floors, double tau, const DtwOptions& options);

}  // namespace cbr
