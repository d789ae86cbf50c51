// Profile distances and searches: ED resampling on known inputs; exact sqrt(S)/K DTW
// against brute-force path enumeration and a plain (i, j, diagonals) programme; warping
// paths; classic DTW; the lower bounds; the pruned search against the exhaustive one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>

#include "core/error.h"
#include "profile/bounds.h"
#include "profile/distances.h"
#include "profile/dtw_kernel.h"
#include "profile/search.h"
#include "support/synthetic_profiles.h"

using namespace cbr;

namespace {

using Profile = std::vector<float>;
constexpr double kInf = std::numeric_limits<double>::infinity();

double cost(const Profile& q, const Profile& c, int i, int j) {
    const double d = double(q[i]) - double(c[j]);
    return d * d;
}

// Every monotone path, by recursion: min over paths of sqrt(S) / K, and the least S.
void enumeratePaths(const Profile& q, const Profile& c, int i, int j, double s, int k, double& best, double& leastS) {
    s += cost(q, c, i, j);
    ++k;
    const int n = int(q.size()), m = int(c.size());
    if (i == n - 1 && j == m - 1) {
        best = std::min(best, std::sqrt(s) / k);
        leastS = std::min(leastS, s);
        return;
    }
    if (i + 1 < n) enumeratePaths(q, c, i + 1, j, s, k, best, leastS);
    if (j + 1 < m) enumeratePaths(q, c, i, j + 1, s, k, best, leastS);
    if (i + 1 < n && j + 1 < m) enumeratePaths(q, c, i + 1, j + 1, s, k, best, leastS);
}

// Every monotone path: min over paths of S + lambda d (d the diagonal steps).
double leastPenalised(const Profile& q, const Profile& c, double lambda, int i = 0, int j = 0) {
    const int n = int(q.size()), m = int(c.size());
    const double here = cost(q, c, i, j);
    if (i == n - 1 && j == m - 1) return here;
    double best = kInf;
    if (i + 1 < n) best = std::min(best, leastPenalised(q, c, lambda, i + 1, j));
    if (j + 1 < m) best = std::min(best, leastPenalised(q, c, lambda, i, j + 1));
    if (i + 1 < n && j + 1 < m) best = std::min(best, lambda + leastPenalised(q, c, lambda, i + 1, j + 1));
    return here + best;
}

// The band as distances.h defines it, written out plainly: per row, the first and last
// column.
std::pair<std::vector<int>, std::vector<int>> bandOf(int n, int m, int radius) {
    std::vector<int> lo(n, 0), hi(n, m - 1);
    if (radius < 0 || n == 1) return {lo, hi};
    const double slope = double(m - 1) / double(n - 1);
    for (int r = 0; r < n; ++r) {
        lo[r] = std::max(0, int(std::floor(r * slope - radius)));
        hi[r] = std::min(m - 1, int(std::ceil(r * slope + radius)));
    }
    for (int r = 0; r + 1 < n; ++r) lo[r + 1] = std::min(lo[r + 1], hi[r]);
    return {lo, hi};
}

bool inBand(int n, int m, int radius, int i, int j) {
    const auto [lo, hi] = bandOf(n, m, radius);
    return j >= lo[i] && j <= hi[i];
}

// Min over the band's monotone paths of S + lambda d, one cell after another.
double plainPenalised(const Profile& q, const Profile& c, double lambda, int radius) {
    const int n = int(q.size()), m = int(c.size());
    const auto [lo, hi] = bandOf(n, m, radius);
    std::vector<double> s(std::size_t(n) * m, kInf);
    for (int i = 0; i < n; ++i)
        for (int j = lo[i]; j <= hi[i]; ++j) {
            double prev = i == 0 && j == 0 ? 0 : kInf;
            if (i > 0) prev = std::min(prev, s[(i - 1) * m + j]);
            if (j > 0) prev = std::min(prev, s[i * m + j - 1]);
            if (i > 0 && j > 0) prev = std::min(prev, s[(i - 1) * m + j - 1] + lambda);
            s[i * m + j] = prev + cost(q, c, i, j);
        }
    return s.back();
}

// least[i][j][d]: the least S over paths from (0,0) to (i,j) with d diagonal steps.
double referenceDtw(const Profile& q, const Profile& c, int radius = -1) {
    const int n = int(q.size()), m = int(c.size()), dn = std::min(n, m);
    std::vector<double> least(std::size_t(n) * m * dn, kInf);
    auto at = [&](int i, int j, int d) -> double& { return least[(std::size_t(i) * m + j) * dn + d]; };
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < m; ++j) {
            if (!inBand(n, m, radius, i, j)) continue;
            for (int d = 0; d < dn; ++d) {
                double prev = i == 0 && j == 0 && d == 0 ? 0 : kInf;
                if (i > 0) prev = std::min(prev, at(i - 1, j, d));
                if (j > 0) prev = std::min(prev, at(i, j - 1, d));
                if (i > 0 && j > 0 && d > 0) prev = std::min(prev, at(i - 1, j - 1, d - 1));
                at(i, j, d) = prev + cost(q, c, i, j);
            }
        }
    double best = kInf;
    for (int d = 0; d < dn; ++d) best = std::min(best, std::sqrt(at(n - 1, m - 1, d)) / double(n + m - 1 - d));
    return best;
}

