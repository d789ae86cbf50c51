// Maximum-likelihood ownership of intensities among overlapping tents.
#include "tf/ownership.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace cbr {

double tentDensity(const Tent& t, double hu) {
    if (!(hu > t.low && hu < t.high)) return 0;
    const double peak = 2 / (t.high - t.low);
    return hu <= t.mean ? peak * (hu - t.low) / (t.mean - t.low) : peak * (t.high - hu) / (t.high - t.mean);
}

namespace {

// Per tent of `sois`, its runs of the grid where weight * density is highest among `all`
// (sois then rivals), clipped to its own range; `whole` set per tent owning all of it.
struct Runs {
    std::vector<std::vector<OwnedRegion>> owned;
    std::vector<bool> whole;
};

Runs ownedRuns(const std::vector<Tent>& sois, const std::vector<Tent>& all, const std::vector<double>& weight,
               double stepHu) {
    Runs out{std::vector<std::vector<OwnedRegion>>(sois.size()), std::vector<bool>(sois.size(), false)};
    double lo = sois.front().low, hi = sois.front().high;
    for (const Tent& t : sois) lo = std::min(lo, t.low), hi = std::max(hi, t.high);
    const auto steps = static_cast<std::size_t>(std::ceil((hi - lo) / stepHu));
    if (steps > 1u << 24) throw Error("the tents span too many HU for the ownership grid");
    // The owner of grid point k (-1: no tent there), the first tent winning ties.
    auto ownerAt = [&](std::size_t k) {
        const double hu = lo + double(k) * stepHu;
        int best = -1;
        double density = 0;
        for (std::size_t m = 0; m < all.size(); ++m) {
            const double d = weight[m] * tentDensity(all[m], hu);
            if (d > density) density = d, best = int(m);
        }
        return best;
    };
    int current = ownerAt(0);
    double start = lo;
    for (std::size_t k = 1; k <= steps + 1; ++k) {
        const int next = k <= steps ? ownerAt(k) : -1;
        if (next == current) continue;
        const double boundary = lo + (double(k) - 0.5) * stepHu;
        if (current >= 0 && std::size_t(current) < sois.size()) out.owned[std::size_t(current)].push_back({start, boundary});
        current = next;
        start = boundary;
    }
    for (std::size_t m = 0; m < sois.size(); ++m) {
        auto& runs = out.owned[m];
        // Clip to the tent's own range; drop what that leaves empty.
        for (OwnedRegion& r : runs) r.lo = std::max(r.lo, sois[m].low), r.hi = std::min(r.hi, sois[m].high);
        std::erase_if(runs, [](const OwnedRegion& r) { return !(r.lo < r.hi); });
        out.whole[m] = runs.size() == 1 && runs[0].lo <= sois[m].low + stepHu && runs[0].hi >= sois[m].high - stepHu;
    }
    return out;
}

void checkStep(double stepHu) {
    if (!(stepHu > 0) || !std::isfinite(stepHu)) throw Error("the ownership grid step must be a positive number of HU");
}

}  // namespace

std::vector<std::vector<OwnedRegion>> resolveOwnership(const std::vector<Tent>& sois, const std::vector<Tent>& rivals,
                                                       double stepHu) {
    checkStep(stepHu);
    if (sois.empty()) return {};
    std::vector<Tent> all = sois;
    all.insert(all.end(), rivals.begin(), rivals.end());
    Runs r = ownedRuns(sois, all, std::vector<double>(all.size(), 1.0), stepHu);
    for (std::size_t m = 0; m < sois.size(); ++m)
        if (r.whole[m]) r.owned[m].clear();
    return r.owned;
}

namespace {

// The mean and spread of log(1 + gradient); a spread of 0 where there are no gradients.
GradientFit fitLog(const std::vector<double>& gradients) {
    GradientFit f{0, 0};
    if (gradients.empty()) return f;
    for (const double g : gradients) f.mean += std::log1p(std::max(0.0, g));
    f.mean /= double(gradients.size());
    for (const double g : gradients) f.spread += std::pow(std::log1p(std::max(0.0, g)) - f.mean, 2);
    f.spread = std::sqrt(f.spread / double(gradients.size()));
    return f;
}

}  // namespace

