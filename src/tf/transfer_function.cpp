// The TF model: validation, evaluation of the union of components, the lookup table and
// the union as one curve.
#include "tf/transfer_function.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>

#include "core/error.h"
#include "volume/soi_colours.h"

namespace cbr {

namespace {

std::string num(double v) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
}

bool unit(double v) { return std::isfinite(v) && v >= 0 && v <= 1; }
bool unitColour(const Rgb& c) { return unit(c[0]) && unit(c[1]) && unit(c[2]); }

std::string label(const TfComponent& c, std::size_t i) {
    return c.name.empty() ? "component #" + std::to_string(i + 1) : "component '" + c.name + "'";
}

TfValue lerp(const TfPoint& a, const TfPoint& b, double hu) {
    const double t = (hu - a.hu) / (b.hu - a.hu);
    return {std::lerp(a.opacity, b.opacity, t),
            {std::lerp(a.colour[0], b.colour[0], t), std::lerp(a.colour[1], b.colour[1], t),
             std::lerp(a.colour[2], b.colour[2], t)}};
}

// A change of value that shows: colour under zero opacity draws nothing (a coloured tent
// foot next to the empty intensities beside it is no jump).
bool jumps(const TfValue& a, const TfValue& b) { return a != b && !(a.opacity == 0 && b.opacity == 0); }

double before(double x) { return std::nextafter(x, -std::numeric_limits<double>::infinity()); }
double after(double x) { return std::nextafter(x, std::numeric_limits<double>::infinity()); }

// Where the opacity difference of two segments changes sign strictly inside their overlap.
void addCrossings(const TfComponent& a, const TfComponent& b, std::set<double>& xs) {
    for (std::size_t i = 0; i + 1 < a.points.size(); ++i)
        for (std::size_t j = 0; j + 1 < b.points.size(); ++j) {
            const double lo = std::max(a.points[i].hu, b.points[j].hu);
            const double hi = std::min(a.points[i + 1].hu, b.points[j + 1].hu);
            if (!(lo < hi)) continue;
            const double d0 = lerp(a.points[i], a.points[i + 1], lo).opacity - lerp(b.points[j], b.points[j + 1], lo).opacity;
            const double d1 = lerp(a.points[i], a.points[i + 1], hi).opacity - lerp(b.points[j], b.points[j + 1], hi).opacity;
            if (!((d0 < 0 && d1 > 0) || (d0 > 0 && d1 < 0))) continue;
            const double x = lo + (hi - lo) * (d0 / (d0 - d1));
            if (x > lo && x < hi) xs.insert(x);
        }
}

}  // namespace

Rgb soiApexColour(std::uint8_t label) {
    const auto c = soiColour(label);
    return {c[0] / 255.0, c[1] / 255.0, c[2] / 255.0};
}

TfComponent tentComponent(const std::string& name, const Rgb& colour, double low, double mean, double high,
                          double apexOpacity, TentFeet feet) {
    if (!(std::isfinite(low) && std::isfinite(high) && low < mean && mean < high))
        throw Error("the tent of '" + name + "' needs low < mean < high (got " + num(low) + ", " + num(mean) + ", " +
                    num(high) + ")");
    TfComponent c;
    c.name = name;
    c.colour = colour;
    const Rgb foot = feet == TentFeet::black ? Rgb{0, 0, 0} : colour;
    c.points = {{low, 0, foot}, {mean, apexOpacity, colour}, {high, 0, foot}};
    c.apex = 1;
    return c;
}

