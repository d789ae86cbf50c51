// Lower bounds for the exact sqrt(S)/K DTW distance; see bounds.h.
//
// Notation: n = Lq, m = Lc; a path with d diagonal steps has K = n + m - 1 - d cells;
// R_i <= every cell cost of row i, C_j <= every cell cost of column j; c00 and cEnd are the
// costs of the two corner cells every path contains.
//
// Value bound A(d) <= S for every path with d diagonals. Every cell but (0,0) is entered
// by a step: a vertical step enters a new row (cost >= R_i), a horizontal one a new column
// (>= C_j), a diagonal one both (>= max(R_i, C_j) = R_i + C_j - min(R_i, C_j)). Each row
// and each column after the first is entered exactly once, so
//   S >= c00 + sum_{i>0} R_i + sum_{j>0} C_j - d M,   M >= min(max_i R_i, max_j C_j),
// and the end cell, counted there by a floor R_{n-1} or C_{m-1} or both, really costs cEnd:
// add cEnd - max(R_{n-1}, C_{m-1}) >= 0. Counting rows only (or columns only) and the two
// corners: S >= c00 + cEnd + sum_{0<i<n-1} R_i. A(d) is the largest of these. Histogram
// floors are not known per position; R_0 <= c00 and R_{n-1} <= cEnd give the weaker
// S >= sum_i R_i + sum_j C_j - c00 - d M and S >= sum_i R_i. Then
//   distance >= min over 0 <= d <= min(n, m) - 1 of sqrt(A(d)) / K(d).
// Histogram floors: a sample x in a bin whose value range [lo, hi] holds no sample of the
// other profile lies between that profile's nearest values a < lo and b > hi, so its floor
// is (x - a)^2 when hi <= (a + b) / 2, (b - x)^2 when lo >= (a + b) / 2, and at least
// min(lo - a, b - hi)^2 otherwise; bins whose range meets the other profile's get 0.
//
// Abandoning test for "distance > tau". Let t = tau^2 and f(d) = t K(d)^2, convex in d.
// Drop the d with A(d) > f(d); on the range [dLo, dHi] of those left, f lies below its
// chord f(dLo) - lambda (d - dLo) with lambda = t (2 (n + m - 1) - dLo - dHi) >= 0. Hence if
// no path has S + lambda d below theta = f(dLo) + lambda dLo, every path with
// dLo <= d <= dHi has S >= theta - lambda d >= f(d), i.e. sqrt(S)/K >= tau, and the others
// were dropped. That is the penalised programme of dtw_kernel.h, whose increments are
// non-negative, so it abandons once every partial path plus the floors of the rows and
// columns it has still to enter reaches theta.
#include "profile/bounds.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "profile/dtw_kernel.h"

namespace cbr {
namespace {

using dtwkernel::cellCost;

constexpr double kInf = std::numeric_limits<double>::infinity();
// Rounding in the bounds must not prune a candidate that ties with tau.
constexpr double kSlack = 1 + 2e-9;

// The sum of the floors of `from`'s samples against `to`'s values; `largest` receives an
// upper bound on the largest floor.
double histogramFloorSum(const ValueHistogram& from, const ValueHistogram& to, double& largest) {
    const std::vector<ValueHistogram::Bin>& other = to.bins;
    double sum = 0;
    largest = 0;
    std::size_t p = 0;  // first bin of `to` with an index >= the current one
    for (const ValueHistogram::Bin& b : from.bins) {
        while (p < other.size() && other[p].index < b.index) ++p;
        const bool same = p < other.size() && other[p].index == b.index;
        double below = p > 0 ? other[p - 1].max : -kInf;
        const std::size_t next = same ? p + 1 : p;
        double above = next < other.size() ? other[next].min : kInf;
        if (same) {
            if (other[p].max < b.min) below = other[p].max;
            else if (other[p].min > b.max) above = other[p].min;
            else continue;
        }
        const double gapBelow = b.min - below, gapAbove = above - b.max;
        const double middle = below == -kInf ? -kInf : above == kInf ? kInf : 0.5 * (below + above);
        if (b.max <= middle)
            sum += b.aboveMin2 + 2 * gapBelow * b.aboveMin + b.count * gapBelow * gapBelow;
        else if (b.min >= middle)
            sum += b.belowMax2 + 2 * gapAbove * b.belowMax + b.count * gapAbove * gapAbove;
        else
            sum += b.count * std::min(gapBelow, gapAbove) * std::min(gapBelow, gapAbove);
        const double far = std::min({b.max - below, above - b.min, 0.5 * (above - below)});
        largest = std::max(largest, far * far);
    }
    return sum;
}

ValueBound cornerBound(std::span<const float> q, std::span<const float> c, double& c00, double& cEnd) {
    const int n = int(q.size()), m = int(c.size());
    c00 = cellCost(q[0], c[0]);
    cEnd = cellCost(q[n - 1], c[m - 1]);
    ValueBound b;
    b.longestPath = n + m - 1;
    b.maxDiagonals = std::min(n, m) - 1;
    b.flat = b.sloped = n == 1 && m == 1 ? c00 : c00 + cEnd;
    return b;
}

}  // namespace

SortedProfile sortProfile(std::span<const float> profile) {
    SortedProfile s;
    s.positions.resize(profile.size());
    std::iota(s.positions.begin(), s.positions.end(), 0u);
    std::stable_sort(s.positions.begin(), s.positions.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return profile[a] < profile[b]; });
    s.values.reserve(profile.size());
    for (std::uint32_t p : s.positions) s.values.push_back(profile[p]);
    return s;
}

