// Distances between intensity profiles, the method's profile "spaces": the ED baseline of
// Kohlmann et al. and DTW with the paper's objective sqrt(sum of cell costs) / K, computed
// exactly, plus the classic DTW variant for comparison. Pure functions; searching a
// collection is search.h's job, lower bounds are bounds.h's.
#pragma once

#include <cstddef>
#include <limits>
#include <span>
#include <utility>
#include <vector>

namespace cbr {

// `length` samples spanning the profile from its first to its last sample, linearly
// interpolated (a single output sample is the value at the profile's midpoint).
std::vector<float> resampleLinear(std::span<const float> profile, std::size_t length);

// Euclidean distance after resampling both profiles to `commonLength` samples, 0 meaning
// the query's own length. The default keeps the query fixed and compares every candidate
// on the query's grid, so one query's distances to a whole KB sum the same number of terms
// and stay comparable; pass one common length for all pairs when queries are compared too.
double edDistance(std::span<const float> query, std::span<const float> candidate, std::size_t commonLength = 0);

enum class DtwObjective {
    // The paper's: min over warping paths of sqrt(S) / K (S the path's cost sum, K its
    // number of cells), found exactly (see distances.cpp).
    exact,
    // Classic DTW: a path of least S (ties by a fixed step order), reported as sqrt(S) / K
    // of that path. One dynamic programme instead of several, but a different path: the
    // division by K rewards long paths, which classic DTW does not see.
    classic,
};

struct DtwOptions {
    DtwObjective objective = DtwObjective::exact;
    // Sakoe-Chiba band: cells within this many candidate samples of the diagonal scaled to
    // the two lengths (widened where a staircase path would not fit). < 0: no band. A band
    // changes the distance; it is an approximation of the paper's, to be evaluated as such.
    int bandRadius = -1;
};

struct DtwResult {
    double distance = 0;
    std::vector<std::pair<int, int>> path;  // (query sample, candidate sample) from (0,0); empty unless asked for
};

DtwResult dtw(std::span<const float> query, std::span<const float> candidate, const DtwOptions& options = {},
              bool withPath = false);

inline double dtwDistance(std::span<const float> query, std::span<const float> candidate,
                          const DtwOptions& options = {}) {
    return dtw(query, candidate, options).distance;
}

// A least-cost staircase path (no diagonal steps) within the band: its cost S, summed as
// the exact search sums it, and sqrt(S)/K. The exact search starts from this path and only
// ever improves on it, so `distance` is never below the exact objective's dtwDistance with
// the same band, to the bit; on CT-like pairs it is within about 1% of it.
struct StaircasePath {
    double cost = 0, distance = 0;
};

StaircasePath dtwStaircase(std::span<const float> query, std::span<const float> candidate,
                           const DtwOptions& options = {});

struct CellFloors;  // bounds.h

// The exact objective's dtwDistance, to the bit, given what a search already has for the
// pair and the exact search would otherwise compute first: its cell floors (cellFloors of
// bounds.h) and its staircase path (dtwStaircase, or staircaseBelow of bounds.h), one of
// infinite cost standing for "not known". Only where the distance is below `below`: at or
// above it, some value at least `below` (a search's tau, which prunes the search over paths
// as a distance found would).
double dtwDistance(std::span<const float> query, std::span<const float> candidate, const DtwOptions& options,
                   const CellFloors& floors, const StaircasePath& staircase,
                   double below = std::numeric_limits<double>::infinity());

}  // namespace cbr