// Plain classic DTW: the least S.
double referenceLeastCost(const Profile& q, const Profile& c) {
    const int n = int(q.size()), m = int(c.size());
    std::vector<double> s(std::size_t(n) * m);
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < m; ++j) {
            double prev = i == 0 && j == 0 ? 0 : kInf;
            if (i > 0) prev = std::min(prev, s[(i - 1) * m + j]);
            if (j > 0) prev = std::min(prev, s[i * m + j - 1]);
            if (i > 0 && j > 0) prev = std::min(prev, s[(i - 1) * m + j - 1]);
            s[i * m + j] = prev + cost(q, c, i, j);
        }
    return s.back();
}

Profile randomProfile(std::mt19937& rng, int length, float scale = 100) {
    std::uniform_real_distribution<float> u(-scale, scale);
    Profile p(length);
    for (float& v : p) v = u(rng);
    return p;
}

// Piecewise constant, few levels: many equal costs and ties.
Profile levelProfile(std::mt19937& rng, int length) {
    Profile p(length);
    std::uniform_int_distribution<int> level(0, 3), run(1, 4);
    for (int i = 0; i < length;) {
        const float v = float(level(rng)) * 10;
        for (int r = run(rng); r > 0 && i < length; --r) p[i++] = v;
    }
    return p;
}

std::vector<Profile> ctProfiles(std::size_t count, std::uint64_t seed, std::size_t minLength, std::size_t maxLength) {
    SyntheticProfileParams params;
    params.minLength = minLength;
    params.maxLength = maxLength;
    return syntheticCtProfiles(count, seed, params);
}

void expectNearRel(double actual, double expected, double rel, const std::string& what) {
    EXPECT_NEAR(actual, expected, rel * std::max(1.0, std::abs(expected))) << what;
}

// Boundary, continuity and monotonicity; returns sqrt(S) / K along the path.
double checkPath(const Profile& q, const Profile& c, const std::vector<std::pair<int, int>>& path, int radius = -1) {
    EXPECT_FALSE(path.empty());
    if (path.empty()) return kInf;
    EXPECT_EQ(path.front(), std::make_pair(0, 0));
    EXPECT_EQ(path.back(), std::make_pair(int(q.size()) - 1, int(c.size()) - 1));
    double s = 0;
    for (std::size_t k = 0; k < path.size(); ++k) {
        const auto [i, j] = path[k];
        EXPECT_TRUE(inBand(int(q.size()), int(c.size()), radius, i, j)) << "cell " << i << "," << j;
        if (k > 0) {
            const int di = i - path[k - 1].first, dj = j - path[k - 1].second;
            EXPECT_TRUE((di == 1 && dj == 0) || (di == 0 && dj == 1) || (di == 1 && dj == 1)) << "step " << k;
        }
        s += cost(q, c, i, j);
    }
    return std::sqrt(s) / double(path.size());
}

}  // namespace

TEST(ProfileResampling, KnownInputs) {
    const Profile ramp{0, 10};
    EXPECT_EQ(resampleLinear(ramp, 3), (Profile{0, 5, 10}));
    EXPECT_EQ(resampleLinear(ramp, 5), (Profile{0, 2.5f, 5, 7.5f, 10}));
    const Profile four{0, 1, 2, 3};
    EXPECT_EQ(resampleLinear(four, 2), (Profile{0, 3}));
    EXPECT_EQ(resampleLinear(four, 7), (Profile{0, 0.5f, 1, 1.5f, 2, 2.5f, 3}));
    EXPECT_EQ(resampleLinear(four, 1), (Profile{1.5f}));   // the midpoint
    EXPECT_EQ(resampleLinear(Profile{7}, 3), (Profile{7, 7, 7}));
    const Profile steps{4, -2, 9, 1, 1};
    EXPECT_EQ(resampleLinear(steps, steps.size()), steps);  // identity keeps the samples
    EXPECT_THROW(resampleLinear(Profile{}, 3), Error);
    EXPECT_THROW(resampleLinear(four, 0), Error);
}

TEST(ProfileEd, ResamplesToTheQueryOrAGivenLength) {
    // c resampled to the query's 3 samples: 3, 3.5, 4.
    EXPECT_DOUBLE_EQ(edDistance(Profile{0, 0, 0}, Profile{3, 4}), std::sqrt(9 + 12.25 + 16));
    // Both to 3: q 0, 1, 2 against 1, 1, 1.
    EXPECT_DOUBLE_EQ(edDistance(Profile{0, 2}, Profile{1, 1, 1}, 3), std::sqrt(2.0));
    EXPECT_DOUBLE_EQ(edDistance(Profile{0, 2}, Profile{1, 1, 1}), std::sqrt(2.0));  // query length 2: 0,2 vs 1,1
    EXPECT_DOUBLE_EQ(edDistance(Profile{5, 6, 7}, Profile{5, 6, 7}), 0.0);
    EXPECT_THROW(edDistance(Profile{}, Profile{1}), Error);
}

