// The penalised DTW programme; see dtw_kernel.h.
#include "profile/dtw_kernel.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <tuple>
#include <utility>

#if defined(__x86_64__)
#include <emmintrin.h>
#endif

#include "core/cpu_clones.h"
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

// Rows are computed four at a time, staggered by one column: in step t row i + r of the
// strip takes column t - r, so the four cells of a step depend only on earlier steps and
// run as one vector of four doubles (one AVX register in the x86-64-v3 clone of
// core/cpu_clones.h, two SSE2 ones in the baseline), instead of one dependency chain
// through every cell of a row.
constexpr int kStrip = 4;
using Doubles = double __attribute__((vector_size(8 * kStrip)));
using DoublesMask = long long __attribute__((vector_size(8 * kStrip)));

Doubles minOf(Doubles a, Doubles b) { return b < a ? b : a; }  // std::min per lane
// The lanes of a vector V (Doubles here, Floats below) from consecutive elements at p
// (any alignment).
template <class V, class T>
V load(const T* p) {
    V v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
// Lane r's sign bit as bit r (a true comparison lane is all ones).
int bitsOf(DoublesMask live) {
#if defined(__x86_64__)
    using PairMask = long long __attribute__((vector_size(16)));
    const PairMask low = __builtin_shufflevector(live, live, 0, 1), high = __builtin_shufflevector(live, live, 2, 3);
    return _mm_movemask_pd(reinterpret_cast<__m128d>(low)) | _mm_movemask_pd(reinterpret_cast<__m128d>(high)) << 2;
#else
    int bits = 0;
    for (int r = 0; r < kStrip; ++r) bits |= (live[r] ? 1 : 0) << r;
    return bits;
#endif
}
// One row down the strip: {in, v[0], v[1], v[2]}.
Doubles shiftIn(Doubles v, double in) { return __builtin_shufflevector(v, Doubles{} + in, 4, 0, 1, 2); }

// Byte r set to 1 for each bit r of the index: four lanes' flags as four move bytes.
constexpr std::array<std::uint32_t, 16> kSpread = [] {
    std::array<std::uint32_t, 16> a{};
    for (unsigned b = 0; b < 16; ++b)
        for (unsigned r = 0; r < 4; ++r) a[b] |= (b >> r & 1u) << (8 * r);
    return a;
}();

// Where the step into cell (i, j) is kept: row 0 first, then per strip of four rows and
// per step t, the four rows' steps side by side, as a step computes them.
std::size_t moveIndex(int i, int j, int m) {
    if (i == 0) return std::size_t(j);
    const int strip = (i - 1) / kStrip, r = (i - 1) % kStrip;
    return std::size_t(m) + (std::size_t(strip) * (m + kStrip - 1) + std::size_t(j + r)) * kStrip + r;
}

std::size_t movesSize(int n, int m) {
    return std::size_t(m) + std::size_t((n - 1 + kStrip - 1) / kStrip) * (m + kStrip - 1) * kStrip;
}

// Per column j, what a step of a strip of kRows rows reads, reversed and padded so that
// the columns t, t - 1, ..., t - kRows + 1 of step t are ascending from index base - t:
// the sample and the two terms of the rest after the column that `rest(cols[j + 1])` gives.
template <typename T, int kRows>
struct ColumnLanes {
    std::vector<T> c, restSum, restOther;
    int base = 0;
    template <typename Rest>
    ColumnLanes(const Grid& g, const std::vector<RestEntry>& cols, Rest rest) : base(g.cols() + kRows - 2) {
        const std::size_t size = std::size_t(base) + kRows + 1;
        c.assign(size, 0);
        restSum.assign(size, 0);
        restOther.assign(size, 0);
        for (int j = 0; j < g.cols(); ++j) {
            c[base - j] = g.c[j];
            std::tie(restSum[base - j], restOther[base - j]) = rest(cols[j + 1]);
        }
    }
};

// The window of columns a pass computes, strip by strip: the first and last live column
// of the row above the strip, how far `above` holds values, and what the strip's last row
// makes of them.
struct Window {
    int first = 0, last = -1, written = -1;
    int lastLane = 0, newFirst = -1, newLast = -1, seen = 0, lastBits = 0;

    void startStrip(int lane) {
        lastLane = lane;
        newFirst = newLast = -1;
        seen = lastBits = 0;
    }
    // Step t's live lanes (bit r: row r of the strip); false when nothing of the strip can
    // be live any more: nothing above is live beyond `last`, and a cell can only be live
    // next to a live one.
    bool step(int t, int bits, bool drop) {
        if (bits >> lastLane & 1) {
            newFirst = newFirst < 0 ? t - lastLane : newFirst;
            newLast = t - lastLane;
        }
        seen |= bits;
        const bool more = !(drop && t > last && (bits | lastBits) == 0);
        lastBits = bits;
        return more;
    }
    // After a strip of `rows` rows stopped at step t (of `stop`): clears `above` beyond
    // what the strip's last row wrote; false when that row has no live cell.
    template <typename T>
    bool endStrip(T* above, int t, int stop, int rows, T infinity) {
        const int top = std::min(t, stop) - (rows - 1);
        for (int j = std::max(top + 1, 0); j <= written; ++j) above[j] = infinity;
        written = top;
        if (!(seen >> lastLane & 1)) return false;
        first = newFirst;
        last = newLast;
        return true;
    }
};

// Steps t = start..stop of a strip, step.template operator()<kEdge>(t) each, until one says
// nothing of the strip can be live any more; the steps within [inside, insideEnd], where
// every lane is a row inside its band, without the band's masks. Returns where it stopped.
template <typename Step>
int runStrip(int start, int stop, int inside, int insideEnd, Step& step) {
    int t = start;
    for (; t <= stop; ++t) {
        const bool more = t >= inside && t <= insideEnd ? step.template operator()<false>(t)
                                                        : step.template operator()<true>(t);
        if (!more) break;
    }
    return t;
}

// One pass. Values are those of every path within the band and a window of columns: the
// window starts at the first live cell of the row above and ends once no cell of the strip
// can be live, a cell being live while its value plus the rest (restAfter) stays below the
// threshold. Every path below the threshold has only live cells (its prefix plus the rest
// is at most its total), so it stays in the window and the end value is the minimum when
// that is below the threshold; a dead cell's value may still feed others, which costs
// nothing in exactness and keeps the liveness test off the dependency chain. kDrop false:
// the whole band, every cell live. Returns the value at the end cell (infinity when the
// window lost it).
template <bool kRecordMoves, bool kDrop>
double pass(const Grid& g, double lambda, double threshold, std::span<const double> rowFloor,
            std::span<const double> colFloor, std::uint8_t* moves) {
    const int n = g.rows(), m = g.cols();
    const std::vector<RestEntry> rows = restsOf(kDrop ? rowFloor : std::span<const double>{}, n, lambda);
    const std::vector<RestEntry> cols = restsOf(kDrop ? colFloor : std::span<const double>{}, m, lambda);
    // The row above a strip: column j at index j + kStrip.
    std::vector<double> above(std::size_t(m) + 2 * kStrip, kInf);
    double* const prv = above.data() + kStrip;
    Window w;
    {
        double sum = 0;
        for (int j = 0; j <= g.hi[0]; ++j) {
            sum += cellCost(g.q[0], g.c[j]);
            if (kDrop && sum + restAfter(rows[1], cols[j + 1]) >= threshold) break;
            prv[j] = sum;
            if constexpr (kRecordMoves) moves[j] = kLeft;
            w.last = w.written = j;
        }
        if (w.last < 0) return kInf;
    }
    if (n == 1) return w.last == m - 1 ? prv[m - 1] : kInf;
    const ColumnLanes<double, kStrip> lanes(g, cols, [](const RestEntry& e) { return std::pair(e.sum, e.excess); });
    const Doubles lambdas = Doubles{} + lambda, thresholds = Doubles{} + threshold, infinities = Doubles{} + kInf;
    double end = kInf;
    for (int i = 1; i < n; i += kStrip) {
        const int valid = std::min(kStrip, n - i), lastLane = valid - 1;
        double q[kStrip], rowSum[kStrip], rowExcess[kStrip], lo[kStrip], hi[kStrip];
        for (int r = 0; r < kStrip; ++r) {
            const bool row = r < valid;
            q[r] = row ? g.q[i + r] : 0;
            rowSum[r] = row ? rows[i + r + 1].sum : 0;
            rowExcess[r] = row ? rows[i + r + 1].excess : 0;
            lo[r] = row ? g.lo[i + r] + r : kInf;  // in steps t: lane r's column is t - r
            hi[r] = row ? g.hi[i + r] + r : -kInf;
        }
        const Doubles qs = load<Doubles>(q), sums = load<Doubles>(rowSum), excesses = load<Doubles>(rowExcess);
        const Doubles los = load<Doubles>(lo), his = load<Doubles>(hi);
        const int start = std::max(w.first, g.lo[i]), stop = g.hi[i + lastLane] + lastLane;
        // Steps where every lane is a row inside its band need no masks.
        const int inside = valid == kStrip ? g.lo[i + lastLane] + lastLane : stop + 1, insideEnd = g.hi[i];
        const bool endStrip = i + lastLane == n - 1;
        std::uint8_t* const stripMoves = kRecordMoves ? moves + moveIndex(i, 0, m) : nullptr;
        Doubles prev = infinities, prevPrev = infinities;
        w.startStrip(lastLane);
        // One step; false when nothing of the strip can be live any more.
        auto step = [&]<bool kEdge>(int t) {
            const int x = lanes.base - t;
            const Doubles gap = qs - load<Doubles>(lanes.c.data() + x), cost = gap * gap;
            const Doubles up = shiftIn(prev, prv[t]), diagonal = shiftIn(prevPrev, prv[t - 1]) + lambdas;
            const Doubles viaAbove = minOf(up, diagonal) + cost, viaLeft = prev + cost;
            Doubles v = minOf(viaAbove, viaLeft);
            int bits = (1 << kStrip) - 1;
            if constexpr (kEdge) {
                const Doubles at = Doubles{} + double(t);
                const DoublesMask in = (at >= los) & (at <= his);
                v = in ? v : infinities;
                bits = bitsOf(in);
            }
            if constexpr (kDrop) {
                const Doubles rest =
                    (sums + load<Doubles>(lanes.restSum.data() + x)) - minOf(excesses, load<Doubles>(lanes.restOther.data() + x));
                bits = bitsOf(v + rest < thresholds);
            }
            if constexpr (kRecordMoves) {
                // kLeft, else kDiagonal or kUp, per lane; out-of-band lanes' slots are never read.
                const int left = bitsOf(viaLeft < viaAbove), diagonalBits = bitsOf(diagonal < up);
                const std::uint32_t four = kSpread[left] | kSpread[diagonalBits & ~left] << 1;
                std::memcpy(stripMoves + std::size_t(t) * kStrip, &four, sizeof four);
            }
            prv[t - (kStrip - 1)] = v[kStrip - 1];
            if (endStrip && t - lastLane == m - 1) end = v[lastLane];
            prevPrev = prev;
            prev = v;
            return w.step(t, bits, kDrop);
        };
        if (!w.endStrip(prv, runStrip(start, stop, inside, insideEnd, step), stop, kStrip, kInf)) return kInf;
    }
    return w.last == m - 1 ? end : kInf;
}

// The abandoning test in single precision: strips of eight rows in eight float lanes,
// so that a step computes eight cells where a double step computes four. Exact for its
// purpose: with u = 2^-24, the cost of two float samples comes out at most (1 + u)^3
// times (q - c)^2, and a cell adds at most three more roundings (lambda, the diagonal's
// sum, the cell's sum), so by induction along a path of k cells its end cell's value is at
// most (1 + u)^(4k) times the path's S + lambda d. The rest is the larger of two sums of
// non-negative terms rounded down to float (no cancellation), at most (1 + u) times its
// double value once added, and liveness adds once more: every cell of a path below the
// threshold stays below threshold (1 + u)^(4K + 2), K the longest path, which the float
// threshold exceeds (exceedsMargin, rounded up). So every path below the threshold stays
// live, the window keeps it as in `pass`, and the end value stays below the float
// threshold: "exceeds" is proven. Conversely, values are at least (1 - u)^(4K) times
// the paths', so none below threshold * margin^2 means "exceeds".
// Eight rows a step as one vector of eight floats: one AVX register in the x86-64-v3 clone
// (core/cpu_clones.h), two SSE ones in the baseline. Sixteen rows (two such vectors) ran
// no fewer instructions in SSE quads, what a step saved being lost to the wider stagger and
// later abandoning.
constexpr int kFloatRows = 8;
using Floats = float __attribute__((vector_size(4 * kFloatRows)));
using FloatsMask = int __attribute__((vector_size(4 * kFloatRows)));
constexpr float kInfF = std::numeric_limits<float>::infinity();

Floats minOf(Floats a, Floats b) { return b < a ? b : a; }
Floats maxOf(Floats a, Floats b) { return b > a ? b : a; }
int bitsOf(FloatsMask live) {
#if defined(__x86_64__)
    using QuadMask = int __attribute__((vector_size(16)));
    const QuadMask low = __builtin_shufflevector(live, live, 0, 1, 2, 3), high = __builtin_shufflevector(live, live, 4, 5, 6, 7);
    return _mm_movemask_ps(reinterpret_cast<__m128>(low)) | _mm_movemask_ps(reinterpret_cast<__m128>(high)) << 4;
#else
    int bits = 0;
    for (int r = 0; r < kFloatRows; ++r) bits |= (live[r] ? 1 : 0) << r;
    return bits;
#endif
}
// One row down the strip: {in, v[0], ..., v[6]}.
Floats shiftIn(Floats v, float in) { return __builtin_shufflevector(v, Floats{} + in, 8, 0, 1, 2, 3, 4, 5, 6); }

// A float at most x (at least x): rounding to nearest moves a normal float by at most a
// relative 2^-24, less than the factor; 2^-100 keeps clear of subnormals. A floor sum
// below zero is rounding, its true value being at least 0.
float floatBelow(double x) { return x > 0x1p-100 ? float(x * (1 - 0x1p-22)) : 0.0f; }
float floatAbove(double x) { return std::max(float(x * (1 + 0x1p-22)), 0x1p-100f); }

// The rest after a cell, restAfter's max(row.sum - row.excess + col.sum, row.sum + col.sum -
// col.excess), from two terms per row and per column.
std::pair<float, float> floatRest(const RestEntry& e) { return {floatBelow(e.sum), floatBelow(e.sum - e.excess)}; }

bool exceedsInFloat(const Grid& g, double lambda, double threshold, std::span<const double> rowFloor,
                    std::span<const double> colFloor) {
    const int n = g.rows(), m = g.cols();
    const std::vector<RestEntry> rows = restsOf(rowFloor, n, lambda), cols = restsOf(colFloor, m, lambda);
    const float limit = floatAbove(threshold * exceedsMargin(g));
    std::vector<float> above(std::size_t(m) + 2 * kFloatRows, kInfF);
    float* const prv = above.data() + kFloatRows;
    Window w;
    {
        const auto [sum0, less0] = floatRest(rows[1]);
        float sum = 0;
        for (int j = 0; j <= g.hi[0]; ++j) {
            const float gap = g.q[0] - g.c[j];
            sum += gap * gap;
            const auto [sum1, less1] = floatRest(cols[j + 1]);
            if (!(sum + std::max(less0 + sum1, sum0 + less1) < limit)) break;
            prv[j] = sum;
            w.last = w.written = j;
        }
        if (w.last < 0) return true;
    }
    if (n == 1) return !(w.last == m - 1 && prv[m - 1] < limit);
    const ColumnLanes<float, kFloatRows> lanes(g, cols, floatRest);
    const Floats lambdas = Floats{} + float(lambda), limits = Floats{} + limit, infinities = Floats{} + kInfF;
    float end = kInfF;
    for (int i = 1; i < n; i += kFloatRows) {
        const int valid = std::min(kFloatRows, n - i), lastLane = valid - 1;
        // Per lane r (row i + r): sample, rest terms, band in steps (lane r's column is t - r).
        float q[kFloatRows], rowSum[kFloatRows], rowLess[kFloatRows], lo[kFloatRows], hi[kFloatRows];
        for (int r = 0; r < kFloatRows; ++r) {
            const bool row = r < valid;
            q[r] = row ? g.q[i + r] : 0;
            std::tie(rowSum[r], rowLess[r]) = row ? floatRest(rows[i + r + 1]) : std::pair(0.0f, 0.0f);
            lo[r] = row ? float(g.lo[i + r] + r) : kInfF;
            hi[r] = row ? float(g.hi[i + r] + r) : -kInfF;
        }
        const Floats qs = load<Floats>(q), sums = load<Floats>(rowSum), lesses = load<Floats>(rowLess);
        const Floats los = load<Floats>(lo), his = load<Floats>(hi);
        Floats prev = infinities, prevPrev = infinities;
        const int start = std::max(w.first, g.lo[i]), stop = g.hi[i + lastLane] + lastLane;
        const int inside = valid == kFloatRows ? g.lo[i + lastLane] + lastLane : stop + 1, insideEnd = g.hi[i];
        const bool endStrip = i + lastLane == n - 1;
        w.startStrip(lastLane);
        auto step = [&]<bool kEdge>(int t) {
            const int x = lanes.base - t;
            const Floats gap = qs - load<Floats>(lanes.c.data() + x);
            const Floats up = shiftIn(prev, prv[t]), diagonal = shiftIn(prevPrev, prv[t - 1]) + lambdas;
            Floats v = minOf(minOf(up, diagonal), prev) + gap * gap;
            if constexpr (kEdge) {
                const Floats at = Floats{} + float(t);
                v = (at >= los) & (at <= his) ? v : infinities;
            }
            const Floats rest = maxOf(lesses + load<Floats>(lanes.restSum.data() + x), sums + load<Floats>(lanes.restOther.data() + x));
            const int bits = bitsOf(v + rest < limits);
            prv[t - (kFloatRows - 1)] = v[kFloatRows - 1];
            if (endStrip && t - lastLane == m - 1) end = v[lastLane];
            prevPrev = prev;
            prev = v;
            return w.step(t, bits, true);
        };
        if (!w.endStrip(prv, runStrip(start, stop, inside, insideEnd, step), stop, kFloatRows, kInfF)) return true;
    }
    return !(w.last == m - 1 && end < limit);
}

// The programmes as the public functions run them, each cloned per CPU.
CBRTF_CPU_CLONES double passWithMoves(const Grid& g, double lambda, double threshold, std::span<const double> rowFloor,
                                      std::span<const double> colFloor, std::uint8_t* moves) {
    return threshold == kInf ? pass<true, false>(g, lambda, threshold, {}, {}, moves)
                             : pass<true, true>(g, lambda, threshold, rowFloor, colFloor, moves);
}
CBRTF_CPU_CLONES double staircasePass(const Grid& g, double threshold, std::span<const double> rowFloor,
                                      std::span<const double> colFloor) {
    return threshold == kInf ? pass<false, false>(g, kInf, kInf, {}, {}, nullptr)
                             : pass<false, true>(g, kInf, threshold, rowFloor, colFloor, nullptr);
}
CBRTF_CPU_CLONES bool exceedsTest(const Grid& g, double lambda, double threshold, std::span<const double> rowFloor,
                                  std::span<const double> colFloor) {
    return exceedsInFloat(g, lambda, threshold, rowFloor, colFloor);
}

}  // namespace

