// Nelder-Mead through NLopt's C++ interface.
#include "tf/optimise.h"

#include <algorithm>
#include <cmath>
#include <limits>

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

struct Problem {
    TransferFunction tf;
    const std::vector<double>* targets;
    const VisibilityShares* shares;
    int evaluations = 0;
    double best = std::numeric_limits<double>::infinity();
    std::vector<double> bestX, bestShares;
};

// The simplex moves log10 opacities: shares respond to ratios of opacities, and a large
// structure (lung) may need an opacity a hundred times smaller than a thin one (artery).
constexpr double kMinLogOpacity = -4;

std::vector<double> opacitiesOf(const std::vector<double>& logs) {
    std::vector<double> o;
    for (double l : logs) o.push_back(std::clamp(std::pow(10.0, l), 0.0, 1.0));
    return o;
}

double objective(const std::vector<double>& x, std::vector<double>&, void* data) {
    auto& p = *static_cast<Problem*>(data);
    const std::vector<double> clamped = opacitiesOf(x);
    setApexOpacities(p.tf, clamped);
    const std::vector<double> s = (*p.shares)(p.tf);
    ++p.evaluations;
    const double e = residual(*p.targets, s);
    if (e < p.best) p.best = e, p.bestX = clamped, p.bestShares = s;
    return e;
}

}  // namespace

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

    Problem p{tf, &targets, &shares, 0, out.initialResidual, apexOpacities(tf), out.initialShares};
    auto run = [&](std::vector<double> x) {
        nlopt::opt opt(nlopt::LN_NELDERMEAD, unsigned(n));
        opt.set_lower_bounds(kMinLogOpacity);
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
    std::vector<double> x;
    for (double v : apexOpacities(tf)) x.push_back(std::log10(std::max(v, std::pow(10.0, kMinLogOpacity))));
    nlopt::result r = run(x);
    std::string note;
    if (p.best > o.restartAbove) {
        const double before = p.best;
        const nlopt::result again = run(std::vector<double>(n, std::log10(kInitialApexOpacity)));
        out.restarted = true;
        if (p.best < before) {
            r = again;
            note = ", after a restart from the initial opacities";
        } else {
            note = "; a restart from the initial opacities found nothing better";
        }
    }
    out.tf = tf;
    setApexOpacities(out.tf, p.bestX);
    out.shares = p.bestShares;
    out.residual = p.best;
    out.evaluations = p.evaluations + 1;
    out.stopReason = stopText(r) + note;
    return out;
}

}  // namespace cbr
