// The dynamic programme every DTW variant of this module runs: over the Lq x Lc matrix of
// cell costs (q_i - c_j)^2, the minimum of S + lambda * d over monotone paths from (0,0) to
// (Lq-1, Lc-1), where S is the path's cost sum and d its number of diagonal steps. A path
// with d diagonals has K = Lq + Lc - 1 - d cells, so this is the Lagrangian of "least S at
// a given K" that distances.cpp builds the exact sqrt(S)/K objective from, and the test
// that bounds.cpp prunes with. Internal to src/profile/.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <utility>
#include <vector>

namespace cbr::dtwkernel {

// The matrix's shape: the two profiles (which must outlive it) and, per row, the allowed
// column range. Costs are computed in double from the float samples, exactly converted.
struct Grid {
    std::span<const float> q, c;
    std::vector<int> lo, hi;  // row i may use columns lo[i]..hi[i]
    int rows() const { return int(q.size()); }
    int cols() const { return int(c.size()); }
    int longestPath() const { return rows() + cols() - 1; }  // K of a path without diagonals
};

// bandRadius < 0: the full matrix. Otherwise columns within bandRadius of the diagonal
// scaled to the two lengths, widened where needed so that a staircase path fits.
Grid makeGrid(std::span<const float> q, std::span<const float> c, int bandRadius);

inline double cellCost(double a, double b) { return (a - b) * (a - b); }

struct PathSummary {
    int diagonals = 0;
    double cost = 0;  // S, summed along the path from (0,0)
};

struct PenalisedMin {
    double value = 0;  // S + lambda * d of the minimiser
    PathSummary path;
};

// The minimiser of S + lambda * d (lambda >= 0; infinity allows only (1,0) and (0,1)
// steps) if its value is below `threshold`, else nothing. `rowFloor[i]` (`colFloor[j]`)
// must bound every cell cost of row i (column j) from below, or be empty. A path still has
// to enter every later row and column, a row or column by itself at least its floor, both
// at once (a diagonal step) at least the larger floor plus lambda; a cell whose value plus
// that rest reaches the threshold is dropped (EAPrunedDTW-style), which cannot drop a path
// below it. Ties go to the step from above, then the diagonal one. `moves` is scratch that
// afterwards holds the steps of the live cells, for pathFromMoves.
std::optional<PenalisedMin> penalisedMinBelow(const Grid& g, double lambda, double threshold,
                                              std::span<const double> rowFloor, std::span<const double> colFloor,
                                              std::vector<std::uint8_t>& moves);

// True only if no path has S + lambda * d below `threshold`; true whenever none is below
// threshold * exceedsMargin(g)^2. The same programme without moves, in single precision
// (dtw_kernel.cpp bounds its rounding), returning as soon as a whole row is dropped.
bool penalisedMinExceeds(const Grid& g, double lambda, double threshold, std::span<const double> rowFloor,
                         std::span<const double> colFloor);

// How far above the threshold penalisedMinExceeds keeps cells (a relative 5e-7 per cell
// of the longest path).
double exceedsMargin(const Grid& g);

// The least S over staircase paths (lambda infinity), summed in the order in which
// penalisedMinBelow sums its minimiser's cost, so equal to that cost to the bit, without
// recording moves.
double leastStaircase(const Grid& g);

// leastStaircase(g) when that is below `threshold`, else infinity, dropping cells as
// penalisedMinBelow does (lambda infinity) against threshold (1 + 1e-9).
double leastStaircaseBelow(const Grid& g, double threshold, std::span<const double> rowFloor,
                           std::span<const double> colFloor);

std::vector<std::pair<int, int>> pathFromMoves(const Grid& g, const std::vector<std::uint8_t>& moves);

}  // namespace cbr::dtwkernel