// One walk through both sorted lists in merged order: the nearest value of the other list
// to each sample is the other list's last value passed or its next one. Branch-free, since
// which list comes next is as good as random.
void cellFloors(const SortedProfile& query, const SortedProfile& candidate, CellFloors& out) {
    const std::vector<float>& qv = query.values;
    const std::vector<float>& cv = candidate.values;
    const std::size_t n = qv.size(), m = cv.size();
    out.row.resize(n);
    out.col.resize(m);
    double lastQ = -kInf, lastC = -kInf;
    std::size_t i = 0, j = 0;
    while (i < n && j < m) {
        const double a = qv[i], b = cv[j];
        const bool fromQuery = a <= b;
        const double x = fromQuery ? a : b, head = fromQuery ? b : a, passed = fromQuery ? lastC : lastQ;
        const double floor = std::min(cellCost(x, head), cellCost(x, passed));
        double* slot = fromQuery ? &out.row[query.positions[i]] : &out.col[candidate.positions[j]];
        *slot = floor;
        lastQ = fromQuery ? a : lastQ;
        lastC = fromQuery ? lastC : b;
        i += fromQuery;
        j += !fromQuery;
    }
    for (; i < n; ++i) out.row[query.positions[i]] = cellCost(qv[i], lastC);
    for (; j < m; ++j) out.col[candidate.positions[j]] = cellCost(cv[j], lastQ);
}

int ValueBinning::index(float v) const {
    const double k = std::floor((double(v) - lo) / width);
    return k < 0 ? 0 : k >= count ? count - 1 : int(k);
}

ValueBinning ValueBinning::spanning(std::span<const float> samples, int count) {
    ValueBinning b;
    b.count = std::max(1, count);
    if (samples.empty()) return b;
    const auto [lo, hi] = std::minmax_element(samples.begin(), samples.end());
    b.lo = *lo;
    b.width = *hi > *lo ? (double(*hi) - *lo) / b.count : 1.0;
    return b;
}

ValueHistogram valueHistogram(std::span<const float> profile, const ValueBinning& binning) {
    std::vector<std::pair<int, float>> keyed;
    keyed.reserve(profile.size());
    for (float v : profile) keyed.emplace_back(binning.index(v), v);
    std::sort(keyed.begin(), keyed.end());
    ValueHistogram h;
    for (std::size_t s = 0; s < keyed.size();) {
        std::size_t e = s;
        while (e < keyed.size() && keyed[e].first == keyed[s].first) ++e;
        ValueHistogram::Bin b;
        b.index = keyed[s].first;
        b.count = double(e - s);
        b.min = keyed[s].second;
        b.max = keyed[e - 1].second;
        for (std::size_t k = s; k < e; ++k) {
            const double up = keyed[k].second - b.min, down = b.max - keyed[k].second;
            b.aboveMin += up;
            b.aboveMin2 += up * up;
            b.belowMax += down;
            b.belowMax2 += down * down;
        }
        h.bins.push_back(b);
        s = e;
    }
    return h;
}

