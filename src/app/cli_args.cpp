// Argument parsing shared by the commands.
#include "app/cli_args.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <ostream>

namespace cbr {

std::vector<std::string> splitList(const std::string& csv) {
    std::vector<std::string> out;
    std::stringstream ss(csv);
    for (std::string item; std::getline(ss, item, ',');)
        if (!item.empty()) out.push_back(item);
    return out;
}

Vec3 parsePoint(const std::string& text, const std::string& option) {
    Vec3 p;
    char tail = 0;
    if (std::sscanf(text.c_str(), "%lf,%lf,%lf%c", &p.x, &p.y, &p.z, &tail) != 3 || !std::isfinite(p.x) ||
        !std::isfinite(p.y) || !std::isfinite(p.z))
        throw Error("expected a physical point x,y,z in mm, got '" + text + "'", option);
    return p;
}

Error forCli(const Error& e, const std::string& volume) {
    static const std::map<std::string, std::string> kOptions{
        {"method", "--method"},     {"targets", "--target"},   {"folds", "--folds"},
        {"sois", "--soi"},          {"count", "--count"},      {"width", "--size"},
        {"height", "--size"},       {"azimuth", "--azimuth"},  {"elevation", "--elevation"},
        {"roll", "--roll"},         {"zoom", "--zoom"},        {"order", "--order"},
        {"methods", "--methods"}, {"style", "--style"},   {"fusions", "--fusion"}};
    if (e.where() == "from/to") return Error(e.reason(), volume.empty() ? "--from/--to" : "--from/--to in " + volume);
    if (e.where() == "volume" && !volume.empty()) return Error(e.reason(), volume);
    const auto it = kOptions.find(e.where());
    return it == kOptions.end() ? e : Error(e.reason(), it->second);
}

std::string percent(double share) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f%%", 100 * share);
    return b;
}

void printTargetOutcomes(std::ostream& out, const OptimiseResult& r) {
    const std::size_t missed = r.missed();
    if (missed == 0) {
        out << "all " << r.outcomes.size() << " visibility targets reached (within " << percent(kTargetTolerance) << ")\n";
        return;
    }
    out << missed << " of " << r.outcomes.size() << " visibility targets not reached:\n";
    for (const TargetOutcome& t : r.outcomes)
        if (!t.met) out << "  " << t.text() << "\n";
}

}  // namespace cbr
