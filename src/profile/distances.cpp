// ED and DTW between profiles; see distances.h.
//
// Exact sqrt(S)/K. A path with d diagonal steps has K = Lq + Lc - 1 - d cells. Let g(d) be
// the least S over paths with d diagonals; the distance is min_d sqrt(g(d)) / K(d).
//  1. The minimum is attained at a vertex of the lower convex hull of the points (d, g(d)).
//     In K: if K = a K1 + (1 - a) K2 with g(K) >= a g(K1) + (1 - a) g(K2) and r = g(K)/K^2
//     were below both g(K1)/K1^2 and g(K2)/K2^2, then g(K) > r (a K1^2 + (1 - a) K2^2)
//     >= r K^2 (K^2 is convex) = g(K), a contradiction. So are all points on or above a
//     chord between two hull points: no better than the better end.
//  2. Hull vertices are what the penalised programme min over paths of S + lambda d
//     returns (dtw_kernel.h), one O(Lq Lc) pass per lambda; each pass also proves the line
//     S >= value - lambda d for every path, and a pass that finds nothing below a threshold
//     theta proves S >= theta - lambda d.
// With D the best distance found so far, a path with d diagonals improves on it only if
// S < f(d) = (D K(d))^2, a convex function of d; lines and the value bound A(d) of
// bounds.h rule out most d. The search starts from the staircase path (d = 0, lambda =
// infinity) and keeps the hull vertices found in order of d; each gap between two of them,
// and the region beyond the last one, stays open until settled:
//  - a gap is queried Eisner-Severance style at the chord's slope lambda. A minimiser
//    below the chord lies strictly inside the gap and splits it. Nothing below
//    min(chord, max over the gap's open d of f(d) + lambda d) settles it: by 1 no point on
//    or above the chord improves, and every improving path lies below that threshold.
//  - the region beyond is queried at the slope of f's chord over its open range [lo, hi],
//    lambda = D^2 (2 K(0) - lo - hi), threshold f(lo) + lambda lo (the test bounds.cpp
//    prunes a search with). Nothing below it settles the region. A minimiser is a new
//    vertex, wherever it falls: the known ones have S >= f(d) at d outside [lo, hi],
//    where f's chord runs below f.
// The thresholds let every pass but the first drop cells (EAPrunedDTW-style); when the
// staircase path is optimal, as it often is (dividing by K rewards long paths), two passes
// settle everything. On CT-like pairs the passes (2 to 10) add up to about two full
// matrices. Exact up to floating-point rounding: a vertex less than 1e-12 (relative)
// below a chord counts as on it. A programme over (i, j, d) would be exact too, at
// O(Lq Lc min(Lq, Lc)) time.
#include "profile/distances.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <tuple>
#include <vector>

#include "core/error.h"
#include "profile/bounds.h"
#include "profile/dtw_kernel.h"

namespace cbr {
namespace {

using dtwkernel::Grid;
using dtwkernel::PathSummary;

constexpr double kStaircase = std::numeric_limits<double>::infinity();

struct Vertex {
    PathSummary path;
    double lambda, threshold;  // of the pass that found it, rerun for the warping path
};

// Every path with d diagonals has S >= value - lambda * d.
struct Line {
    double lambda, value;
};

double ratioDistance(const PathSummary& p, int longestPath) {
    return std::sqrt(p.cost) / double(longestPath - p.diagonals);
}

class ExactSearch {
public:
    // `staircase`: dtwkernel::leastStaircase(g). Paths are only sought below `below` as well
    // as below the best found: where none is, the staircase comes back.
    ExactSearch(const Grid& g, const ValueBound& bound, const CellFloors& floors, double staircase,
                double below = std::numeric_limits<double>::infinity())
        : g_(g), bound_(bound), floors_(floors), longest_(g.longestPath()) {
        best_ = {{0, staircase}, kStaircase, kStaircase};
        bestDistance_ = std::min(ratioDistance(best_.path, longest_), below);
        hull_.push_back(best_);
        settled_.push_back(false);
    }