ValueBound valueBound(std::span<const float> q, std::span<const float> c, const CellFloors& floors) {
    double c00, cEnd;
    ValueBound b = cornerBound(q, c, c00, cEnd);
    const int n = int(q.size()), m = int(c.size());
    if (n == 1 && m == 1) return b;
    const std::vector<double>& r = floors.row;
    const std::vector<double>& cf = floors.col;
    const double inner = n > 2 ? std::accumulate(r.begin() + 1, r.end() - 1, 0.0) : 0.0;
    const double innerCols = m > 2 ? std::accumulate(cf.begin() + 1, cf.end() - 1, 0.0) : 0.0;
    b.flat += std::max(inner, innerCols);
    const double rowsAfterFirst = std::accumulate(r.begin() + 1, r.end(), 0.0);
    const double colsAfterFirst = std::accumulate(cf.begin() + 1, cf.end(), 0.0);
    b.sloped = c00 + rowsAfterFirst + colsAfterFirst + cEnd - std::max(r[n - 1], cf[m - 1]);
    b.slope = std::min(*std::max_element(r.begin(), r.end()), *std::max_element(cf.begin(), cf.end()));
    return b;
}

ValueBound valueBound(std::span<const float> q, std::span<const float> c, const ValueHistogram& queryBins,
                      const ValueHistogram& candidateBins) {
    double c00, cEnd;
    ValueBound b = cornerBound(q, c, c00, cEnd);
    double largestRow, largestCol;
    const double rows = histogramFloorSum(queryBins, candidateBins, largestRow);
    const double cols = histogramFloorSum(candidateBins, queryBins, largestCol);
    b.flat = std::max({b.flat, rows, cols});
    b.sloped = rows + cols - c00;
    b.slope = std::min(largestRow, largestCol);
    return b;
}

// (sloped - d slope) / K^2 rises then falls in d, and flat / K^2 rises, so the minimum of
// A(d) / K^2 sits at 0, at the last diagonal count, or where the two terms cross.
double leastDistance(const ValueBound& b) {
    auto ratio = [&](int d) {
        const double k = b.longestPath - d;
        return b.at(d) / (k * k);
    };
    double least = std::min(ratio(0), ratio(b.maxDiagonals));
    if (b.slope > 0 && b.sloped > b.flat) {
        const double cross = (b.sloped - b.flat) / b.slope;
        if (cross < b.maxDiagonals) {
            const int below = int(std::floor(cross));
            least = std::min({least, ratio(below), ratio(std::min(below + 1, b.maxDiagonals))});
        }
    }
    return std::sqrt(std::max(0.0, least));
}

bool dtwExceeds(std::span<const float> query, std::span<const float> candidate, const CellFloors& floors, double tau,
                const DtwOptions& options) {
    const ValueBound b = valueBound(query, candidate, floors);
    const double t = tau * tau * kSlack;
    auto open = [&](int d) {
        const double k = b.longestPath - d;
        return b.at(d) < t * k * k;
    };
    int dLo = 0, dHi = b.maxDiagonals;
    while (dLo <= dHi && !open(dLo)) ++dLo;
    while (dHi > dLo && !open(dHi)) --dHi;
    if (dLo > dHi) return true;
    const double lambda = t * (2.0 * b.longestPath - dLo - dHi);
    const double kLo = b.longestPath - dLo;
    const dtwkernel::Grid g = dtwkernel::makeGrid(query, candidate, options.bandRadius);
    return dtwkernel::penalisedMinExceeds(g, lambda, t * kLo * kLo + lambda * dLo, floors.row, floors.col);
}

StaircasePath staircaseBelow(std::span<const float> query, std::span<const float> candidate,
                             const CellFloors& floors, double tau, const DtwOptions& options) {
    const dtwkernel::Grid g = dtwkernel::makeGrid(query, candidate, options.bandRadius);
    const double k = g.longestPath(), least = tau * k;
    const double cost = dtwkernel::leastStaircaseBelow(g, least * least, floors.row, floors.col);
    return {cost, cost < kInf ? std::sqrt(cost) / k : kInf};  // as distances.cpp divides
}

}  // namespace cbr

