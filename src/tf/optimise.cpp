// Nelder-Mead through NLopt's C++ interface, and the check of every target afterwards.
#include "tf/optimise.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

#include <nlopt.hpp>

#include "core/error.h"

namespace cbr {
namespace {

double residual(const std::vector<double>& targets, const std::vector<double>& shares) {
    double e = 0;
    for (std::size_t m = 0; m < targets.size(); ++m) e += (targets[m] - shares[m]) * (targets[m] - shares[m]);
    return e;
}

std::string stopText(nlopt::result r) {
    switch (r) {
        case nlopt::FTOL_REACHED: return "converged (residual change below tolerance)";
        case nlopt::XTOL_REACHED: return "converged (opacity change below tolerance)";
        case nlopt::STOPVAL_REACHED: return "targets reached (residual below the good-enough threshold)";
        case nlopt::MAXEVAL_REACHED: return "evaluation limit reached";
        default: return "stopped (NLopt code " + std::to_string(int(r)) + ")";
    }
}

std::string share(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", v);
    return buf;
}

// The simplex moves log10 opacities of the free components (positive targets): shares
// respond to ratios of opacities, and a large structure (lung) may need an opacity a
// hundred times smaller than a thin one (artery).
struct Problem {
    TransferFunction tf;
    std::vector<std::size_t> free;  // components the simplex moves
    const std::vector<double>* targets = nullptr;
    const VisibilityShares* shares = nullptr;
    int evaluations = 0;
    double best = std::numeric_limits<double>::infinity();
    std::vector<double> bestOpacities, bestShares, bestX;