GradientFit fitGradients(const std::vector<double>& gradients, const std::vector<double>& pooled, double shrinkSamples,
                         double minSpread) {
    if (!(shrinkSamples >= 0) || !(minSpread > 0)) throw Error("the gradient fit needs a shrinkage >= 0 and a spread > 0");
    const GradientFit all = fitLog(pooled), own = fitLog(gradients);
    const double n = double(gradients.size()), w = n > 0 ? n / (n + shrinkSamples) : 0;
    return {w * own.mean + (1 - w) * all.mean, std::max(minSpread, w * own.spread + (1 - w) * all.spread)};
}

std::vector<double> gradientProfile(const GradientFit& fit, std::size_t rows) {
    if (rows == 0) throw Error("a gradient profile needs at least one row");
    auto below = [&](std::size_t r) {  // the normal's mass below row r's band
        if (r == 0) return 0.0;
        if (r == rows) return 1.0;
        return 0.5 * std::erfc(-(std::log1p(lutRowStart(r, rows)) - fit.mean) / (fit.spread * std::sqrt(2.0)));
    };
    std::vector<double> p(rows);
    for (std::size_t r = 0; r < rows; ++r) p[r] = std::max(below(r + 1) - below(r), 1e-12);
    return p;
}

std::vector<std::vector<OwnedRegion>> resolveOwnership2D(const std::vector<Tent>& sois,
                                                         const std::vector<std::vector<double>>& soiProfiles,
                                                         const std::vector<Tent>& rivals,
                                                         const std::vector<std::vector<double>>& rivalProfiles,
                                                         double stepHu) {
    checkStep(stepHu);
    if (soiProfiles.size() != sois.size() || rivalProfiles.size() != rivals.size())
        throw Error("one gradient profile per tent is needed");
    if (sois.empty()) return {};
    const std::size_t rows = soiProfiles.front().size();
    std::vector<Tent> all = sois;
    all.insert(all.end(), rivals.begin(), rivals.end());
    std::vector<std::vector<double>> profiles = soiProfiles;
    profiles.insert(profiles.end(), rivalProfiles.begin(), rivalProfiles.end());
    for (const auto& p : profiles)
        if (p.size() != rows || rows == 0) throw Error("the gradient profiles need the same number of rows");
    std::vector<Runs> perRow;
    for (std::size_t r = 0; r < rows; ++r) {
        std::vector<double> weight;
        for (const auto& p : profiles) weight.push_back(p[r]);
        perRow.push_back(ownedRuns(sois, all, weight, stepHu));
    }
    std::vector<std::vector<OwnedRegion>> owned(sois.size());
    for (std::size_t m = 0; m < sois.size(); ++m) {
        const bool sameEverywhere = std::all_of(perRow.begin(), perRow.end(), [&](const Runs& r) {
            return r.owned[m] == perRow.front().owned[m];
        });
        if (sameEverywhere) {  // as in 1D: all gradients, or nothing to say
            if (!perRow.front().whole[m]) owned[m] = perRow.front().owned[m];
            continue;
        }
        for (std::size_t r0 = 0; r0 < rows;) {
            std::size_t r1 = r0 + 1;
            while (r1 < rows && perRow[r1].owned[m] == perRow[r0].owned[m]) ++r1;
            const double gLo = lutRowStart(r0, rows), gHi = r1 == rows ? INFINITY : lutRowStart(r1, rows);
            for (OwnedRegion region : perRow[r0].owned[m]) {
                region.gradientLo = gLo;
                region.gradientHi = gHi;
                owned[m].push_back(region);
            }
            r0 = r1;
        }
    }
    return owned;
}

void applyOwnership(TransferFunction& tf, const std::vector<std::vector<OwnedRegion>>& owned) {
    if (owned.size() != tf.components.size())
        throw Error("ownership has " + std::to_string(owned.size()) + " entries for " + std::to_string(tf.components.size()) +
                    " TF components");
    for (std::size_t m = 0; m < owned.size(); ++m) tf.components[m].owned = owned[m];
}

}  // namespace cbr
