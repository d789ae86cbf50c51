// Parsing visibility targets.
#include "tf/targets.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "core/error.h"

namespace cbr {

namespace {

std::string trim(const std::string& s) {
    const auto b = s.find_first_not_of(" \t");
    if (b == std::string::npos) return "";
    return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

std::string shortest(double v) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
}

std::string componentNames(const TransferFunction& tf) {
    std::string s;
    for (const TfComponent& c : tf.components) s += (s.empty() ? "" : ", ") + c.name;
    return s;
}

}  // namespace

std::vector<double> uniformTargets(const TransferFunction& tf) {
    validateTransferFunction(tf);
    return std::vector<double>(tf.components.size(), 1.0 / double(tf.components.size()));
}

std::vector<double> parseTargets(const std::string& spec, const TransferFunction& tf) {
    const std::string argument = "targets";
    validateTransferFunction(tf);
    if (trim(spec).empty()) return uniformTargets(tf);
    std::vector<double> targets(tf.components.size(), 0.0);
    std::vector<bool> named(tf.components.size(), false);
    double sum = 0;
    std::size_t start = 0;
    while (start <= spec.size()) {
        const std::size_t comma = std::min(spec.find(',', start), spec.size());
        const std::string entry = trim(spec.substr(start, comma - start));
        start = comma + 1;
        if (entry.empty()) throw Error("empty target entry in '" + spec + "'", argument);
        const auto eq = entry.find('=');
        if (eq == std::string::npos)
            throw Error("target entry '" + entry + "' is not of the form name=value", argument);
        const std::string name = trim(entry.substr(0, eq)), value = trim(entry.substr(eq + 1));
        if (name.empty()) throw Error("target entry '" + entry + "' has no SOI name", argument);
        std::size_t m = 0;
        while (m < tf.components.size() && tf.components[m].name != name) ++m;
        if (m == tf.components.size())
            throw Error("unknown SOI '" + name + "' in the targets; the TF has " + componentNames(tf), argument);
        if (named[m]) throw Error("SOI '" + name + "' is given more than one target", argument);
        double v = 0;
        const auto r = std::from_chars(value.data(), value.data() + value.size(), v);
        if (value.empty() || r.ec != std::errc() || r.ptr != value.data() + value.size() || !std::isfinite(v))
            throw Error("target of '" + name + "' is not a number: '" + value + "'", argument);
        if (v < 0) throw Error("target of '" + name + "' is negative (" + value + ")", argument);
        targets[m] = v;
        named[m] = true;
        sum += v;
    }
    if (std::abs(sum - 1) > kTargetSumTolerance)
        throw Error("targets sum to " + shortest(sum) + ", not 1 (tolerance 1e-6)", argument);
    return targets;
}

}  // namespace cbr