    // All apex opacities for simplex point x: the free ones from x, the rest 0.
    std::vector<double> opacities(const std::vector<double>& x) const {
        std::vector<double> o(tf.components.size(), 0.0);
        for (std::size_t i = 0; i < free.size(); ++i) o[free[i]] = std::clamp(std::pow(10.0, x[i]), 0.0, 1.0);
        return o;
    }
    std::vector<double> sharesAt(const std::vector<double>& opacities) {
        TransferFunction t = tf;
        setApexOpacities(t, opacities);
        ++evaluations;
        return (*shares)(t);
    }
};

double objective(const std::vector<double>& x, std::vector<double>&, void* data) {
    auto& p = *static_cast<Problem*>(data);
    const std::vector<double> o = p.opacities(x);
    const std::vector<double> s = p.sharesAt(o);
    const double e = residual(*p.targets, s);
    if (e < p.best) p.best = e, p.bestOpacities = o, p.bestShares = s, p.bestX = x;
    return e;
}

// Which component owns most of component m's own range in `tf`'s lookup table, and the
// fraction of that range m owns itself.
struct RangeOwnership {
    double ownFraction = 1;
    int mainRival = -1;
};

RangeOwnership rangeOwnership(const TransferFunction& tf, std::size_t m) {
    TransferFunction probe = tf;
    std::vector<double> o = apexOpacities(tf);
    o[m] = std::max(o[m], kMinVisibleOpacity);  // a zero apex would own nothing by construction
    setApexOpacities(probe, o);
    const TfComponent& c = tf.components[m];
    const double lo = c.points.front().hu, hi = c.points.back().hu;
    constexpr int kProbes = 256;
    int own = 0, counted = 0;
    std::map<int, int> rivals;
    // A 2D TF is probed at every gradient row of its lookup table.
    const std::size_t rows = hasGradientDimension(tf) ? kLutGradientRows : 1;
    for (std::size_t r = 0; r < rows; ++r)
        for (int k = 1; k < kProbes; ++k) {  // interior points: the feet have no opacity to own
            const double hu = lo + (hi - lo) * k / kProbes;
            const TfSample s = evaluate(probe, hu, rows > 1 ? lutRowGradient(r, rows) : 0);
            ++counted;
            if (s.component == int(m))
                ++own;
            else if (s.component >= 0)
                ++rivals[s.component];
        }
    RangeOwnership r;
    r.ownFraction = counted ? double(own) / counted : 1;
    int most = 0;
    for (const auto& [rival, n] : rivals)
        if (n > most) most = n, r.mainRival = rival;
    return r;
}

// Why component m missed its target at the optimum `opacities`, from the shares at the
// bounds: alone (is any of its range visible at all), its range's owners, at its strongest
// with the others at their faintest (or the reverse), then the optimiser itself.
std::string missReason(Problem& p, std::size_t m, const std::vector<double>& opacities, bool evaluationLimit) {
    const auto& targets = *p.targets;
    const TransferFunction& tf = p.tf;
    const double target = targets[m];
    const double reached = p.bestShares[m];
    const std::size_t n = opacities.size();
    auto faintest = [&](std::size_t k) { return targets[k] > 0 ? kMinVisibleOpacity : 0.0; };
    if (reached < target) {
        std::vector<double> alone(n, 0.0);
        alone[m] = 1;
        if (p.sharesAt(alone)[m] <= 0) return "no voxel of its intensity range is visible in this view";
        TransferFunction current = tf;
        setApexOpacities(current, opacities);
        const RangeOwnership own = rangeOwnership(current, m);
        if (own.ownFraction < 0.5 && own.mainRival >= 0) {
            const TfComponent& r = tf.components[std::size_t(own.mainRival)];
            const TfComponent& c = tf.components[m];
            const bool inside = r.points.front().hu <= c.points.front().hu && c.points.back().hu <= r.points.back().hu;
            return inside ? "its intensity range lies inside " + r.name + "'s"
                          : "most of its intensity range is drawn as " + r.name;
        }
        std::vector<double> strongest(n);
        for (std::size_t k = 0; k < n; ++k) strongest[k] = k == m ? 1.0 : faintest(k);
        const double most = p.sharesAt(strongest)[m];
        if (most < target - kTargetTolerance)
            return "it reaches at most " + share(most) +
                   " even with every other SOI at its faintest: it is small or hidden in this view";
    } else {
        std::vector<double> weakest(n);
        for (std::size_t k = 0; k < n; ++k) weakest[k] = k == m ? faintest(m) : (targets[k] > 0 ? 1.0 : 0.0);
        const double least = p.sharesAt(weakest)[m];
        if (least > target + kTargetTolerance)
            return "even at its faintest it takes " + share(least) + ": it fills much of this view";
    }
    if (evaluationLimit) return "the optimiser's evaluation limit was reached";
    return "the targets compete: more for it takes visibility from SOIs that are at their own targets";
}

}  // namespace

std::string TargetOutcome::text() const {
    std::string t = name + ": " + share(reached) + " of " + share(target);
    if (!met) t += ": " + reason;
    return t;
}

std::size_t OptimiseResult::missed() const {
    return std::size_t(std::count_if(outcomes.begin(), outcomes.end(), [](const TargetOutcome& o) { return !o.met; }));
}

OptimiseResult optimiseVisibility(const TransferFunction& tf, const std::vector<double>& targets,
                                  const VisibilityShares& shares, const OptimiseOptions& o) {
    const std::size_t n = tf.components.size();
    if (targets.size() != n)
        throw Error("visibility targets have " + std::to_string(targets.size()) + " values for " + std::to_string(n) +
                    " TF components");
    OptimiseResult out;
    out.targets = targets;
    out.initialShares = shares(tf);
    if (out.initialShares.size() != n) throw Error("the visibility pass returned the wrong number of shares");
    out.initialResidual = residual(targets, out.initialShares);

    Problem p;
    p.tf = tf;
    p.targets = &targets;
    p.shares = &shares;
    for (std::size_t m = 0; m < n; ++m)
        if (targets[m] > 0) p.free.push_back(m);
    const double lowest = std::log10(kMinVisibleOpacity);
    auto run = [&](std::vector<double> x) {
        nlopt::opt opt(nlopt::LN_NELDERMEAD, unsigned(x.size()));
        opt.set_lower_bounds(lowest);
        opt.set_upper_bounds(0.0);
        opt.set_initial_step(o.initialStep);
        opt.set_maxeval(o.maxEvaluations);
        opt.set_xtol_abs(o.logTolerance);
        opt.set_stopval(o.goodEnough);
        opt.set_min_objective(objective, &p);
        double e = 0;
        try {
            return opt.optimize(x, e);
        } catch (const std::exception& ex) {
            throw Error(std::string("the optimiser failed: ") + ex.what());
        }
    };
    nlopt::result r = nlopt::SUCCESS;
    std::string note;
    if (p.free.empty()) {
        objective({}, p.bestX, &p);  // no target is positive: every opacity 0 is the answer
    } else {
        r = run(std::vector<double>(p.free.size(), std::log10(kInitialApexOpacity)));
        if (p.best > o.restartAbove) {
            // An SOI that owns no samples sits on a plateau (overlapping tents give each
            // sample to the larger opacity, and the simplex's first steps may never lift it
            // above its rival): such SOIs restart at full opacity.
            std::vector<double> x = p.bestX;
            bool starved = false;
            for (std::size_t i = 0; i < p.free.size(); ++i)
                if (p.bestShares[p.free[i]] <= 0) x[i] = 0, starved = true;
            const double before = p.best;
            const nlopt::result again = run(x);
            out.restarted = true;
            const std::string from = starved ? "with the SOIs that had no share at full opacity" : "from the best point";
            if (p.best < before) {
                r = again;
                note = ", after a restart " + from;
            } else {
                note = "; a restart " + from + " found nothing better";
            }
        }
    }
    const bool evaluationLimit = r == nlopt::MAXEVAL_REACHED;
    out.tf = tf;
    setApexOpacities(out.tf, p.bestOpacities);
    out.shares = p.bestShares;
    out.residual = p.best;
    out.stopReason = p.free.empty() ? "every target is 0: all opacities set to 0" : stopText(r) + note;
    const std::vector<double> best = p.bestOpacities;
    const std::vector<double> reached = p.bestShares;
    for (std::size_t m = 0; m < n; ++m) {
        TargetOutcome t{tf.components[m].name, targets[m], reached[m], std::abs(reached[m] - targets[m]) <= kTargetTolerance, ""};
        if (!t.met) t.reason = missReason(p, m, best, evaluationLimit);
        out.outcomes.push_back(std::move(t));
    }
    out.evaluations = p.evaluations + 1;
    return out;
}

}  // namespace cbr
