// Argument parsing shared by the commands.
#include "app/cli_args.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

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
        {"methods", "--methods"},   {"fusions", "--fusion"}};
    if (e.where() == "from/to") return Error(e.reason(), volume.empty() ? "--from/--to" : "--from/--to in " + volume);
    if (e.where() == "volume" && !volume.empty()) return Error(e.reason(), volume);
    const auto it = kOptions.find(e.where());
    return it == kOptions.end() ? e : Error(e.reason(), it->second);
}

}  // namespace cbr
