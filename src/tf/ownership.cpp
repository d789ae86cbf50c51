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

std::vector<std::vector<OwnedRegion>> resolveOwnership(const std::vector<Tent>& sois, const std::vector<Tent>& rivals,
                                                      double stepHu) {
    if (!(stepHu > 0) || !std::isfinite(stepHu)) throw Error("the ownership grid step must be a positive number of HU");
    std::vector<std::vector<OwnedRegion>> owned(sois.size());
    if (sois.empty()) return owned;
    std::vector<Tent> all = sois;
    all.insert(all.end(), rivals.begin(), rivals.end());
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
            const double d = tentDensity(all[m], hu);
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
        if (current >= 0 && std::size_t(current) < sois.size()) owned[std::size_t(current)].push_back({start, boundary});
        current = next;
        start = boundary;
    }
    for (std::size_t m = 0; m < sois.size(); ++m) {
        auto& runs = owned[m];
        // Clip to the tent's own range; drop what that leaves empty.
        for (OwnedRegion& r : runs) r.lo = std::max(r.lo, sois[m].low), r.hi = std::min(r.hi, sois[m].high);
        std::erase_if(runs, [](const OwnedRegion& r) { return !(r.lo < r.hi); });
        const bool whole = runs.size() == 1 && runs[0].lo <= sois[m].low + stepHu && runs[0].hi >= sois[m].high - stepHu;
        if (whole) runs.clear();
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