    Vertex run() {
        for (;;) {
            std::size_t k = 0;
            int lo = 0, hi = -1;
            for (; k < hull_.size(); ++k) {
                if (settled_[k]) continue;
                std::tie(lo, hi) = openRange(k);
                if (lo <= hi) break;
                settled_[k] = true;
            }
            if (k == hull_.size()) return best_;
            if (k + 1 < hull_.size()) queryGap(k, lo, hi);
            else queryBeyond(lo, hi);
        }
    }

private:
    // f(d): what S must stay below for d diagonals to beat the best distance.
    double target(int d) const {
        const double s = bestDistance_ * double(longest_ - d);
        return s * s;
    }
    bool open(int d) const {
        double floor = bound_.at(d);
        for (const Line& l : lines_) floor = std::max(floor, l.value - l.lambda * d);
        return floor < target(d);
    }
    // The first and last open d after hull_[k] (and before hull_[k + 1]).
    std::pair<int, int> openRange(std::size_t k) const {
        const int from = hull_[k].path.diagonals + 1;
        const int to = k + 1 < hull_.size() ? hull_[k + 1].path.diagonals - 1 : bound_.maxDiagonals;
        int lo = from, hi = to;
        while (lo <= hi && !open(lo)) ++lo;
        while (hi > lo && !open(hi)) --hi;
        return {lo, hi};
    }

    std::optional<Vertex> query(double lambda, double threshold) {
        const auto found = dtwkernel::penalisedMinBelow(g_, lambda, threshold, floors_.row, floors_.col, moves_);
        if (!found) {
            lines_.push_back({lambda, threshold});
            return std::nullopt;
        }
        lines_.push_back({lambda, found->value});
        const Vertex v{found->path, lambda, threshold};
        const double distance = ratioDistance(v.path, longest_);
        if (distance < bestDistance_) {
            best_ = v;
            bestDistance_ = distance;
        }
        return v;
    }

    void queryGap(std::size_t k, int lo, int hi) {
        const PathSummary& few = hull_[k].path;
        const PathSummary& many = hull_[k + 1].path;
        const double lambda = (few.cost - many.cost) / double(many.diagonals - few.diagonals);
        if (!(lambda > 0)) {  // only rounding makes a hull edge flat or rising
            settled_[k] = true;
            return;
        }
        const double chord = many.cost + lambda * many.diagonals;
        const double threshold =
            std::min(chord * (1 - 1e-12), std::max(target(lo) + lambda * lo, target(hi) + lambda * hi));
        const std::optional<Vertex> v = query(lambda, threshold);
        if (v && v->path.diagonals > few.diagonals && v->path.diagonals < many.diagonals) insert(k + 1, *v);
        else settled_[k] = true;
    }

    void queryBeyond(int lo, int hi) {
        const double lambda = bestDistance_ * bestDistance_ * (2.0 * longest_ - lo - hi);
        const std::optional<Vertex> v = query(lambda, target(lo) + lambda * lo);
        const std::size_t at = v ? std::size_t(std::lower_bound(hull_.begin(), hull_.end(), *v, fewerDiagonals) -
                                               hull_.begin())
                                 : hull_.size();
        if (!v || (at < hull_.size() && hull_[at].path.diagonals == v->path.diagonals))
            settled_.back() = true;
        else
            insert(at, *v);
    }

    static bool fewerDiagonals(const Vertex& a, const Vertex& b) { return a.path.diagonals < b.path.diagonals; }

    // A new vertex splits the open item it falls into in two.
    void insert(std::size_t at, const Vertex& v) {
        hull_.insert(hull_.begin() + at, v);
        settled_[at - 1] = false;
        settled_.insert(settled_.begin() + at, false);
    }