TEST(ProfileDtw, ExactMatchesEveryPathOnTinyProfiles) {
    std::mt19937 rng(1);
    for (int trial = 0; trial < 400; ++trial) {
        const int n = 1 + trial % 6, m = 1 + (trial / 6) % 6;
        const Profile q = trial % 3 ? randomProfile(rng, n) : levelProfile(rng, n);
        const Profile c = trial % 3 ? randomProfile(rng, m) : levelProfile(rng, m);
        double best = kInf, leastS = kInf;
        enumeratePaths(q, c, 0, 0, 0, 0, best, leastS);
        const DtwResult r = dtw(q, c, {}, true);
        expectNearRel(r.distance, best, 1e-12, "trial " + std::to_string(trial));
        expectNearRel(checkPath(q, c, r.path), r.distance, 1e-12, "path of trial " + std::to_string(trial));
        const DtwResult classic = dtw(q, c, {DtwObjective::classic}, true);
        double s = 0;
        for (const auto& [i, j] : classic.path) s += cost(q, c, i, j);
        expectNearRel(s, leastS, 1e-12, "classic trial " + std::to_string(trial));
        expectNearRel(checkPath(q, c, classic.path), classic.distance, 1e-12, "classic path");
        EXPECT_GE(classic.distance, r.distance * (1 - 1e-12));
    }
}

TEST(ProfileDtw, PenalisedProgrammeMatchesEveryPath) {
    std::mt19937 rng(3);
    std::vector<std::uint8_t> moves;
    for (int trial = 0; trial < 300; ++trial) {
        const Profile q = randomProfile(rng, 1 + trial % 7), c = randomProfile(rng, 1 + (trial / 7) % 7);
        const double lambda = trial % 5 == 0 ? kInf : std::uniform_real_distribution<double>(0, 5000)(rng);
        const double least = leastPenalised(q, c, lambda);
        CellFloors floors;
        cellFloors(sortProfile(q), sortProfile(c), floors);
        const dtwkernel::Grid g = dtwkernel::makeGrid(q, c, -1);
        for (double threshold : {kInf, least * 1.01 + 1, least, least * 0.99}) {
            const std::string what = "trial " + std::to_string(trial) + " threshold " + std::to_string(threshold);
            const auto found = dtwkernel::penalisedMinBelow(g, lambda, threshold, floors.row, floors.col, moves);
            // Single precision: proven only when true, and always beyond its margin.
            const bool exceeds = dtwkernel::penalisedMinExceeds(g, lambda, threshold, floors.row, floors.col);
            if (exceeds) {
                EXPECT_FALSE(found.has_value()) << what;
            }
            const double margin = dtwkernel::exceedsMargin(g);
            if (threshold * margin * margin <= least) {
                EXPECT_TRUE(exceeds) << what;
            }
            if (threshold > least * (1 + 1e-12)) {
                ASSERT_TRUE(found.has_value()) << what;
                expectNearRel(found->value, least, 1e-12, what);
                const auto path = dtwkernel::pathFromMoves(g, moves);
                checkPath(q, c, path);
                const int diagonals = int(q.size() + c.size() - 1 - path.size());
                EXPECT_EQ(found->path.diagonals, diagonals) << what;
                if (lambda < kInf) expectNearRel(found->path.cost + lambda * diagonals, least, 1e-12, what);
            } else if (threshold < least * (1 - 1e-12)) {
                EXPECT_FALSE(found.has_value()) << what;
            }
        }
    }
}

TEST(ProfileDtw, PenalisedProgrammeMatchesPlainProgrammeOnLongProfiles) {
    // The kernel computes rows four at a time: lengths that leave every remainder of rows
    // to the last strip, a band or none, with and without floors, and thresholds just
    // either side of the minimum.
    std::mt19937 rng(21);
    const std::vector<Profile> ct = ctProfiles(24, 22, 20, 300);
    std::vector<std::uint8_t> moves;
    for (int trial = 0; trial < 40; ++trial) {
        const Profile q = trial % 3 == 0 ? randomProfile(rng, 1 + trial * 5) : ct[trial % ct.size()];
        const Profile c = trial % 3 == 1 ? levelProfile(rng, 2 + trial * 3) : ct[(trial * 7 + 1) % ct.size()];
        CellFloors floors;
        cellFloors(sortProfile(q), sortProfile(c), floors);
        for (int radius : {-1, 0, 4, 25}) {
            const dtwkernel::Grid g = dtwkernel::makeGrid(q, c, radius);
            for (double lambda : {0.0, 300.0 * trial, kInf}) {
                const double least = plainPenalised(q, c, lambda, radius);
                const std::string what = "trial " + std::to_string(trial) + " radius " + std::to_string(radius) +
                                         " lambda " + std::to_string(lambda);
                const auto full = dtwkernel::penalisedMinBelow(g, lambda, kInf, {}, {}, moves);
                ASSERT_TRUE(full.has_value()) << what;
                expectNearRel(full->value, least, 1e-12, what);
                const auto path = dtwkernel::pathFromMoves(g, moves);
                checkPath(q, c, path, radius);
                EXPECT_EQ(full->path.diagonals, int(q.size() + c.size() - 1 - path.size())) << what;
                if (lambda < kInf) expectNearRel(full->path.cost + lambda * full->path.diagonals, least, 1e-12, what);
                if (lambda == kInf) {
                    EXPECT_EQ(full->path.diagonals, 0) << what;
                    EXPECT_EQ(dtwkernel::leastStaircase(g), full->path.cost) << what;  // to the bit
                }
                for (const bool withFloors : {false, true}) {
                    const std::span<const double> rows = withFloors ? floors.row : std::span<const double>{};
                    const std::span<const double> cols = withFloors ? floors.col : std::span<const double>{};
                    const double above = least * (1 + 1e-9) + 1e-9, below = least * (1 - 1e-9);
                    const double margin = dtwkernel::exceedsMargin(g), farBelow = least / (margin * margin);
                    const auto found = dtwkernel::penalisedMinBelow(g, lambda, above, rows, cols, moves);
                    ASSERT_TRUE(found.has_value()) << what;
                    expectNearRel(found->value, least, 1e-12, what);
                    checkPath(q, c, dtwkernel::pathFromMoves(g, moves), radius);
                    EXPECT_FALSE(dtwkernel::penalisedMinExceeds(g, lambda, above, rows, cols)) << what;
                    if (least > 0) {
                        EXPECT_FALSE(dtwkernel::penalisedMinBelow(g, lambda, below, rows, cols, moves)) << what;
                        EXPECT_TRUE(dtwkernel::penalisedMinExceeds(g, lambda, farBelow, rows, cols)) << what;
                    }
                }
            }
        }
    }
}