void validateTransferFunction(const TransferFunction& tf, const std::string& where) {
    if (tf.components.empty()) throw Error("the transfer function has no components", where);
    if (tf.components.size() > kMaxTfComponents)
        throw Error("the transfer function has " + std::to_string(tf.components.size()) + " components, more than " +
                        std::to_string(kMaxTfComponents),
                    where);
    std::set<std::string> names;
    for (std::size_t i = 0; i < tf.components.size(); ++i) {
        const TfComponent& c = tf.components[i];
        const std::string who = label(c, i);
        if (c.name.empty()) throw Error(who + " has no name", where);
        if (!names.insert(c.name).second) throw Error(who + " appears more than once", where);
        if (!unitColour(c.colour)) throw Error(who + ": colour is outside [0,1]", where);
        if (c.points.size() < 2) throw Error(who + " needs at least 2 control points", where);
        for (std::size_t j = 0; j < c.points.size(); ++j) {
            const TfPoint& p = c.points[j];
            const std::string at = who + ": point " + std::to_string(j + 1);
            if (!std::isfinite(p.hu) || !std::isfinite(p.opacity)) throw Error(at + " has a non-finite value", where);
            if (!unit(p.opacity)) throw Error(at + " has opacity " + num(p.opacity) + ", outside [0,1]", where);
            if (!unitColour(p.colour)) throw Error(at + " has a colour outside [0,1]", where);
            if (j > 0 && !(c.points[j - 1].hu < p.hu))
                throw Error(at + " (HU " + num(p.hu) + ") does not follow point " + std::to_string(j) + " (HU " +
                                num(c.points[j - 1].hu) + "): HU must increase strictly",
                            where);
        }
        if (c.apex >= c.points.size())
            throw Error(who + ": apex index " + std::to_string(c.apex) + " is outside its " +
                            std::to_string(c.points.size()) + " points",
                        where);
        for (std::size_t k = 0; k < c.owned.size(); ++k) {
            const OwnedRegion& o = c.owned[k];
            const std::string at = who + ": owned region " + std::to_string(k + 1);
            if (!std::isfinite(o.lo) || !std::isfinite(o.hi) || !(o.lo <= o.hi))
                throw Error(at + " must be finite, with lo <= hi", where);
            if (!(o.gradientLo >= 0 && std::isfinite(o.gradientLo) && o.gradientLo < o.gradientHi))
                throw Error(at + " needs 0 <= gradientLo < gradientHi", where);
            if (k == 0) continue;
            const OwnedRegion& p = c.owned[k - 1];
            const bool sameBand = p.gradientLo == o.gradientLo && p.gradientHi == o.gradientHi;
            if (sameBand ? !(p.hi < o.lo) : !(p.gradientHi <= o.gradientLo))
                throw Error(at + " must follow the one before: later in HU and apart from it within a gradient band, "
                                 "bands increasing and disjoint",
                            where);
        }
        for (std::size_t k = 0; k < c.gradientOpacity.size(); ++k) {
            const GradientOpacityPoint& g = c.gradientOpacity[k];
            const std::string at = who + ": gradient opacity point " + std::to_string(k + 1);
            if (!std::isfinite(g.gradient) || !std::isfinite(g.opacity)) throw Error(at + " has a non-finite value", where);
            if (g.gradient < 0) throw Error(at + " has a negative gradient magnitude (" + num(g.gradient) + ")", where);
            if (!unit(g.opacity)) throw Error(at + " has opacity " + num(g.opacity) + ", outside [0,1]", where);
            if (k > 0 && !(c.gradientOpacity[k - 1].gradient < g.gradient))
                throw Error(at + " (gradient " + num(g.gradient) + ") does not follow point " + std::to_string(k) +
                                ": gradients must increase strictly",
                            where);
        }
    }
}

bool ownsIntensity(const TfComponent& c, double hu, double gradient) {
    if (c.owned.empty()) return true;
    return std::any_of(c.owned.begin(), c.owned.end(), [&](const OwnedRegion& o) {
        return hu >= o.lo && hu <= o.hi && gradient >= o.gradientLo && gradient < o.gradientHi;
    });
}

double gradientFactor(const TfComponent& c, double gradient) {
    const auto& g = c.gradientOpacity;
    if (g.empty()) return 1;
    if (!(gradient > g.front().gradient)) return g.front().opacity;
    if (gradient >= g.back().gradient) return g.back().opacity;
    const auto next = std::upper_bound(g.begin(), g.end(), gradient,
                                       [](double x, const GradientOpacityPoint& p) { return x < p.gradient; });
    const auto& a = *(next - 1);
    return std::lerp(a.opacity, next->opacity, (gradient - a.gradient) / (next->gradient - a.gradient));
}