    const Grid& g_;
    const ValueBound& bound_;
    const CellFloors& floors_;
    int longest_;
    std::vector<std::uint8_t> moves_;
    std::vector<Line> lines_;
    std::vector<Vertex> hull_;   // ascending diagonals, hull_[0] the staircase
    std::vector<bool> settled_;  // settled_[k]: nothing beats the best between hull_[k] and the next
    Vertex best_;
    double bestDistance_;
};

// Walks the samples of `profile` resampled to `length` samples: sample k sits at
// x = k (n - 1) / (length - 1), kept as an integer part and an exact integer remainder so
// that both end samples come out exact; one sample is the midpoint.
class Resampler {
public:
    Resampler(std::span<const float> profile, std::size_t length)
        : p_(profile), denominator_(length == 1 ? 2 : length - 1), scale_(1.0 / double(denominator_)),
          whole_((p_.size() - 1) / denominator_), part_((p_.size() - 1) % denominator_) {
        if (length == 1) next();  // to the midpoint, (n - 1) / 2
    }
    double value() const {
        const std::size_t next = std::min(p_.size() - 1, i_ + 1);
        return double(p_[i_]) + double(remainder_) * scale_ * (double(p_[next]) - double(p_[i_]));
    }
    void next() {
        i_ += whole_;
        remainder_ += part_;
        if (remainder_ >= denominator_) {
            remainder_ -= denominator_;
            ++i_;
        }
    }

private:
    std::span<const float> p_;
    std::size_t denominator_;
    double scale_;
    std::size_t whole_, part_;  // the step (n - 1) / denominator as quotient and remainder
    std::size_t i_ = 0, remainder_ = 0;
};

}  // namespace

std::vector<float> resampleLinear(std::span<const float> profile, std::size_t length) {
    if (profile.empty() || length == 0) throw Error("resampling needs a non-empty profile and length", "resampleLinear");
    std::vector<float> out(length);
    Resampler r(profile, length);
    for (std::size_t k = 0; k < length; ++k, r.next()) out[k] = float(r.value());
    return out;
}

double edDistance(std::span<const float> query, std::span<const float> candidate, std::size_t commonLength) {
    if (query.empty() || candidate.empty()) throw Error("ED needs two non-empty profiles", "edDistance");
    const std::size_t length = commonLength ? commonLength : query.size();
    Resampler q(query, length), c(candidate, length);
    double sum = 0;
    // Rounded to float as resampleLinear returns the samples, so both give the same distance.
    for (std::size_t k = 0; k < length; ++k, q.next(), c.next())
        sum += dtwkernel::cellCost(float(q.value()), float(c.value()));
    return std::sqrt(sum);
}

StaircasePath dtwStaircase(std::span<const float> query, std::span<const float> candidate,
                           const DtwOptions& options) {
    const Grid g = dtwkernel::makeGrid(query, candidate, options.bandRadius);
    const double cost = dtwkernel::leastStaircase(g);
    return {cost, ratioDistance({0, cost}, g.longestPath())};
}

double dtwDistance(std::span<const float> query, std::span<const float> candidate, const DtwOptions& options,
                   const CellFloors& floors, const StaircasePath& staircase, double below) {
    if (options.objective != DtwObjective::exact) return dtwDistance(query, candidate, options);
    const Grid g = dtwkernel::makeGrid(query, candidate, options.bandRadius);
    const double cost = staircase.cost < kStaircase ? staircase.cost : dtwkernel::leastStaircase(g);
    const Vertex v = ExactSearch(g, valueBound(query, candidate, floors), floors, cost, below).run();
    return ratioDistance(v.path, g.longestPath());
}

DtwResult dtw(std::span<const float> query, std::span<const float> candidate, const DtwOptions& options,
              bool withPath) {
    const Grid g = dtwkernel::makeGrid(query, candidate, options.bandRadius);
    std::vector<std::uint8_t> moves;
    CellFloors floors;
    Vertex v{};
    if (options.objective == DtwObjective::exact) {
        cellFloors(sortProfile(query), sortProfile(candidate), floors);
        v = ExactSearch(g, valueBound(query, candidate, floors), floors, dtwkernel::leastStaircase(g)).run();
    } else {
        v = {dtwkernel::penalisedMinBelow(g, 0, kStaircase, {}, {}, moves)->path, 0, kStaircase};
    }
    DtwResult r{ratioDistance(v.path, g.longestPath()), {}};
    if (withPath) {
        dtwkernel::penalisedMinBelow(g, v.lambda, v.threshold, floors.row, floors.col, moves);
        r.path = dtwkernel::pathFromMoves(g, moves);
    }
    return r;
}

}  // namespace cbr