TEST(ProfileDtw, SinglePrecisionAbandoningIsSound) {
    // Values in the thousands a fraction apart, so that float costs and sums round at
    // every cell, near copies, long paths, bands, floors or none: the single-precision test
    // never claims that no path is below a threshold above the double minimum, and always
    // does once the threshold is beyond its margin.
    std::mt19937 rng(51);
    const std::vector<Profile> ct = ctProfiles(12, 52, 150, 420);
    for (int trial = 0; trial < 48; ++trial) {
        const float offset = 1000.0f * float(trial % 5), spread = trial % 3 == 0 ? 0.01f : trial % 3 == 1 ? 1.0f : 30.0f;
        std::uniform_real_distribution<float> noise(-spread, spread);
        Profile q = ct[trial % ct.size()];
        Profile c = resampleLinear(q, std::max<std::size_t>(1, q.size() * (7 + trial % 6) / 9));
        for (float& v : q) v += offset;
        for (float& v : c) v += offset + noise(rng);
        if (trial % 8 == 7) c.resize(1);
        CellFloors floors;
        cellFloors(sortProfile(q), sortProfile(c), floors);
        for (int radius : {-1, 6}) {
            const dtwkernel::Grid g = dtwkernel::makeGrid(q, c, radius);
            const double margin = dtwkernel::exceedsMargin(g);
            for (double lambda : {0.0, double(spread) * spread * (1 + trial), kInf}) {
                const double least = plainPenalised(q, c, lambda, radius);
                for (const bool withFloors : {false, true}) {
                    const std::span<const double> rows = withFloors ? floors.row : std::span<const double>{};
                    const std::span<const double> cols = withFloors ? floors.col : std::span<const double>{};
                    const std::string what = "trial " + std::to_string(trial) + " radius " + std::to_string(radius) +
                                             " lambda " + std::to_string(lambda) + " floors " + std::to_string(withFloors);
                    for (double f : {1.0, 1 + 1e-7, 1 + 1e-5, 1 + 1e-3})
                        EXPECT_FALSE(dtwkernel::penalisedMinExceeds(g, lambda, least * f * (1 + 1e-12) + 1e-30, rows, cols))
                            << what << " factor " << f;
                    if (least > 0) {
                        EXPECT_TRUE(dtwkernel::penalisedMinExceeds(g, lambda, least / (margin * margin), rows, cols)) << what;
                    }
                }
            }
        }
    }
}

TEST(ProfileDtw, ExactMatchesReferenceOnRandomProfiles) {
    std::mt19937 rng(2);
    for (int trial = 0; trial < 60; ++trial) {
        std::uniform_int_distribution<int> len(2, 60);
        const Profile q = randomProfile(rng, len(rng)), c = trial % 2 ? randomProfile(rng, len(rng), 10) : levelProfile(rng, len(rng));
        const DtwResult r = dtw(q, c, {}, true);
        expectNearRel(r.distance, referenceDtw(q, c), 1e-10, "trial " + std::to_string(trial));
        expectNearRel(checkPath(q, c, r.path), r.distance, 1e-12, "path");
        expectNearRel(dtwDistance(c, q), r.distance, 1e-10, "symmetry");
    }
}

TEST(ProfileDtw, ExactMatchesReferenceOnCtLikeProfiles) {
    const std::vector<Profile> short_ = ctProfiles(40, 3, 50, 150);
    for (std::size_t k = 0; k + 1 < short_.size(); k += 2) {
        const DtwResult r = dtw(short_[k], short_[k + 1], {}, true);
        expectNearRel(r.distance, referenceDtw(short_[k], short_[k + 1]), 1e-10, "pair " + std::to_string(k));
        expectNearRel(checkPath(short_[k], short_[k + 1], r.path), r.distance, 1e-12, "path");
    }
    const std::vector<Profile> long_ = ctProfiles(6, 4, 200, 400);
    for (std::size_t k = 0; k + 1 < long_.size(); k += 2)
        expectNearRel(dtwDistance(long_[k], long_[k + 1]), referenceDtw(long_[k], long_[k + 1]), 1e-10,
                      "long pair " + std::to_string(k));
}

TEST(ProfileDtw, ExactMatchesReferenceOnNearNeighbours) {
    // Perturbed copies of one anatomy: the flat part of sqrt(S)/K that needs most passes.
    SyntheticProfileParams params;
    params.minLength = 60;
    params.maxLength = 160;
    params.anatomies = 1;
    params.randomShare = 0;
    const std::vector<Profile> p = syntheticCtProfiles(16, 5, params);
    for (std::size_t k = 0; k + 1 < p.size(); k += 2) {
        const DtwResult r = dtw(p[k], p[k + 1], {}, true);
        expectNearRel(r.distance, referenceDtw(p[k], p[k + 1]), 1e-10, "pair " + std::to_string(k));
        expectNearRel(checkPath(p[k], p[k + 1], r.path), r.distance, 1e-12, "path");
    }
}