std::optional<TfValue> evaluateComponent(const TfComponent& c, double hu, double gradient) {
    if (c.points.empty() || !(hu >= c.points.front().hu && hu <= c.points.back().hu)) return std::nullopt;
    if (!ownsIntensity(c, hu, gradient)) return std::nullopt;
    TfValue v;
    if (hu == c.points.back().hu) {
        v = {c.points.back().opacity, c.points.back().colour};
    } else {
        const auto next = std::upper_bound(c.points.begin(), c.points.end(), hu,
                                           [](double h, const TfPoint& p) { return h < p.hu; });
        v = lerp(*(next - 1), *next, hu);
    }
    if (!c.gradientOpacity.empty()) v.opacity *= gradientFactor(c, gradient);
    return v;
}

TfSample evaluate(const TransferFunction& tf, double hu, double gradient) {
    TfSample s;
    for (std::size_t m = 0; m < tf.components.size(); ++m) {
        const auto v = evaluateComponent(tf.components[m], hu, gradient);
        if (v && (s.component < 0 || v->opacity > s.value.opacity)) s = {int(m), *v};
    }
    return s;
}

bool hasGradientDimension(const TransferFunction& tf) {
    return std::any_of(tf.components.begin(), tf.components.end(), [](const TfComponent& c) {
        return !c.gradientOpacity.empty() ||
               std::any_of(c.owned.begin(), c.owned.end(), [](const OwnedRegion& o) { return !o.allGradients(); });
    });
}

TransferFunction projectTo1D(const TransferFunction& tf) {
    TransferFunction out = tf;
    for (TfComponent& c : out.components) {
        c.gradientOpacity.clear();
        if (c.owned.empty()) continue;
        std::vector<OwnedRegion> hu = c.owned;
        std::sort(hu.begin(), hu.end(), [](const OwnedRegion& a, const OwnedRegion& b) { return a.lo < b.lo; });
        c.owned.clear();
        for (const OwnedRegion& r : hu) {
            if (!c.owned.empty() && r.lo <= c.owned.back().hi)
                c.owned.back().hi = std::max(c.owned.back().hi, r.hi);
            else
                c.owned.push_back({r.lo, r.hi});
        }
    }
    return out;
}

double lutRowGradient(std::size_t row, std::size_t rows) {
    const double levels = double(kGradientLevels) / double(rows);
    return levelGradient((double(row) + 0.5) * levels - 0.5);
}

double lutRowStart(std::size_t row, std::size_t rows) {
    return row == 0 ? 0 : levelGradient(double(row) * double(kGradientLevels) / double(rows) - 0.5);
}

TransferLut toLut(const TransferFunction& tf, float huMin, float huMax, std::size_t entries) {
    validateTransferFunction(tf);
    if (!(std::isfinite(huMin) && std::isfinite(huMax) && huMin < huMax))
        throw Error("the lookup table needs a finite range with huMin < huMax");
    if (entries < 2) throw Error("the lookup table needs at least 2 entries");
    if (tf.components.size() > std::size_t(std::numeric_limits<std::int16_t>::max()))
        throw Error("too many TF components for the lookup table");
    TransferLut lut;
    lut.huMin = huMin;
    lut.huMax = huMax;
    lut.gradientRows = hasGradientDimension(tf) ? kLutGradientRows : 1;
    if (entries * lut.gradientRows > 65536)
        throw Error("a lookup table of " + std::to_string(entries) + " entries by " + std::to_string(lut.gradientRows) +
                    " gradient rows exceeds 65536 entries");
    lut.rgba.resize(entries * lut.gradientRows);
    lut.component.resize(lut.rgba.size());
    const double lo = huMin, span = double(huMax) - double(huMin);
    for (std::size_t r = 0; r < lut.gradientRows; ++r) {
        const double gradient = lut.gradientRows > 1 ? lutRowGradient(r, lut.gradientRows) : 0;
        for (std::size_t i = 0; i < entries; ++i) {
            const TfSample s = evaluate(tf, lo + span * double(i) / double(entries - 1), gradient);
            const std::size_t at = r * entries + i;
            lut.rgba[at] = {float(s.value.colour[0]), float(s.value.colour[1]), float(s.value.colour[2]),
                            float(s.value.opacity)};
            lut.component[at] = std::int16_t(s.component);
        }
    }
    return lut;
}

