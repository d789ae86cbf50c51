// The cbrtf TF JSON file, and the text-file helpers shared with the exchange formats.
#include "tf/tf_json.h"

#include <algorithm>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/paths.h"

namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;

namespace cbr {

namespace {

double clean(double v) { return v == 0 ? 0.0 : v; }  // no "-0.0" in files

ordered_json rgbJson(const Rgb& c) { return ordered_json::array({clean(c[0]), clean(c[1]), clean(c[2])}); }

// Field access that names the offending path in its error.
const json& field(const json& obj, const std::string& key, const std::string& path, const std::string& where) {
    if (!obj.contains(key)) throw Error(path + " has no \"" + key + "\"", where);
    return obj[key];
}

double number(const json& v, const std::string& path, const std::string& where) {
    if (!v.is_number()) throw Error(path + " must be a number", where);
    return v.get<double>();
}

Rgb rgb(const json& v, const std::string& path, const std::string& where) {
    if (!v.is_array() || v.size() != 3) throw Error(path + " must be an array of 3 numbers", where);
    return {number(v[0], path + "[0]", where), number(v[1], path + "[1]", where), number(v[2], path + "[2]", where)};
}

std::string text(const json& v, const std::string& path, const std::string& where) {
    if (!v.is_string()) throw Error(path + " must be a string", where);
    return v.get<std::string>();
}

// [lo, hi] (every gradient) or [lo, hi, gradientLo, gradientHi], gradientHi null for no bound.
OwnedRegion ownedRegion(const json& v, const std::string& path, const std::string& where) {
    if (!v.is_array() || (v.size() != 2 && v.size() != 4))
        throw Error(path + " must be [lo, hi] or [lo, hi, gradientLo, gradientHi]", where);
    OwnedRegion o{number(v[0], path + "[0]", where), number(v[1], path + "[1]", where)};
    if (v.size() == 4) {
        o.gradientLo = number(v[2], path + "[2]", where);
        if (!v[3].is_null() && !v[3].is_number()) throw Error(path + "[3] must be a number or null (no bound)", where);
        o.gradientHi = v[3].is_null() ? INFINITY : v[3].get<double>();
    }
    return o;
}

TfComponent componentFromJson(const json& j, const std::string& path, const std::string& where) {
    if (!j.is_object()) throw Error(path + " must be an object", where);
    TfComponent c;
    c.name = text(field(j, "name", path, where), path + ".name", where);
    c.colour = rgb(field(j, "colour", path, where), path + ".colour", where);
    if (j.contains("source")) c.source = text(j["source"], path + ".source", where);
    const json& points = field(j, "points", path, where);
    if (!points.is_array()) throw Error(path + ".points must be an array", where);
    std::vector<bool> coloured;
    for (std::size_t i = 0; i < points.size(); ++i) {
        const std::string pp = path + ".points[" + std::to_string(i) + "]";
        const json& p = points[i];
        if (!p.is_object()) throw Error(pp + " must be an object", where);
        TfPoint q;
        q.hu = number(field(p, "hu", pp, where), pp + ".hu", where);
        q.opacity = number(field(p, "opacity", pp, where), pp + ".opacity", where);
        coloured.push_back(p.contains("colour"));
        if (coloured.back()) q.colour = rgb(p["colour"], pp + ".colour", where);
        c.points.push_back(q);
    }
    const auto peak = std::max_element(c.points.begin(), c.points.end(),
                                       [](const TfPoint& a, const TfPoint& b) { return a.opacity < b.opacity; });
    c.apex = peak == c.points.end() ? 0 : std::size_t(peak - c.points.begin());
    for (std::size_t i = 0; i < c.points.size(); ++i) {
        if (coloured[i]) continue;
        const double f = peak->opacity > 0 ? c.points[i].opacity / peak->opacity : 0;
        c.points[i].colour = {c.colour[0] * f, c.colour[1] * f, c.colour[2] * f};
    }
    if (j.contains("owned")) {
        const json& owned = j["owned"];
        if (!owned.is_array()) throw Error(path + ".owned must be an array of owned regions", where);
        for (std::size_t i = 0; i < owned.size(); ++i)
            c.owned.push_back(ownedRegion(owned[i], path + ".owned[" + std::to_string(i) + "]", where));
    }
    if (j.contains("gradientOpacity")) {
        const json& g = j["gradientOpacity"];
        if (!g.is_array()) throw Error(path + ".gradientOpacity must be an array of [gradient, opacity] points", where);
        for (std::size_t i = 0; i < g.size(); ++i) {
            const std::string gp = path + ".gradientOpacity[" + std::to_string(i) + "]";
            if (!g[i].is_array() || g[i].size() != 2) throw Error(gp + " must be [gradient, opacity]", where);
            c.gradientOpacity.push_back({number(g[i][0], gp + "[0]", where), number(g[i][1], gp + "[1]", where)});
        }
    }
    if (j.contains("apex")) {
        const json& a = j["apex"];
        if (!a.is_number_integer() || a.get<long long>() < 0) throw Error(path + ".apex must be a point index", where);
        c.apex = std::size_t(a.get<long long>());
    }
    return c;
}

bool primitive(const ordered_json& j) { return !j.is_structured(); }

bool leaf(const ordered_json& j) {
    return primitive(j) || (j.is_array() && j.size() <= 4 && std::all_of(j.begin(), j.end(), primitive));
}

std::string oneLine(const ordered_json& j) {
    if (primitive(j)) return j.dump();
    std::string s = j.is_array() ? "[" : "{";
    bool first = true;
    for (auto it = j.begin(); it != j.end(); ++it) {
        if (!first) s += ", ";
        first = false;
        if (j.is_object()) s += ordered_json(it.key()).dump() + ": ";
        s += oneLine(*it);
    }
    return s + (j.is_array() ? "]" : "}");
}

void pretty(const ordered_json& j, int indent, std::string& out) {
    const bool allPrimitive = std::all_of(j.begin(), j.end(), primitive);
    const bool allLeaves = std::all_of(j.begin(), j.end(), leaf);
    if (primitive(j) || j.empty() || (allLeaves && !(j.is_array() && allPrimitive && j.size() > 16))) {
        out += oneLine(j);
        return;
    }
    const std::string pad(std::size_t(indent + 2), ' ');
    out += j.is_array() ? "[\n" : "{\n";
    std::size_t i = 0;
    for (auto it = j.begin(); it != j.end(); ++it, ++i) {
        const bool wrapped = j.is_array() && allPrimitive;
        if (!wrapped || i % 4 == 0) out += pad;
        if (j.is_object()) out += ordered_json(it.key()).dump() + ": ";
        pretty(*it, indent + 2, out);
        if (i + 1 < j.size()) out += wrapped && i % 4 != 3 ? ", " : ",\n";
    }
    out += '\n';
    out.append(std::size_t(indent), ' ');
    out += j.is_array() ? ']' : '}';
}

}  // namespace

ordered_json transferFunctionToJson(const TransferFunction& tf) {
    ordered_json j;
    j["format"] = kTfFormat;
    j["version"] = kTfFormatVersion;
    if (!tf.name.empty()) j["name"] = tf.name;
    ordered_json components = ordered_json::array();
    for (const TfComponent& c : tf.components) {
        ordered_json cj;
        cj["name"] = c.name;
        cj["colour"] = rgbJson(c.colour);
        if (!c.source.empty()) cj["source"] = c.source;
        cj["apex"] = c.apex;
        ordered_json points = ordered_json::array();
        for (const TfPoint& p : c.points)
            points.push_back({{"hu", clean(p.hu)}, {"opacity", clean(p.opacity)}, {"colour", rgbJson(p.colour)}});
        cj["points"] = std::move(points);
        if (!c.owned.empty()) {
            ordered_json owned = ordered_json::array();
            for (const OwnedRegion& o : c.owned) {
                ordered_json r = {clean(o.lo), clean(o.hi)};
                if (!o.allGradients()) {
                    r.push_back(clean(o.gradientLo));
                    r.push_back(o.gradientHi == INFINITY ? ordered_json() : ordered_json(o.gradientHi));
                }
                owned.push_back(std::move(r));
            }
            cj["owned"] = std::move(owned);
        }
        if (!c.gradientOpacity.empty()) {
            ordered_json g = ordered_json::array();
            for (const GradientOpacityPoint& p : c.gradientOpacity) g.push_back({clean(p.gradient), clean(p.opacity)});
            cj["gradientOpacity"] = std::move(g);
        }
        components.push_back(std::move(cj));
    }
    j["components"] = std::move(components);
    return j;
}

json tentsToJson(const std::vector<Tent>& tents) {
    json out = json::array();
    for (const Tent& t : tents)
        out.push_back({{"soi", t.name}, {"low", t.low}, {"mean", t.mean}, {"high", t.high},
                       {"source", tentSourceName(t.source)}, {"samples", t.samples}});
    return out;
}

TransferFunction transferFunctionFromJson(const json& j, const std::string& where) {
    if (!j.is_object()) throw Error("a TF file must hold a JSON object", where);
    const json& format = field(j, "format", "the TF", where);
    if (!format.is_string() || format.get<std::string>() != kTfFormat)
        throw Error(std::string("\"format\" must be \"") + kTfFormat + "\"", where);
    const json& version = field(j, "version", "the TF", where);
    if (!version.is_number_integer()) throw Error("\"version\" must be an integer", where);
    if (version.get<long long>() != kTfFormatVersion)
        throw Error("TF format version " + std::to_string(version.get<long long>()) + " is not supported (this is " +
                        std::to_string(kTfFormatVersion) + ")",
                    where);
    TransferFunction tf;
    if (j.contains("name")) tf.name = text(j["name"], "\"name\"", where);
    const json& components = field(j, "components", "the TF", where);
    if (!components.is_array()) throw Error("\"components\" must be an array", where);
    if (components.size() > kMaxTfComponents)
        throw Error("a TF has at most " + std::to_string(kMaxTfComponents) + " components, this one " +
                        std::to_string(components.size()),
                    where);
    for (std::size_t i = 0; i < components.size(); ++i)
        tf.components.push_back(componentFromJson(components[i], "components[" + std::to_string(i) + "]", where));
    validateTransferFunction(tf, where);
    return tf;
}

std::string formatTransferFunctionJson(const TransferFunction& tf) {
    validateTransferFunction(tf);
    return formatJson(transferFunctionToJson(tf));
}

TransferFunction parseTransferFunctionJson(const std::string& text, const std::string& where) {
    json j;
    try {
        j = json::parse(text);
    } catch (const json::exception& e) {
        throw Error(std::string("not valid JSON: ") + e.what(), where);
    }
    return transferFunctionFromJson(j, where);
}

void writeTransferFunctionJson(const TransferFunction& tf, const fs::path& path, bool force) {
    writeTextFileAtomically(path, formatTransferFunctionJson(tf), force);
}

TransferFunction readTransferFunctionJson(const fs::path& path) {
    return parseTransferFunctionJson(readTextFile(path), path.string());
}

std::string formatJson(const ordered_json& j) {
    std::string out;
    pretty(j, 0, out);
    return out + "\n";
}

}  // namespace cbr