TEST(ProfileDtw, IdenticalAndSingleSampleProfiles) {
    const Profile p{-100, -100, 50, 60, 700, 50, -100};
    EXPECT_EQ(dtwDistance(p, p), 0.0);
    EXPECT_EQ(dtwDistance(Profile{3}, Profile{3}), 0.0);
    // One sample against three: every path is the whole column.
    EXPECT_DOUBLE_EQ(dtwDistance(Profile{0}, Profile{1, 2, 3}), std::sqrt(14.0) / 3);
    EXPECT_THROW(dtwDistance(Profile{}, p), Error);
}

TEST(ProfileDtw, ClassicCostIsLeastAndNeverBelowExact) {
    const std::vector<Profile> p = ctProfiles(30, 6, 50, 200);
    int disagree = 0;
    for (std::size_t k = 0; k + 1 < p.size(); k += 2) {
        const DtwResult classic = dtw(p[k], p[k + 1], {DtwObjective::classic}, true);
        double s = 0;
        for (const auto& [i, j] : classic.path) s += cost(p[k], p[k + 1], i, j);
        expectNearRel(s, referenceLeastCost(p[k], p[k + 1]), 1e-12, "least cost");
        expectNearRel(checkPath(p[k], p[k + 1], classic.path), classic.distance, 1e-12, "classic path");
        const double exact = dtwDistance(p[k], p[k + 1]);
        EXPECT_GE(classic.distance, exact * (1 - 1e-12));
        disagree += classic.distance > exact * (1 + 1e-9);
    }
    // Dividing by K rewards long paths, which classic DTW ignores: they nearly always differ.
    EXPECT_GT(disagree, 10);
}

TEST(ProfileDtw, BandMatchesBandedReference) {
    std::mt19937 rng(7);
    const std::vector<Profile> ct = ctProfiles(20, 8, 40, 120);
    for (int trial = 0; trial < 30; ++trial) {
        const Profile& q = trial % 2 ? ct[trial % 20] : randomProfile(rng, 5 + trial);
        const Profile& c = trial % 2 ? ct[(trial + 7) % 20] : randomProfile(rng, 3 + 2 * trial);
        for (int radius : {0, 2, 5, 20}) {
            const DtwOptions banded{DtwObjective::exact, radius};
            const DtwResult r = dtw(q, c, banded, true);
            const std::string what = "trial " + std::to_string(trial) + " radius " + std::to_string(radius);
            expectNearRel(r.distance, referenceDtw(q, c, radius), 1e-10, what);
            expectNearRel(checkPath(q, c, r.path, radius), r.distance, 1e-12, what);
            EXPECT_GE(r.distance, dtwDistance(q, c) * (1 - 1e-12)) << what;  // a band only removes paths
        }
        const DtwOptions wide{DtwObjective::exact, int(std::max(q.size(), c.size()))};
        expectNearRel(dtwDistance(q, c, wide), dtwDistance(q, c), 1e-12, "wide band");
    }
}

TEST(ProfileBounds, BoundsNeverExceedTheDistance) {
    std::mt19937 rng(9);
    std::vector<Profile> p = ctProfiles(60, 10, 20, 200);
    for (int k = 0; k < 20; ++k) p.push_back(k % 2 ? randomProfile(rng, 1 + k) : levelProfile(rng, 1 + 3 * k));
    std::vector<float> all;
    for (const Profile& x : p) all.insert(all.end(), x.begin(), x.end());
    const ValueBinning binning = ValueBinning::spanning(all, 128);
    for (std::size_t k = 0; k + 1 < p.size(); ++k) {
        const Profile& q = p[k];
        const Profile& c = p[(k * 7 + 3) % p.size()];
        const double d = dtwDistance(q, c);
        CellFloors floors;
        cellFloors(sortProfile(q), sortProfile(c), floors);
        const std::string what = "pair " + std::to_string(k);
        EXPECT_LE(leastDistance(valueBound(q, c, floors)), d * (1 + 1e-12)) << what;
        const double coarse = leastDistance(valueBound(q, c, valueHistogram(q, binning), valueHistogram(c, binning)));
        EXPECT_LE(coarse, d * (1 + 1e-12)) << what;
        // Proven only when true; never for a tau at or above the distance.
        for (double f : {0.0, 0.5, 0.9, 0.99, 0.999999, 1.0, 1.000001, 1.5}) {
            const bool exceeds = dtwExceeds(q, c, floors, d * f, {});
            if (f >= 1) {
                EXPECT_FALSE(exceeds) << what << " tau factor " << f;
            }
            if (exceeds) {
                EXPECT_GT(d, d * f) << what;
            }
        }
        EXPECT_TRUE(d == 0 || dtwExceeds(q, c, floors, 0.5 * d, {}) || leastDistance(valueBound(q, c, floors)) < 0.5 * d)
            << what;
    }
}