Grid makeGrid(std::span<const float> q, std::span<const float> c, int bandRadius) {
    if (q.empty() || c.empty()) throw Error("DTW needs two non-empty profiles", "dtw");
    Grid g{q, c, {}, {}};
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
    moves.resize(movesSize(g.rows(), g.cols()));
    const double value = passWithMoves(g, lambda, threshold, rowFloor, colFloor, moves.data());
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
    return exceedsTest(g, lambda, threshold, rowFloor, colFloor);
}

// (1 + u)^(4K + 2) <= 1 + (8K + 4) u while (4K + 2) u <= 1 (profiles of up to a million
// samples); 12 u more cover the double rounding of the threshold and the floor sums.
double exceedsMargin(const Grid& g) { return 1 + (8.0 * g.longestPath() + 16) * 0x1p-24; }

double leastStaircase(const Grid& g) { return staircasePass(g, kInf, {}, {}); }

// Equal to the bit: every value is a float sum along one path, in path order, as in
// leastStaircase, and dropping cells only removes paths, so the result is never below
// leastStaircase's. A least staircase path of a cost below `threshold` has, at each of its
// cells, a value plus rest of at most its cost (the floors bound the rest of its cells; a
// staircase path pays one cell per row and column entered) up to rounding of a relative
// 1e-13 or so, which the margin covers, so it stays live and the result is its cost.
double leastStaircaseBelow(const Grid& g, double threshold, std::span<const double> rowFloor,
                           std::span<const double> colFloor) {
    const double value = staircasePass(g, threshold * (1 + 1e-9), rowFloor, colFloor);
    return value < threshold ? value : kInf;
}

std::vector<std::pair<int, int>> pathFromMoves(const Grid& g, const std::vector<std::uint8_t>& moves) {
    const int m = g.cols();
    std::vector<std::pair<int, int>> path;
    int i = g.rows() - 1, j = m - 1;
    path.emplace_back(i, j);
    while (i > 0 || j > 0) {
        const std::uint8_t how = moves[moveIndex(i, j, m)];
        if (how != kLeft) --i;
        if (how != kUp) --j;
        path.emplace_back(i, j);
    }
    std::reverse(path.begin(), path.end());
    return path;
}

}  // namespace cbr::dtwkernel
