// The penalised DTW programme; see dtw_kernel.h.
#include "profile/dtw_kernel.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace cbr::dtwkernel {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

enum : std::uint8_t { kUp, kLeft, kDiagonal };

// What a path leaving row i - 1 (column j - 1) must still pay, per later row (column):
// `sum` adds the floors; `excess` adds what a diagonal step can save beyond lambda by
// entering a row and a column with one cell, at most the floor minus lambda. The rest
// after cell (i, j) is rows.sum[i + 1] + cols.sum[j + 1] - min of the two excesses.
struct RestEntry {
    double sum = 0, excess = 0;
};

std::vector<RestEntry> restsOf(std::span<const double> floor, std::size_t size, double lambda) {
    std::vector<RestEntry> r(size + 1);
    if (floor.empty()) return r;
    for (std::size_t k = size; k-- > 0;)
        r[k] = {r[k + 1].sum + floor[k], r[k + 1].excess + std::max(0.0, floor[k] - lambda)};
    return r;
}

double restAfter(const RestEntry& row, const RestEntry& col) {
    return row.sum + col.sum - std::min(row.excess, col.excess);
}

// One row-by-row pass. Index j + 1 of a row buffer holds column j. Only columns
// first..last of the previous row are live, and the entries just outside that range are
// kept at infinity, so a row reads its predecessors without range checks. Returns the
// value at the end cell (infinity when it was dropped).
template <bool kRecordMoves>
double pass(const Grid& g, double lambda, double threshold, std::span<const double> rowFloor,
            std::span<const double> colFloor, std::uint8_t* moves) {
    const int n = g.rows(), m = g.cols();
    const std::vector<RestEntry> rows = restsOf(rowFloor, n, lambda), cols = restsOf(colFloor, m, lambda);
    std::vector<double> prv(m + 2, kInf), cur(m + 2, kInf);
    int first = 0, last = -1;
    {
        double sum = 0;
        for (int j = 0; j <= g.hi[0]; ++j) {
            sum += cellCost(g.q[0], g.c[j]);
            if (sum + restAfter(rows[1], cols[j + 1]) >= threshold) break;
            prv[j + 1] = sum;
            if constexpr (kRecordMoves) moves[j] = kLeft;
            last = j;
        }
        if (last < 0) return kInf;
    }
    for (int i = 1; i < n; ++i) {
        const double qi = g.q[i];
        const RestEntry rowRest = rows[i + 1];
        const int hi = g.hi[i];
        std::uint8_t* mv = kRecordMoves ? moves + std::size_t(i) * m : nullptr;
        int newFirst = -1, newLast = -1;
        double left = kInf;
        int j = std::max(g.lo[i], first);
        // Above and diagonally above may be live up to column last + 1. A dropped cell
        // still feeds its left value on: whatever follows it is dropped too, because its
        // rest shrinks by no more than the cells added cost.
        for (const int stop = std::min(hi, last + 1); j <= stop; ++j) {
            const double cost = cellCost(qi, g.c[j]);
            const double up = prv[j + 1], diagonal = prv[j] + lambda;
            const double viaAbove = std::min(up, diagonal) + cost, viaLeft = left + cost;
            left = std::min(viaAbove, viaLeft);
            const bool live = left + restAfter(rowRest, cols[j + 1]) < threshold;
            cur[j + 1] = live ? left : kInf;
            newFirst = newFirst < 0 && live ? j : newFirst;
            newLast = live ? j : newLast;
            if constexpr (kRecordMoves) {
                const unsigned fromLeft = viaLeft < viaAbove, fromDiagonal = diagonal < up;
                mv[j] = std::uint8_t(fromLeft | (fromDiagonal & (fromLeft ^ 1u)) << 1);
            }
        }
        // Beyond it only a run of left steps from a live cell can continue.
        for (; j <= hi && newLast == j - 1; ++j) {
            left += cellCost(qi, g.c[j]);
            if (left + restAfter(rowRest, cols[j + 1]) >= threshold) break;
            newLast = j;
            cur[j + 1] = left;
            if constexpr (kRecordMoves) mv[j] = kLeft;
        }
        if (newFirst < 0) return kInf;
        cur[newFirst] = kInf;
        cur[newLast + 2] = kInf;
        first = newFirst;
        last = newLast;
        std::swap(prv, cur);
    }
    return last == m - 1 ? prv[m] : kInf;
}