// Stretched and noisy copies, the way an oblique line samples the tissues of an
// axis-aligned KB ray over a longer or shorter length.
std::vector<Profile> obliqueLike(const std::vector<Profile>& from, std::uint64_t seed) {
    std::mt19937 rng{std::uint32_t(seed)};
    std::uniform_real_distribution<double> stretch(0.6, 1.7);
    std::normal_distribution<float> noise(0, 15);
    std::vector<Profile> out;
    for (const Profile& p : from) {
        Profile q = resampleLinear(p, std::max<std::size_t>(2, std::size_t(double(p.size()) * stretch(rng))));
        for (float& v : q) v += noise(rng);
        out.push_back(q);
    }
    return out;
}

TEST(ProfileBounds, StaircaseIsAnUpperBoundToTheBit) {
    std::mt19937 rng(21);
    std::vector<Profile> p = ctProfiles(40, 22, 20, 260);
    const std::vector<Profile> oblique = obliqueLike(p, 23);
    p.insert(p.end(), oblique.begin(), oblique.end());
    for (int k = 0; k < 16; ++k) p.push_back(k % 2 ? randomProfile(rng, 1 + k) : levelProfile(rng, 1 + 3 * k));
    for (int radius : {-1, 8}) {
        const DtwOptions options{DtwObjective::exact, radius};
        for (std::size_t k = 0; k < p.size(); ++k) {
            const Profile& q = p[k];
            const Profile& c = p[(k * 11 + 5) % p.size()];
            const std::string what = "pair " + std::to_string(k) + " radius " + std::to_string(radius);
            const double d = dtwDistance(q, c, options);
            const StaircasePath staircase = dtwStaircase(q, c, options);
            EXPECT_GE(staircase.distance, d) << what;
            CellFloors floors;
            cellFloors(sortProfile(q), sortProfile(c), floors);
            EXPECT_EQ(dtwDistance(q, c, options, floors, staircase), d) << what;
            EXPECT_EQ(dtwDistance(q, c, options, floors, {kInf, kInf}), d) << what;
            // Capped: exact below the cap, at least the cap otherwise.
            for (double f : {0.5, 0.999999, 1.0, 1.000001, 2.0}) {
                const double below = d * f, capped = dtwDistance(q, c, options, floors, staircase, below);
                if (d < below) EXPECT_EQ(capped, d) << what << " cap factor " << f;
                else EXPECT_GE(capped, below) << what << " cap factor " << f;
            }
            // Exactly the staircase path below tau, nothing at or above it.
            for (double f : {0.5, 0.99, 0.999999, 1.0, 1.000001, 1.01, 2.0}) {
                const StaircasePath below = staircaseBelow(q, c, floors, staircase.distance * f, options);
                if (below.distance < kInf) {
                    EXPECT_EQ(below.cost, staircase.cost) << what << " tau factor " << f;
                    EXPECT_EQ(below.distance, staircase.distance) << what << " tau factor " << f;
                    EXPECT_LE(below.distance, staircase.distance * f * (1 + 1e-12)) << what << " tau factor " << f;
                } else {
                    EXPECT_LE(f, 1.0) << what << " lost below tau factor " << f;
                }
            }
            EXPECT_EQ(staircaseBelow(q, c, floors, kInf, options).cost, staircase.cost) << what;
        }
    }
}

TEST(ProfileBounds, FloorsAreTheRowAndColumnMinima) {
    std::mt19937 rng(11);
    for (int trial = 0; trial < 20; ++trial) {
        const Profile q = trial % 2 ? randomProfile(rng, 1 + trial) : levelProfile(rng, 2 + trial);
        const Profile c = randomProfile(rng, 1 + (trial * 5) % 17);
        CellFloors floors;
        cellFloors(sortProfile(q), sortProfile(c), floors);
        for (std::size_t i = 0; i < q.size(); ++i) {
            double least = kInf;
            for (std::size_t j = 0; j < c.size(); ++j) least = std::min(least, cost(q, c, int(i), int(j)));
            EXPECT_EQ(floors.row[i], least);
        }
        for (std::size_t j = 0; j < c.size(); ++j) {
            double least = kInf;
            for (std::size_t i = 0; i < q.size(); ++i) least = std::min(least, cost(q, c, int(i), int(j)));
            EXPECT_EQ(floors.col[j], least);
        }
    }
}

namespace {

ProfileStore storeOf(const std::vector<Profile>& profiles) {
    ProfileStore s;
    for (const Profile& p : profiles) s.add(p);
    return s;
}

}  // namespace

TEST(ProfileSearch, StoreKeepsProfilesBackToBack) {
    ProfileStore s;
    EXPECT_EQ(s.add(Profile{1, 2, 3}), 0u);
    EXPECT_EQ(s.add(Profile{4}), 1u);
    EXPECT_EQ(s.size(), 2u);
    EXPECT_EQ(std::vector<float>(s[0].begin(), s[0].end()), (Profile{1, 2, 3}));
    EXPECT_EQ(std::vector<float>(s[1].begin(), s[1].end()), (Profile{4}));
    EXPECT_THROW(s.add(Profile{}), Error);
}