std::vector<double> apexOpacities(const TransferFunction& tf) {
    std::vector<double> out;
    for (const TfComponent& c : tf.components) out.push_back(c.apex < c.points.size() ? c.points[c.apex].opacity : 0);
    return out;
}

void setApexOpacities(TransferFunction& tf, const std::vector<double>& opacities) {
    if (opacities.size() != tf.components.size())
        throw Error("expected " + std::to_string(tf.components.size()) + " apex opacities, got " +
                    std::to_string(opacities.size()));
    for (std::size_t m = 0; m < opacities.size(); ++m) {
        TfComponent& c = tf.components[m];
        if (!unit(opacities[m]))
            throw Error(label(c, m) + ": apex opacity " + num(opacities[m]) + " is outside [0,1]");
        if (c.apex >= c.points.size()) throw Error(label(c, m) + " has no apex point");
        c.points[c.apex].opacity = opacities[m];
    }
}

std::vector<TfCurvePoint> unionCurve(const TransferFunction& tf2d) {
    validateTransferFunction(tf2d);
    const TransferFunction tf = projectTo1D(tf2d);
    std::set<double> xset;
    for (const TfComponent& c : tf.components) {
        for (const TfPoint& p : c.points) xset.insert(p.hu);
        for (const OwnedRegion& o : c.owned) xset.insert({o.lo, o.hi});  // where a component starts or stops owning
    }
    for (std::size_t a = 0; a < tf.components.size(); ++a)
        for (std::size_t b = a + 1; b < tf.components.size(); ++b) addCrossings(tf.components[a], tf.components[b], xset);
    const std::vector<double> xs(xset.begin(), xset.end());
    const std::size_t n = xs.size();

    // Per breakpoint: the value there, and the limits from the left and the right (the owner
    // of the open interval on that side, continued to the breakpoint). Intervals holding no
    // double have no owner and no limits.
    const TfValue zero{};
    std::vector<TfValue> value(n);
    std::vector<std::optional<TfValue>> fromLeft(n), fromRight(n);
    fromLeft[0] = zero;
    fromRight[n - 1] = zero;
    for (std::size_t k = 0; k < n; ++k) value[k] = evaluate(tf, xs[k]).value;
    for (std::size_t k = 0; k + 1 < n; ++k) {
        if (!(after(xs[k]) < xs[k + 1])) continue;
        double mid = std::midpoint(xs[k], xs[k + 1]);
        if (!(mid > xs[k] && mid < xs[k + 1])) mid = after(xs[k]);
        const int owner = evaluate(tf, mid).component;
        if (owner < 0) {
            fromRight[k] = fromLeft[k + 1] = zero;
            continue;
        }
        fromRight[k] = evaluateComponent(tf.components[std::size_t(owner)], xs[k]);
        fromLeft[k + 1] = evaluateComponent(tf.components[std::size_t(owner)], xs[k + 1]);
    }

    std::vector<TfCurvePoint> curve;
    // A one-sided limit one double away from its breakpoint; where two such points meet on
    // the one double between two breakpoints, that double takes the union's own value.
    auto addLimit = [&](double hu, const TfValue& v) {
        if (!curve.empty() && curve.back().hu == hu)
            curve.back().value = evaluate(tf, hu).value;
        else
            curve.push_back({hu, v});
    };
    for (std::size_t k = 0; k < n; ++k) {
        if (fromLeft[k] && jumps(*fromLeft[k], value[k])) addLimit(before(xs[k]), *fromLeft[k]);
        curve.push_back({xs[k], value[k]});
        if (fromRight[k] && jumps(*fromRight[k], value[k])) addLimit(after(xs[k]), *fromRight[k]);
    }
    return curve;
}

}  // namespace cbr