// The same programme without a threshold: every cell of the band, branch-free, since
// which step wins is as good as random here.
double fullPass(const Grid& g, double lambda, std::uint8_t* moves) {
    const int n = g.rows(), m = g.cols();
    std::vector<double> prv(m + 2, kInf), cur(m + 2, kInf);
    double sum = 0;
    for (int j = 0; j <= g.hi[0]; ++j) {
        sum += cellCost(g.q[0], g.c[j]);
        prv[j + 1] = sum;
        moves[j] = kLeft;
    }
    for (int i = 1; i < n; ++i) {
        const double qi = g.q[i];
        const int lo = g.lo[i], hi = g.hi[i];
        std::uint8_t* mv = moves + std::size_t(i) * m;
        // The band's edges: nothing left of lo, nothing above beyond the previous row's hi.
        cur[lo] = kInf;
        for (int j = g.hi[i - 1] + 1; j <= hi; ++j) prv[j + 1] = kInf;
        double left = kInf;
        for (int j = lo; j <= hi; ++j) {
            const double cost = cellCost(qi, g.c[j]);
            const double up = prv[j + 1], diagonal = prv[j] + lambda;
            const double viaAbove = std::min(up, diagonal) + cost, viaLeft = left + cost;
            left = std::min(viaAbove, viaLeft);
            cur[j + 1] = left;
            // kLeft, else kDiagonal or kUp, in arithmetic: a branch would mispredict.
            const unsigned fromLeft = viaLeft < viaAbove, fromDiagonal = diagonal < up;
            mv[j] = std::uint8_t(fromLeft | (fromDiagonal & (fromLeft ^ 1u)) << 1);
        }
        std::swap(prv, cur);
    }
    return prv[m];
}

}  // namespace

Grid makeGrid(std::span<const float> q, std::span<const float> c, int bandRadius) {
    if (q.empty() || c.empty()) throw Error("DTW needs two non-empty profiles", "dtw");
    Grid g;
    g.q.assign(q.begin(), q.end());
    g.c.assign(c.begin(), c.end());
    const int n = g.rows(), m = g.cols();
    g.lo.assign(n, 0);
    g.hi.assign(n, m - 1);
    if (bandRadius < 0 || n == 1) return g;
    const double slope = double(m - 1) / double(n - 1);
    for (int i = 0; i < n; ++i) {
        const double centre = i * slope;
        g.lo[i] = std::max(0, int(std::floor(centre - bandRadius)));
        g.hi[i] = std::min(m - 1, int(std::ceil(centre + bandRadius)));
    }
    for (int i = 0; i + 1 < n; ++i) g.lo[i + 1] = std::min(g.lo[i + 1], g.hi[i]);
    return g;
}

std::optional<PenalisedMin> penalisedMinBelow(const Grid& g, double lambda, double threshold,
                                              std::span<const double> rowFloor, std::span<const double> colFloor,
                                              std::vector<std::uint8_t>& moves) {
    moves.resize(std::size_t(g.rows()) * g.cols());
    const double value = threshold == kInf ? fullPass(g, lambda, moves.data())
                                           : pass<true>(g, lambda, threshold, rowFloor, colFloor, moves.data());
    if (!(value < threshold)) return std::nullopt;
    // The minimiser's diagonals and cost, summed from (0,0) as the path runs.
    PenalisedMin r{value, {}};
    const std::vector<std::pair<int, int>> path = pathFromMoves(g, moves);
    for (const auto& [i, j] : path) r.path.cost += cellCost(g.q[i], g.c[j]);
    r.path.diagonals = g.longestPath() - int(path.size());
    return r;
}

bool penalisedMinExceeds(const Grid& g, double lambda, double threshold, std::span<const double> rowFloor,
                         std::span<const double> colFloor) {
    return !(pass<false>(g, lambda, threshold, rowFloor, colFloor, nullptr) < threshold);
}

std::vector<std::pair<int, int>> pathFromMoves(const Grid& g, const std::vector<std::uint8_t>& moves) {
    const int m = g.cols();
    std::vector<std::pair<int, int>> path;
    int i = g.rows() - 1, j = m - 1;
    path.emplace_back(i, j);
    while (i > 0 || j > 0) {
        const std::uint8_t how = moves[std::size_t(i) * m + j];
        if (how != kLeft) --i;
        if (how != kUp) --j;
        path.emplace_back(i, j);
    }
    std::reverse(path.begin(), path.end());
    return path;
}

}  // namespace cbr::dtwkernel