TEST(ProfileSearch, PrunedEqualsExhaustive) {
    std::vector<Profile> kb = ctProfiles(240, 12, 50, 200);
    // Duplicates tie exactly: ties go to the smaller id.
    kb.push_back(kb[17]);
    kb.push_back(kb[3]);
    kb.insert(kb.begin() + 5, kb[100]);
    const ProfileStore store = storeOf(kb);
    const std::vector<Profile> queries = ctProfiles(8, 13, 50, 200);
    std::vector<Profile> all = queries;
    all.push_back(kb[17]);  // a query with exact matches in the KB
    all.push_back(kb[100]);
    for (int threads : {1, 2}) {
        const ExhaustiveSearch exhaustive(store, {}, threads);
        const PrunedDtwSearch pruned(store, {}, threads);
        for (std::size_t qi = 0; qi < all.size(); ++qi) {
            // The query's own "volume": a block of 20 ids kept out.
            const std::size_t volume = qi * 20;
            const IdFilter otherVolumes = [&](std::size_t id) { return id < volume || id >= volume + 20; };
            for (std::size_t k : {std::size_t(1), std::size_t(5), std::size_t(12)}) {
                for (const IdFilter& filter : {IdFilter{}, otherVolumes}) {
                    PruneStats stats;
                    const std::vector<Neighbour> expected = exhaustive.searchKnn(all[qi], k, filter);
                    const std::vector<Neighbour> got = pruned.search(all[qi], k, filter, &stats);
                    ASSERT_EQ(got, expected) << "query " << qi << " k " << k << " threads " << threads;
                    EXPECT_EQ(stats.valueBound + stats.abandoned + stats.computed, stats.allowed);
                    EXPECT_LT(stats.computed, stats.allowed / 2) << "the bounds should prune";
                }
            }
        }
    }
}

TEST(ProfileSearch, TiesAndSmallCollections) {
    const std::vector<Profile> kb{{1, 2, 3}, {1, 2, 3}, {5, 5}, {1, 2, 3}, {0}};
    const ProfileStore store = storeOf(kb);
    const ExhaustiveSearch exhaustive(store, {});
    const PrunedDtwSearch pruned(store, {}, 2);
    const Profile q{1, 2, 3};
    const std::vector<Neighbour> top = pruned.searchKnn(q, 3);
    ASSERT_EQ(top.size(), 3u);
    EXPECT_EQ(top[0], (Neighbour{0, 0.0}));
    EXPECT_EQ(top[1], (Neighbour{1, 0.0}));
    EXPECT_EQ(top[2], (Neighbour{3, 0.0}));
    EXPECT_EQ(pruned.searchKnn(q, 10), exhaustive.searchKnn(q, 10));  // k beyond the collection
    EXPECT_EQ(pruned.searchKnn(q, 10).size(), kb.size());
    EXPECT_TRUE(pruned.searchKnn(q, 0).empty());
    const IdFilter none = [](std::size_t) { return false; };
    EXPECT_TRUE(pruned.searchKnn(q, 3, none).empty());
    EXPECT_EQ(pruned.searchKnn(q, 2, [](std::size_t id) { return id % 2 == 1; }), (std::vector<Neighbour>{{1, 0.0}, {3, 0.0}}));
    EXPECT_THROW(pruned.searchKnn(Profile{}, 1), Error);
    EXPECT_THROW(PrunedDtwSearch(store, {DtwObjective::classic}), Error);
}

TEST(ProfileSearch, PrunedEqualsExhaustiveOnMixedLengths) {
    // Profiles from one sample to a few hundred, exact duplicates, k beyond the allowed
    // candidates, filters, a band: every strip remainder of the kernel in one search.
    std::mt19937 rng(31);
    std::vector<Profile> kb = ctProfiles(90, 32, 100, 420);
    for (int length = 1; length <= 13; ++length) kb.push_back(length % 2 ? randomProfile(rng, length) : levelProfile(rng, length));
    kb.push_back(kb[40]);
    kb.push_back(kb[95]);
    const ProfileStore store = storeOf(kb);
    std::vector<Profile> queries = ctProfiles(4, 33, 100, 420);
    for (int length : {1, 2, 3, 5, 8}) queries.push_back(randomProfile(rng, length));
    queries.push_back(kb[40]);
    const IdFilter even = [](std::size_t id) { return id % 2 == 0; };
    for (int radius : {-1, 10}) {
        const DtwOptions options{DtwObjective::exact, radius};
        const ExhaustiveSearch exhaustive(store, {ProfileMetric::dtw, options, 0}, 2);
        const PrunedDtwSearch pruned(store, options, 2);
        for (std::size_t qi = 0; qi < queries.size(); ++qi)
            for (std::size_t k : {std::size_t(1), std::size_t(4), kb.size() + 3})
                for (const IdFilter& filter : {IdFilter{}, even})
                    ASSERT_EQ(pruned.searchKnn(queries[qi], k, filter), exhaustive.searchKnn(queries[qi], k, filter))
                        << "query " << qi << " k " << k << " radius " << radius;
    }
}

TEST(ProfileSearch, PrunedEqualsExhaustiveOnObliqueLikeQueries) {
    // Queries with no close neighbour in the KB, where tau falls slowly and most candidates
    // reach the staircase round; k as a query keeps (10) and beyond.
    std::vector<Profile> kb = ctProfiles(300, 41, 60, 320);
    kb.push_back(kb[7]);
    const ProfileStore store = storeOf(kb);
    std::vector<Profile> queries = obliqueLike(ctProfiles(10, 42, 60, 320), 43);
    const std::vector<Profile> stretchedKb = obliqueLike({kb[7], kb[150]}, 44);
    queries.insert(queries.end(), stretchedKb.begin(), stretchedKb.end());
    std::size_t staircaseRounds = 0, exactRounds = 0;
    for (int radius : {-1, 20}) {
        const DtwOptions options{DtwObjective::exact, radius};
        for (int threads : {1, 2}) {
            const ExhaustiveSearch exhaustive(store, {ProfileMetric::dtw, options, 0}, threads);
            const PrunedDtwSearch pruned(store, options, threads);
            for (std::size_t qi = 0; qi < queries.size(); ++qi)
                for (std::size_t k : {std::size_t(1), std::size_t(10), std::size_t(40)}) {
                    PruneStats stats;
                    ASSERT_EQ(pruned.search(queries[qi], k, {}, &stats), exhaustive.searchKnn(queries[qi], k))
                        << "query " << qi << " k " << k << " radius " << radius << " threads " << threads;
                    EXPECT_EQ(stats.valueBound + stats.abandoned + stats.computed, stats.allowed);
                    EXPECT_GE(stats.computed, std::min(k, kb.size()));
                    if (stats.staircases > 0) {  // the first candidate, and some of the staircase round's
                        EXPECT_LE(stats.computed, stats.staircases + 1);
                    }
                    ++(stats.staircases > 0 ? staircaseRounds : exactRounds);
                }
        }
    }
    EXPECT_GT(staircaseRounds, 0u);  // both kinds of scan ran
    EXPECT_GT(exactRounds, 0u);
}

TEST(ProfileSearch, PrunedEqualsExhaustiveOnNearTies) {
    // Forty copies of each profile a few ulps apart around a thousand or more: the
    // candidates' distances differ by less than single precision resolves, right at tau,
    // where only the abandoning test's margin keeps one of the k nearest from being pruned.
    std::mt19937 rng(61);
    std::vector<Profile> kb;
    for (Profile p : ctProfiles(6, 62, 80, 240)) {
        for (float& v : p) v += 2000;
        for (int copy = 0; copy < 40; ++copy) {
            Profile c = p;
            for (float& v : c)
                for (int s = int(rng() % 4); s > 0; --s) v = std::nextafter(v, rng() % 2 ? 1e9f : -1e9f);
            kb.push_back(c);
        }
    }
    const ProfileStore store = storeOf(kb);
    std::vector<Profile> queries{kb[3], kb[85], kb[200]};
    const std::vector<Profile> oblique = obliqueLike({kb[10], kb[130]}, 63);
    queries.insert(queries.end(), oblique.begin(), oblique.end());
    const ExhaustiveSearch exhaustive(store, {}, 2);
    for (std::size_t qi = 0; qi < queries.size(); ++qi) {
        const std::vector<Neighbour> all = exhaustive.searchKnn(queries[qi], kb.size());
        for (int threads : {1, 2}) {
            const PrunedDtwSearch pruned(store, {}, threads);
            for (std::size_t k : {std::size_t(1), std::size_t(10), std::size_t(40)})
                ASSERT_EQ(pruned.searchKnn(queries[qi], k), std::vector<Neighbour>(all.begin(), all.begin() + k))
                    << "query " << qi << " k " << k << " threads " << threads;
        }
    }
}

TEST(ProfileSearch, BandedPrunedEqualsBandedExhaustive) {
    const std::vector<Profile> kb = ctProfiles(150, 14, 60, 160);
    const ProfileStore store = storeOf(kb);
    const DtwOptions banded{DtwObjective::exact, 15};
    const ExhaustiveSearch exhaustive(store, {ProfileMetric::dtw, banded, 0});
    const PrunedDtwSearch pruned(store, banded, 2);
    for (const Profile& q : ctProfiles(4, 15, 60, 160)) EXPECT_EQ(pruned.searchKnn(q, 3), exhaustive.searchKnn(q, 3));
}

TEST(ProfileSearch, ExhaustiveEdAndClassicRankByTheirSpace) {
    const std::vector<Profile> kb = ctProfiles(50, 16, 50, 150);
    const ProfileStore store = storeOf(kb);
    const Profile q = ctProfiles(1, 17, 50, 150)[0];
    for (const ProfileSpace& space : {ProfileSpace{ProfileMetric::ed, {}, 0}, ProfileSpace{ProfileMetric::ed, {}, 100},
                                      ProfileSpace{ProfileMetric::dtw, {DtwObjective::classic, -1}, 0}}) {
        std::vector<Neighbour> expected;
        for (std::size_t id = 0; id < kb.size(); ++id) expected.push_back({id, space.distance(q, kb[id])});
        std::sort(expected.begin(), expected.end(), [](const Neighbour& a, const Neighbour& b) {
            return a.distance < b.distance || (a.distance == b.distance && a.id < b.id);
        });
        expected.resize(4);
        EXPECT_EQ(ExhaustiveSearch(store, space, 2).searchKnn(q, 4), expected);
    }
}

TEST(SyntheticProfiles, DeterministicAndInRange) {
    const std::vector<Profile> a = ctProfiles(50, 99, 50, 400), b = ctProfiles(50, 99, 50, 400);
    EXPECT_EQ(a, b);
    EXPECT_NE(a, ctProfiles(50, 100, 50, 400));
    std::set<std::size_t> lengths;
    for (const Profile& p : a) {
        EXPECT_GE(p.size(), 50u);
        EXPECT_LE(p.size(), 400u);
        lengths.insert(p.size());
        for (float v : p) {
            EXPECT_GT(v, -1100);
            EXPECT_LT(v, 1100);
        }
    }
    EXPECT_GT(lengths.size(), 20u);
    EXPECT_THROW(ctProfiles(1, 1, 10, 5), Error);
}
