// Slicer .vp / .vp.json and ParaView colour-map JSON: the union curve out, one imported
// component in; Slicer's presets file (MRML, through expat) in only.
#include "tf/tf_exchange.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <sstream>
#include <utility>

#include <expat.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/paths.h"
#include "tf/tf_json.h"

namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;

namespace cbr {

namespace {

// Slicer's CT presets: shading on, diffuse 0.9, ambient 0.1, specular 0.2, power 10.
constexpr double kDiffuse = 0.9, kAmbient = 0.1, kSpecular = 0.2, kSpecularPower = 10;

double clean(double v) { return v == 0 ? 0.0 : v; }

std::string num(double v) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, clean(v));
    return std::string(buf, r.ptr);
}

bool endsWith(const std::string& s, const std::string& suffix) {
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string lower(std::string s) {
    for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

// The curves a single-curve format holds: opacity in TfPoint::opacity, colour in
// TfPoint::colour, and (Slicer's) one gradient opacity for the whole TF, empty for 1.
struct Curves {
    std::vector<TfPoint> opacity, colour;
    std::vector<GradientOpacityPoint> gradient;
};

// Why one gradient opacity for the whole TF cannot hold tf's gradient dimension, or
// nothing when it can: every component has the same one (the union then is the 1D union
// times that factor) and owns its intensities at every gradient.
std::optional<std::string> sharedGradientMisfit(const TransferFunction& tf) {
    const TfComponent& first = tf.components.front();
    for (const TfComponent& c : tf.components) {
        if (std::any_of(c.owned.begin(), c.owned.end(), [](const OwnedRegion& o) { return !o.allGradients(); }))
            return "component '" + c.name + "' owns intensities only over some gradients";
        if (c.gradientOpacity != first.gradientOpacity)
            return "components '" + first.name + "' and '" + c.name + "' have different gradient opacities";
    }
    return std::nullopt;
}

Curves curvesOf(const TransferFunction& tf) {
    Curves c;
    for (const TfCurvePoint& p : unionCurve(tf)) {  // validates tf, and projects it to 1D
        c.opacity.push_back({p.hu, p.value.opacity, {}});
        c.colour.push_back({p.hu, 0, p.value.colour});
    }
    if (!sharedGradientMisfit(tf)) c.gradient = tf.components.front().gradientOpacity;
    return c;
}

void sortAsSlicerDoes(std::vector<TfPoint>& pts) {
    std::stable_sort(pts.begin(), pts.end(), [](const TfPoint& a, const TfPoint& b) { return a.hu < b.hu; });
    for (std::size_t i = 1; i < pts.size(); ++i)
        if (!(pts[i].hu > pts[i - 1].hu)) pts[i].hu = std::nextafter(pts[i - 1].hu, std::numeric_limits<double>::infinity());
}

// VTK's reading of a curve: linear inside, the end values outside.
TfValue clampedAt(const TfComponent& curve, double hu) {
    if (hu <= curve.points.front().hu) return {curve.points.front().opacity, curve.points.front().colour};
    if (hu >= curve.points.back().hu) return {curve.points.back().opacity, curve.points.back().colour};
    return *evaluateComponent(curve, hu);
}

TransferFunction fromCurves(Curves c, const std::string& name, const std::string& where) {
    if (c.opacity.empty()) throw Error("the file has no scalar opacity points", where);
    if (c.colour.empty()) throw Error("the file has no colour points", where);
    for (const auto* list : {&c.opacity, &c.colour})
        for (const TfPoint& p : *list)
            if (!std::isfinite(p.hu) || !std::isfinite(p.opacity) || !std::isfinite(p.colour[0]) ||
                !std::isfinite(p.colour[1]) || !std::isfinite(p.colour[2]))
                throw Error("the file holds a non-finite value", where);
    sortAsSlicerDoes(c.opacity);
    sortAsSlicerDoes(c.colour);
    TfComponent opacity, colour;
    opacity.points = std::move(c.opacity);
    colour.points = std::move(c.colour);
    std::vector<double> xs;
    for (const TfPoint& p : opacity.points) xs.push_back(p.hu);
    for (const TfPoint& p : colour.points) xs.push_back(p.hu);
    std::sort(xs.begin(), xs.end());
    xs.erase(std::unique(xs.begin(), xs.end()), xs.end());

    TfComponent out;
    out.name = "imported";
    out.source = "import";
    for (const double x : xs) out.points.push_back({x, clampedAt(opacity, x).opacity, clampedAt(colour, x).colour});
    if (out.points.size() < 2) throw Error("the file's curves hold a single HU; a TF needs a range", where);
    const auto peak = std::max_element(out.points.begin(), out.points.end(),
                                       [](const TfPoint& a, const TfPoint& b) { return a.opacity < b.opacity; });
    out.apex = std::size_t(peak - out.points.begin());
    out.colour = peak->colour;
    out.gradientOpacity = std::move(c.gradient);
    TransferFunction tf;
    tf.name = name;
    tf.components.push_back(std::move(out));
    validateTransferFunction(tf, where);
    return tf;
}

// ---- Slicer .vp (vtkVolumeProperty as text, one property a line) ----

std::vector<std::string> splitLines(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        lines.push_back(line);
    }
    return lines;
}

// Blank-separated numbers, or nothing where a word is not a number.
std::optional<std::vector<double>> parseNumbers(const std::string& line) {
    std::vector<double> v;
    const char* p = line.data();
    const char* end = p + line.size();
    while (true) {
        while (p < end && (*p == ' ' || *p == '\t')) ++p;
        if (p == end) break;
        double x = 0;
        const auto r = std::from_chars(p, end, x);
        if (r.ec != std::errc() || (r.ptr < end && *r.ptr != ' ' && *r.ptr != '\t')) return std::nullopt;
        v.push_back(x);
        p = r.ptr;
    }
    return v;
}

std::vector<double> numbersOf(const std::string& line, const std::string& what, const std::string& where) {
    auto v = parseNumbers(line);
    if (!v) throw Error(what + ": not a list of numbers", where);
    return std::move(*v);
}

double scalarOf(const std::string& text, const std::string& label, const std::string& where) {
    const auto v = numbersOf(text, label, where);
    if (v.size() != 1 || !std::isfinite(v[0])) throw Error(label + " must hold one number", where);
    return v[0];
}

std::string lineLabel(std::size_t i, const std::string& what) { return "line " + std::to_string(i + 1) + " (" + what + ")"; }

// "count v1 v2 ...": count values in groups of `group`.
std::vector<double> countedValues(const std::string& text, const std::string& label, std::size_t group,
                                  const std::string& where) {
    auto v = numbersOf(text, label, where);
    if (v.empty()) throw Error(label + " is empty", where);
    const double count = v.front();
    v.erase(v.begin());
    if (!(count >= 0) || count != std::floor(count) || double(v.size()) != count)
        throw Error(label + ": the count " + num(count) + " does not match the " + std::to_string(v.size()) +
                        " values that follow",
                    where);
    if (v.size() % group != 0)
        throw Error(label + ": " + std::to_string(v.size()) + " values are not groups of " + std::to_string(group), where);
    return v;
}

// The gradient opacity as x, y pairs; none (a 1D TF, or one written projected to 1D) is
// constant 1, as Slicer's CT presets write it.
std::vector<double> gradientValues(const Curves& c) {
    if (c.gradient.empty()) return {0, 1, 255, 1};
    std::vector<double> v;
    for (const GradientOpacityPoint& p : c.gradient) v.insert(v.end(), {p.gradient, p.opacity});
    return v;
}

Curves curvesFromValues(const std::vector<double>& opacity, const std::vector<double>& colour) {
    Curves c;
    for (std::size_t i = 0; i < opacity.size(); i += 2) c.opacity.push_back({opacity[i], opacity[i + 1], {}});
    for (std::size_t i = 0; i < colour.size(); i += 4)
        c.colour.push_back({colour[i], 0, {colour[i + 1], colour[i + 2], colour[i + 3]}});
    return c;
}

// A gradient-opacity curve ("x y" pairs) as the TF holds it: x must not decrease, an x
// equal to the one before moves to the next double (as Slicer moves it), the part below
// gradient 0 (which VTK never looks up) is cut off at 0, and a curve that is 1 wherever
// it applies is no gradient dimension (empty).
std::vector<GradientOpacityPoint> gradientOpacityOf(const std::vector<double>& v, const std::string& label,
                                                    const std::string& where) {
    if (v.empty()) throw Error(label + " has no points", where);
    std::vector<GradientOpacityPoint> points;
    for (std::size_t i = 0; i < v.size(); i += 2) {
        if (!std::isfinite(v[i]) || !std::isfinite(v[i + 1])) throw Error(label + " holds a non-finite value", where);
        if (v[i + 1] < 0 || v[i + 1] > 1) throw Error(label + ": opacity " + num(v[i + 1]) + " outside [0,1]", where);
        if (i > 0 && v[i] < v[i - 2])
            throw Error(label + ": point " + std::to_string(i / 2 + 1) + " (x " + num(v[i]) + ") is below point " +
                            std::to_string(i / 2) + " (x " + num(v[i - 2]) + "): gradient magnitudes must not decrease",
                        where);
        double x = v[i];
        if (!points.empty() && !(x > points.back().gradient))
            x = std::nextafter(points.back().gradient, std::numeric_limits<double>::infinity());
        points.push_back({x, v[i + 1]});
    }
    const auto applied = std::find_if(points.begin(), points.end(), [](const auto& p) { return p.gradient >= 0; });
    if (applied == points.end()) {
        points = {{0, points.back().opacity}};  // the last value, held beyond
    } else if (applied != points.begin() && applied->gradient > 0) {
        const GradientOpacityPoint a = *(applied - 1), b = *applied;
        const double at0 = std::lerp(a.opacity, b.opacity, -a.gradient / (b.gradient - a.gradient));
        points.erase(points.begin(), applied);
        points.insert(points.begin(), {0, at0});
    } else {
        points.erase(points.begin(), applied);
    }
    if (std::all_of(points.begin(), points.end(), [](const auto& p) { return p.opacity == 1; })) return {};
    return points;
}

// The .vp's first six lines, in its order: interpolation, shade, diffuse, ambient,
// specular, specular power.
void setLighting(SlicerVolumeProperty& vp, const std::array<double, 6>& v, const std::array<std::string, 6>& labels,
                 const std::string& where) {
    if (v[0] != 0 && v[0] != 1) throw Error(labels[0] + " must be 0 (nearest) or 1 (linear), not " + num(v[0]), where);
    if (v[1] != 0 && v[1] != 1) throw Error(labels[1] + " must be 0 or 1, not " + num(v[1]), where);
    for (std::size_t i = 2; i < 5; ++i)
        if (v[i] < 0 || v[i] > 1) throw Error(labels[i] + " " + num(v[i]) + " is outside [0,1]", where);
    if (v[5] < 0 || v[5] > 128) throw Error(labels[5] + " " + num(v[5]) + " is outside [0,128]", where);
    vp.linearInterpolation = v[0] == 1;
    vp.shading = {v[1] == 1, v[3], v[2], v[4], v[5]};
}

std::string functionText(const std::vector<double>& values) {
    std::string s = std::to_string(values.size());
    for (const double v : values) {
        s += ' ';
        s += num(v);
    }
    return s;
}

// ---- Slicer presets (MRML) ----

using Attributes = std::vector<std::pair<std::string, std::string>>;

// The attributes of every <VolumeProperty>; expat decodes entities and normalises blanks.
struct MrmlScan {
    XML_Parser parser = nullptr;
    std::string root;
    std::vector<Attributes> properties;
    int depth = 0;
    bool outOfMemory = false;
};

void XMLCALL onStartElement(void* data, const XML_Char* name, const XML_Char** atts) {
    auto& scan = *static_cast<MrmlScan*>(data);
    try {  // no exception may cross expat's C frames
        if (scan.depth++ == 0) {
            scan.root = name;
            if (scan.root != "MRML") XML_StopParser(scan.parser, XML_FALSE);  // the caller says what it is
            return;
        }
        if (std::strcmp(name, "VolumeProperty") != 0) return;
        Attributes a;
        for (std::size_t i = 0; atts[i]; i += 2) a.emplace_back(atts[i], atts[i + 1]);
        scan.properties.push_back(std::move(a));
    } catch (const std::bad_alloc&) {
        scan.outOfMemory = true;
        XML_StopParser(scan.parser, XML_FALSE);
    }
}

void XMLCALL onEndElement(void* data, const XML_Char*) { --static_cast<MrmlScan*>(data)->depth; }

MrmlScan scanMrml(const std::string& text, const std::string& where) {
    if (text.size() > std::size_t(INT_MAX)) throw Error("the file is too large for a presets file", where);
    const std::unique_ptr<XML_ParserStruct, void (*)(XML_Parser)> parser(XML_ParserCreate("UTF-8"), XML_ParserFree);
    if (!parser) throw std::bad_alloc();
    MrmlScan scan;
    scan.parser = parser.get();
    XML_SetUserData(parser.get(), &scan);
    XML_SetElementHandler(parser.get(), onStartElement, onEndElement);
    const bool parsed = XML_Parse(parser.get(), text.data(), int(text.size()), XML_TRUE) == XML_STATUS_OK;
    if (scan.outOfMemory) throw std::bad_alloc();
    if (!scan.root.empty() && scan.root != "MRML")
        throw Error("not a 3D Slicer MRML file: its root element is <" + scan.root + ">, not <MRML>", where);
    if (!parsed)
        throw Error(std::string("not well-formed XML: ") + XML_ErrorString(XML_GetErrorCode(parser.get())) + " at line " +
                        std::to_string(XML_GetCurrentLineNumber(parser.get())),
                    where);
    if (scan.properties.empty()) throw Error("the MRML file holds no <VolumeProperty>", where);
    return scan;
}

const std::string* attribute(const Attributes& a, const std::string& key) {
    for (const auto& [k, v] : a)
        if (k == key) return &v;
    return nullptr;
}

std::string presetName(const Attributes& a) {
    const std::string* name = attribute(a, "name");
    return name ? *name : std::string();
}

std::optional<std::array<double, 2>> effectiveRangeOf(const std::string* text) {
    if (!text) return std::nullopt;
    const auto v = parseNumbers(*text);
    if (!v || v->size() != 2 || !std::isfinite((*v)[0]) || !std::isfinite((*v)[1]) || (*v)[0] > (*v)[1])
        return std::nullopt;
    return std::array<double, 2>{(*v)[0], (*v)[1]};
}

SlicerVolumeProperty presetOf(const Attributes& a, std::size_t index, const std::string& where) {
    const std::string name = presetName(a);
    if (name.empty()) throw Error("<VolumeProperty> number " + std::to_string(index + 1) + " has no name", where);
    const std::string label = "preset '" + name + "'";
    auto text = [&](const char* key) -> const std::string& {
        const std::string* v = attribute(a, key);
        if (!v) throw Error(label + " has no " + key + " attribute", where);
        return *v;
    };
    const char* keys[] = {"interpolation", "shade", "diffuse", "ambient", "specular", "specularPower"};
    std::array<double, 6> lighting{};
    std::array<std::string, 6> labels;
    for (std::size_t i = 0; i < 6; ++i) {
        labels[i] = label + " " + keys[i];
        lighting[i] = scalarOf(text(keys[i]), labels[i], where);
    }
    SlicerVolumeProperty vp;
    setLighting(vp, lighting, labels, where);
    const auto opacity = countedValues(text("scalarOpacity"), label + " scalarOpacity", 2, where);
    const auto colour = countedValues(text("colorTransfer"), label + " colorTransfer", 4, where);
    const auto gradient = countedValues(text("gradientOpacity"), label + " gradientOpacity", 2, where);
    Curves c = curvesFromValues(opacity, colour);
    c.gradient = gradientOpacityOf(gradient, label + " gradientOpacity", where);
    try {
        vp.tf = fromCurves(std::move(c), name, where);
    } catch (const Error& e) {
        throw Error(label + ": " + e.reason(), where);
    }
    vp.effectiveRange = effectiveRangeOf(attribute(a, "effectiveRange"));
    return vp;
}

// A few names to offer: those holding `wanted` (any case), else the first ones.
std::string someNames(const MrmlScan& scan, const std::string& wanted) {
    std::vector<std::string> names, close;
    for (const Attributes& a : scan.properties) {
        names.push_back(presetName(a));
        if (!wanted.empty() && lower(names.back()).find(lower(wanted)) != std::string::npos) close.push_back(names.back());
    }
    const std::vector<std::string>& offer = close.empty() ? names : close;
    std::string s;
    for (std::size_t i = 0; i < offer.size() && i < 5; ++i) s += (i ? ", " : "") + offer[i];
    return s + (offer.size() > 5 ? ", ..." : "");
}

// `name` empty: the file's only preset.
SlicerVolumeProperty selectPreset(const std::string& text, const std::string& name, const std::string& where) {
    const MrmlScan scan = scanMrml(text, where);
    const std::size_t count = scan.properties.size();
    if (name.empty()) {
        if (count == 1) return presetOf(scan.properties[0], 0, where);
        throw Error("the file holds " + std::to_string(count) + " presets; name one as <file>#<name> (" +
                        someNames(scan, "") + ")",
                    where);
    }
    std::vector<std::size_t> hits;
    for (std::size_t i = 0; i < count; ++i)
        if (presetName(scan.properties[i]) == name) hits.push_back(i);
    if (hits.size() > 1) throw Error(std::to_string(hits.size()) + " presets are named '" + name + "'", where);
    if (hits.empty())
        throw Error("no preset named '" + name + "' among the file's " + std::to_string(count) + " (" +
                        someNames(scan, name) + ")",
                    where);
    return presetOf(scan.properties[hits[0]], hits[0], where);
}

// "presets.xml#CT-AAA" -> the file and the preset's name; a file that exists is taken whole.
struct PresetRef {
    fs::path file;
    std::optional<std::string> preset;
};

// The split alone, by the name's first '#'.
PresetRef splitPresetRef(const fs::path& path) {
    const std::string name = path.filename().string();
    const auto hash = name.find('#');
    if (hash == std::string::npos) return {path, std::nullopt};
    PresetRef ref{path.parent_path() / name.substr(0, hash), name.substr(hash + 1)};
    if (ref.preset->empty()) throw Error("no preset name after '#'", path.string());
    return ref;
}

PresetRef presetRef(const fs::path& path) {
    std::error_code ec;
    if (fs::exists(path, ec)) return {path, std::nullopt};
    return splitPresetRef(path);
}

// ---- JSON helpers ----

json parseJson(const std::string& text, const std::string& where) {
    try {
        return json::parse(text);
    } catch (const json::exception& e) {
        throw Error(std::string("not valid JSON: ") + e.what(), where);
    }
}

const json& member(const json& obj, const std::string& key, const std::string& path, const std::string& where) {
    if (!obj.is_object()) throw Error(path + " must be an object", where);
    if (!obj.contains(key)) throw Error(path + " has no \"" + key + "\"", where);
    return obj[key];
}

double numberAt(const json& v, const std::string& path, const std::string& where) {
    if (!v.is_number()) throw Error(path + " must be a number", where);
    return v.get<double>();
}

const json& arrayAt(const json& v, const std::string& path, const std::string& where) {
    if (!v.is_array()) throw Error(path + " must be an array", where);
    return v;
}

ordered_json vpPoint(double x) { return ordered_json{{"x", clean(x)}}; }

ordered_json slicerFunction(const char* type, const std::vector<ordered_json>& points) {
    ordered_json f;
    f["type"] = type;
    f["points"] = points;
    return f;
}

std::vector<TfPoint> slicerPoints(const json& function, bool colour, const std::string& path, const std::string& where) {
    const json& points = arrayAt(member(function, "points", path, where), path + ".points", where);
    std::vector<TfPoint> out;
    for (std::size_t i = 0; i < points.size(); ++i) {
        const std::string pp = path + ".points[" + std::to_string(i) + "]";
        TfPoint p;
        p.hu = numberAt(member(points[i], "x", pp, where), pp + ".x", where);
        if (colour) {
            const json& c = arrayAt(member(points[i], "color", pp, where), pp + ".color", where);
            if (c.size() != 3) throw Error(pp + ".color must hold 3 numbers", where);
            for (int k = 0; k < 3; ++k) p.colour[k] = numberAt(c[k], pp + ".color", where);
        } else {
            p.opacity = numberAt(member(points[i], "y", pp, where), pp + ".y", where);
        }
        for (const char* key : {"midpoint", "sharpness"})
            if (points[i].contains(key)) numberAt(points[i][key], pp + "." + key, where);
        out.push_back(p);
    }
    return out;
}

std::vector<double> flatNumbers(const json& obj, const std::string& key, std::size_t group, const std::string& path,
                                const std::string& where) {
    const json& a = arrayAt(member(obj, key, path, where), path + "." + key, where);
    std::vector<double> v;
    for (std::size_t i = 0; i < a.size(); ++i)
        v.push_back(numberAt(a[i], path + "." + key + "[" + std::to_string(i) + "]", where));
    if (v.size() % group != 0)
        throw Error(path + "." + key + " holds " + std::to_string(v.size()) + " numbers, not groups of " +
                        std::to_string(group),
                    where);
    return v;
}

std::string stemWithout(const fs::path& path, TfFormat f) {
    const std::string name = path.filename().string();
    const auto exts = f == TfFormat::slicerVpJson ? std::vector<std::string>{".vp.json", ".json"}
                                                  : std::vector<std::string>{".vp", ".txt"};
    for (const std::string& ext : exts)
        if (endsWith(lower(name), ext)) return name.substr(0, name.size() - ext.size());
    return name;
}

struct LoadedFile {
    PresetRef ref;
    std::string text, where;
    TfFormat format;
};

void checkPresetRef(const LoadedFile& f) {
    if (f.ref.preset && f.format != TfFormat::slicerPresets)
        throw Error("'#" + *f.ref.preset + "' names a preset, and only a Slicer presets file (MRML) holds presets",
                    f.where);
}

LoadedFile loadTfFile(const fs::path& path, std::optional<TfFormat> format) {
    LoadedFile f{presetRef(path), {}, {}, TfFormat::cbrtf};
    f.text = readTextFile(f.ref.file);
    f.where = f.ref.file.string();
    f.format = format ? *format : detectTfFormat(f.ref.file, f.text);
    checkPresetRef(f);
    return f;
}

// A .vp or one preset.
SlicerVolumeProperty slicerPropertyOf(const LoadedFile& f) {
    if (f.format == TfFormat::slicerPresets) return selectPreset(f.text, f.ref.preset.value_or(""), f.where);
    SlicerVolumeProperty vp = slicerVolumePropertyFromVp(f.text, f.where);
    vp.tf.name = stemWithout(f.ref.file, f.format);
    return vp;
}

}  // namespace

std::string tfFormatName(TfFormat f) {
    switch (f) {
        case TfFormat::cbrtf: return "cbrtf";
        case TfFormat::slicerVp: return "slicer-vp";
        case TfFormat::slicerVpJson: return "slicer-vp-json";
        case TfFormat::slicerPresets: return "slicer-presets";
        case TfFormat::paraview: return "paraview";
        case TfFormat::paraview2d: return "paraview-2d";
    }
    return "cbrtf";
}

TfFormat parseTfFormat(const std::string& name) {
    for (const TfFormat f : {TfFormat::cbrtf, TfFormat::slicerVp, TfFormat::slicerVpJson, TfFormat::slicerPresets,
                             TfFormat::paraview, TfFormat::paraview2d})
        if (tfFormatName(f) == name) return f;
    throw Error("unknown TF format '" + name +
                "' (cbrtf, slicer-vp, slicer-vp-json, slicer-presets, paraview, paraview-2d)");
}

TfFormat tfFormatForPath(const fs::path& path) {
    const std::string name = lower(path.filename().string());
    if (endsWith(name, ".vp") || endsWith(name, ".txt")) return TfFormat::slicerVp;
    if (endsWith(name, ".vp.json")) return TfFormat::slicerVpJson;
    if (endsWith(name, ".pvsm")) return TfFormat::paraview2d;
    return TfFormat::cbrtf;
}

TfFormat detectTfFormat(const fs::path& path, const std::string& text) {
    if (const TfFormat byName = tfFormatForPath(path); byName != TfFormat::cbrtf) return byName;
    const auto first = text.find_first_not_of(" \t\r\n");
    const bool xml = first != std::string::npos && text[first] == '<';
    if (xml && (text.find("<GenericParaViewApplication") != std::string::npos ||
                text.find("<ServerManagerState") != std::string::npos))
        return TfFormat::paraview2d;
    if (endsWith(lower(path.filename().string()), ".xml") || xml) return TfFormat::slicerPresets;
    const json j = json::parse(text, nullptr, false);
    if (j.is_array() || (j.is_object() && j.contains("RGBPoints"))) return TfFormat::paraview;
    if (j.is_object() && j.contains("volumeProperties")) return TfFormat::slicerVpJson;
    return TfFormat::cbrtf;
}

std::string toSlicerVp(const TransferFunction& tf) {
    const Curves c = curvesOf(tf);
    std::vector<double> opacity, colour;
    for (const TfPoint& p : c.opacity) opacity.insert(opacity.end(), {p.hu, p.opacity});
    for (const TfPoint& p : c.colour) colour.insert(colour.end(), {p.hu, p.colour[0], p.colour[1], p.colour[2]});
    std::string s;
    s += "1\n";  // linear interpolation
    s += "1\n";  // shading
    s += num(kDiffuse) + "\n" + num(kAmbient) + "\n" + num(kSpecular) + "\n" + num(kSpecularPower) + "\n";
    s += functionText(opacity) + "\n";
    s += functionText(gradientValues(c)) + "\n";
    s += functionText(colour) + "\n";
    return s;
}

TransferFunction fromSlicerVp(const std::string& text, const std::string& where) {
    return slicerVolumePropertyFromVp(text, where).tf;
}

SlicerVolumeProperty slicerVolumePropertyFromVp(const std::string& text, const std::string& where) {
    const std::vector<std::string> lines = splitLines(text);
    if (lines.size() < 9)
        throw Error("a volume property file has 9 lines, this one " + std::to_string(lines.size()), where);
    for (std::size_t i = 9; i < lines.size(); ++i)
        if (lines[i].find_first_not_of(" \t") != std::string::npos)
            throw Error("unexpected content after line 9 (line " + std::to_string(i + 1) + ")", where);
    const char* scalars[] = {"interpolation type", "shading", "diffuse", "ambient", "specular", "specular power"};
    std::array<double, 6> lighting{};
    std::array<std::string, 6> labels;
    for (std::size_t i = 0; i < 6; ++i) {
        labels[i] = lineLabel(i, scalars[i]);
        lighting[i] = scalarOf(lines[i], labels[i], where);
    }
    SlicerVolumeProperty vp;
    setLighting(vp, lighting, labels, where);
    const auto opacity = countedValues(lines[6], lineLabel(6, "scalar opacity"), 2, where);
    const auto gradient = countedValues(lines[7], lineLabel(7, "gradient opacity"), 2, where);
    const auto colour = countedValues(lines[8], lineLabel(8, "colour transfer function"), 4, where);
    Curves c = curvesFromValues(opacity, colour);
    c.gradient = gradientOpacityOf(gradient, lineLabel(7, "gradient opacity"), where);
    vp.tf = fromCurves(std::move(c), "", where);
    return vp;
}

std::string toSlicerVpJson(const TransferFunction& tf) {
    const Curves c = curvesOf(tf);
    std::vector<ordered_json> rgb, opacity, gradient;
    for (const TfPoint& p : c.colour) {
        ordered_json q = vpPoint(p.hu);
        q["color"] = {clean(p.colour[0]), clean(p.colour[1]), clean(p.colour[2])};
        q["midpoint"] = 0.5;
        q["sharpness"] = 0.0;
        rgb.push_back(std::move(q));
    }
    for (const TfPoint& p : c.opacity) {
        ordered_json q = vpPoint(p.hu);
        q["y"] = clean(p.opacity);
        q["midpoint"] = 0.5;
        q["sharpness"] = 0.0;
        opacity.push_back(std::move(q));
    }
    const std::vector<double> g = gradientValues(c);
    for (std::size_t i = 0; i < g.size(); i += 2) {
        ordered_json q = vpPoint(g[i]);
        q["y"] = clean(g[i + 1]);
        q["midpoint"] = 0.5;
        q["sharpness"] = 0.0;
        gradient.push_back(std::move(q));
    }

    ordered_json component;
    component["componentWeight"] = 1.0;
    component["shade"] = true;
    component["lighting"] = {{"diffuse", kDiffuse}, {"ambient", kAmbient}, {"specular", kSpecular},
                             {"specularPower", kSpecularPower}};
    component["disableGradientOpacity"] = false;
    component["scalarOpacityUnitDistance"] = 1.0;  // the lookup table's opacity is per mm
    component["rgbTransferFunction"] = slicerFunction("colorTransferFunction", rgb);
    component["scalarOpacity"] = slicerFunction("piecewiseLinearFunction", opacity);
    component["gradientOpacity"] = slicerFunction("piecewiseLinearFunction", gradient);

    ordered_json property;
    property["effectiveRange"] = {clean(c.opacity.front().hu), clean(c.opacity.back().hu)};
    property["isoSurfaceValues"] = ordered_json::array();
    property["independentComponents"] = true;
    property["interpolationType"] = "linear";
    property["useClippedVoxelIntensity"] = false;
    property["scatteringAnisotropy"] = 0.0;
    property["components"] = ordered_json::array({component});

    ordered_json j;
    j["@schema"] = kSlicerVolumePropertySchema;
    j["volumeProperties"] = ordered_json::array({property});
    return formatJson(j);
}

TransferFunction fromSlicerVpJson(const std::string& text, const std::string& where) {
    const json j = parseJson(text, where);
    if (!j.is_object()) throw Error("a Slicer volume property file must hold a JSON object", where);
    const json& properties = arrayAt(member(j, "volumeProperties", "the file", where), "\"volumeProperties\"", where);
    if (properties.empty()) throw Error("\"volumeProperties\" is empty", where);
    const json& components =
        arrayAt(member(properties[0], "components", "volumeProperties[0]", where), "volumeProperties[0].components", where);
    if (components.empty()) throw Error("volumeProperties[0].components is empty", where);
    const std::string path = "volumeProperties[0].components[0]";
    const json& component = components[0];
    Curves c;
    c.opacity = slicerPoints(member(component, "scalarOpacity", path, where), false, path + ".scalarOpacity", where);
    c.colour =
        slicerPoints(member(component, "rgbTransferFunction", path, where), true, path + ".rgbTransferFunction", where);
    // Optional in Slicer's schema, and off where the component disables it.
    bool disabled = false;
    if (component.contains("disableGradientOpacity")) {
        if (!component["disableGradientOpacity"].is_boolean())
            throw Error(path + ".disableGradientOpacity must be true or false", where);
        disabled = component["disableGradientOpacity"].get<bool>();
    }
    if (component.contains("gradientOpacity") && !disabled) {
        const std::string gp = path + ".gradientOpacity";
        std::vector<double> v;
        for (const TfPoint& p : slicerPoints(component["gradientOpacity"], false, gp, where))
            v.insert(v.end(), {p.hu, p.opacity});
        c.gradient = gradientOpacityOf(v, gp, where);
    }
    return fromCurves(std::move(c), "", where);
}

std::string toParaViewJson(const TransferFunction& tf) {
    const Curves c = curvesOf(tf);
    ordered_json points = ordered_json::array(), rgb = ordered_json::array();
    for (const TfPoint& p : c.opacity)
        for (const double v : {clean(p.hu), clean(p.opacity), 0.5, 0.0}) points.push_back(v);
    for (const TfPoint& p : c.colour)
        for (const double v : {clean(p.hu), clean(p.colour[0]), clean(p.colour[1]), clean(p.colour[2])}) rgb.push_back(v);
    ordered_json preset;
    preset["ColorSpace"] = "RGB";
    preset["Name"] = tf.name.empty() ? "cbrtf" : tf.name;
    preset["Points"] = std::move(points);
    preset["RGBPoints"] = std::move(rgb);
    return formatJson(ordered_json::array({preset}));
}

TransferFunction fromParaViewJson(const std::string& text, const std::string& where) {
    const json j = parseJson(text, where);
    if (j.is_array() && j.empty()) throw Error("the preset list is empty", where);
    const json& preset = j.is_array() ? j[0] : j;
    const std::string path = j.is_array() ? "preset[0]" : "the preset";
    if (!preset.is_object()) throw Error(path + " must be an object", where);
    std::string name;
    if (preset.contains("Name")) {
        if (!preset["Name"].is_string()) throw Error(path + ".Name must be a string", where);
        name = preset["Name"].get<std::string>();
    }
    if (preset.contains("ColorSpace") && !preset["ColorSpace"].is_string())
        throw Error(path + ".ColorSpace must be a string", where);
    if (!preset.contains("Points")) throw Error(path + " has no opacity \"Points\" (a colour-only preset)", where);
    const auto opacity = flatNumbers(preset, "Points", 4, path, where);
    const auto colour = flatNumbers(preset, "RGBPoints", 4, path, where);
    Curves c;
    for (std::size_t i = 0; i < opacity.size(); i += 4) c.opacity.push_back({opacity[i], opacity[i + 1], {}});
    for (std::size_t i = 0; i < colour.size(); i += 4)
        c.colour.push_back({colour[i], 0, {colour[i + 1], colour[i + 2], colour[i + 3]}});
    return fromCurves(std::move(c), name, where);
}

namespace {

// vtkPVTransferFunction2DBox draws a box into a 128-texel square, alpha Gaussian about the
// middle with sigma = GaussianSigmaFactor (30) / 100 of the texture's size.
constexpr double kBoxSigma = 0.3;
// A band over every gradient reaches this many image heights beyond either edge.
constexpr double kFlatReach = 10;

// The mean of the box's Gaussian factor over [lo, hi] (the part of the box inside the
// image), the box spanning [boxLo, boxHi] along the same axis.
double gaussianMean(double boxLo, double boxHi, double lo, double hi) {
    const double size = boxHi - boxLo, centre = (boxLo + boxHi) / 2;
    const double u0 = (lo - centre) / size, u1 = (hi - centre) / size, k = 1 / (kBoxSigma * std::sqrt(2.0));
    return kBoxSigma * std::sqrt(std::acos(-1.0) / 2) * (std::erf(u1 * k) - std::erf(u0 * k)) / (u1 - u0);
}

void validateParaViewVolume(const ParaViewVolume& v, const std::string& where) {
    if (v.array.empty()) throw Error("the ParaView array name is empty", where);
    const bool finite = std::isfinite(v.huMin) && std::isfinite(v.huMax) && std::isfinite(v.meanSpacingMm) &&
                        std::isfinite(v.sampleDistanceMm);
    if (!finite || !(v.huMax > v.huMin))
        throw Error("the volume's range of values (" + num(v.huMin) + " .. " + num(v.huMax) + ") is empty", where);
    if (!(v.meanSpacingMm > 0) || !(v.sampleDistanceMm > 0))
        throw Error("the volume's spacing or sample distance is not > 0", where);
}

// tf's 1D union at gradient g: each component restricted to the HU intervals it owns at g
// (dropped where it owns none there), its opacities times its gradient factor at g.
std::optional<TransferFunction> sliceAtGradient(const TransferFunction& tf, double g) {
    TransferFunction slice;
    for (const TfComponent& c : tf.components) {
        TfComponent s = c;
        s.owned.clear();
        for (const OwnedRegion& o : c.owned)
            if (o.gradientLo <= g && g < o.gradientHi) s.owned.push_back({o.lo, o.hi});
        if (!c.owned.empty() && s.owned.empty()) continue;
        const double factor = gradientFactor(c, g);
        for (TfPoint& p : s.points) p.opacity *= factor;
        s.gradientOpacity.clear();
        slice.components.push_back(std::move(s));
    }
    if (slice.components.empty()) return std::nullopt;
    return slice;
}

// The gradients (HU/mm) where tf's gradient dimension changes its rule, from 0 to `top`.
std::vector<double> bandEdges(const TransferFunction& tf, double top) {
    std::vector<double> edges{0, top};
    for (const TfComponent& c : tf.components) {
        for (const OwnedRegion& o : c.owned)
            for (const double g : {o.gradientLo, o.gradientHi}) edges.push_back(g);
        for (const GradientOpacityPoint& p : c.gradientOpacity) edges.push_back(p.gradient);
    }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::remove_if(edges.begin(), edges.end(), [top](double g) { return !(g >= 0 && g <= top); }),
                edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    return edges;
}

std::string xmlAttribute(const std::string& s) {
    std::string out;
    for (const char c : s) {
        switch (c) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            default: out += c;
        }
    }
    return out;
}

// One ServerManagerState property of numbers, as ParaView writes them.
std::string stateProperty(const std::string& name, const std::vector<double>& values) {
    std::string s = "      <Property name=\"" + name + "\" id=\"1." + name + "\" number_of_elements=\"" +
                    std::to_string(values.size()) + "\">\n";
    for (std::size_t i = 0; i < values.size(); ++i)
        s += "        <Element index=\"" + std::to_string(i) + "\" value=\"" + num(values[i]) + "\"/>\n";
    return s + "      </Property>\n";
}

}  // namespace

double paraViewGradientTop(const ParaViewVolume& v) { return 0.25 * (v.huMax - v.huMin) / v.meanSpacingMm; }

double paraViewSampleDistance(const std::array<double, 3>& spacingMm, const std::array<int, 3>& dims) {
    const double cells = double(dims[0] - 1) * double(dims[1] - 1) * double(dims[2] - 1);
    const double perAxis = std::pow(cells, 0.333);  // VTK's own 0.333
    const double half = (spacingMm[0] + spacingMm[1] + spacingMm[2]) / 6;
    return perAxis < 100 ? half * (0.01 + 0.99 * perAxis / 100) : half;
}

std::vector<ParaViewBox> paraView2dBoxes(const TransferFunction& tf, const ParaViewVolume& v, const std::string& where) {
    validateTransferFunction(tf, where);
    validateParaViewVolume(v, where);
    const double top = paraViewGradientTop(v);
    const double column = (v.huMax - v.huMin) / kParaView2dImage[0];
    const std::vector<double> edges = bandEdges(tf, top);
    std::vector<ParaViewBox> boxes;
    for (std::size_t b = 0; b + 1 < edges.size(); ++b) {
        const double g0 = edges[b], g1 = edges[b + 1];
        const auto slice = sliceAtGradient(tf, (g0 + g1) / 2);
        if (!slice) continue;
        // Mirrored at an edge of the image, so the Gaussian peaks there (see the header).
        const bool fromZero = g0 == 0, toTop = g1 == top;
        const double boxLo = fromZero && toTop ? -kFlatReach * top : fromZero ? -g1 : g0;
        const double boxHi = fromZero && toTop ? (kFlatReach + 1) * top : toTop ? 2 * top - g0 : g1;
        const double yMean = gaussianMean(boxLo, boxHi, g0, g1);
        const std::vector<TfCurvePoint> curve = unionCurve(*slice);
        for (std::size_t i = 0; i + 1 < curve.size(); ++i) {
            const TfCurvePoint &p = curve[i], &q = curve[i + 1];
            const double a = p.value.opacity, c = q.value.opacity;
            // ParaView draws nothing of a box narrower than a column.
            if (a + c == 0 || q.hu - p.hu < column || q.hu <= v.huMin || p.hu >= v.huMax) continue;
            const double xMean = gaussianMean(p.hu, q.hu, std::max(p.hu, v.huMin), std::min(q.hu, v.huMax));
            const double perSample = 1 - std::pow(1 - (a + c) / 2, v.sampleDistanceMm);  // cbrtf's is per mm
            ParaViewBox box{p.hu, boxLo, q.hu - p.hu, boxHi - boxLo, {}, std::min(1.0, perSample / (xMean * yMean))};
            // Linear colour and opacity: the colour's mean weighted by the opacity.
            for (int k = 0; k < 3; ++k)
                box.colour[k] = (p.value.colour[k] * (2 * a + c) + q.value.colour[k] * (a + 2 * c)) / (3 * (a + c));
            boxes.push_back(box);
        }
    }
    return boxes;
}

std::string toParaView2dState(const TransferFunction& tf, const ParaViewVolume& v, const std::string& where) {
    std::vector<double> values;
    for (const ParaViewBox& b : paraView2dBoxes(tf, v, where))
        values.insert(values.end(),
                      {b.hu, b.gradient, b.width, b.height, b.colour[0], b.colour[1], b.colour[2], b.alpha});
    std::string s = "<GenericParaViewApplication>\n  <ServerManagerState version=\"5.11.0\">\n";
    // No TF name here: a comment cannot hold every name ("--").
    s += "    <!-- cbrtf's 2D TF for a volume of values " + num(v.huMin) + " .. " + num(v.huMax) + ", mean spacing " +
         num(v.meanSpacingMm) + " mm, sampled every " + num(v.sampleDistanceMm) + " mm -->\n";
    s += "    <Proxy group=\"transfer_2d_functions\" type=\"TransferFunction2D\" id=\"1\" servers=\"21\">\n";
    s += stateProperty("AutomaticRescaleRangeMode", {-1});  // "Never": the boxes are in the volume's units
    s += stateProperty("Boxes", values);
    s += stateProperty("OutputDimensions", {double(kParaView2dImage[0]), double(kParaView2dImage[1])});
    s += stateProperty("Range", {v.huMin, v.huMax, 0, paraViewGradientTop(v)});
    s += stateProperty("ScalarRangeInitialized", {1});
    s += "    </Proxy>\n    <ProxyCollection name=\"transfer_2d_functions\">\n";
    s += "      <Item id=\"1\" name=\"" + xmlAttribute(v.array) + ".TransferFunction2D\" logname=\"tf2d-for-" +
         xmlAttribute(v.array) + "\"/>\n";
    s += "    </ProxyCollection>\n  </ServerManagerState>\n</GenericParaViewApplication>\n";
    return s;
}

void exportParaView2d(const TransferFunction& tf, const ParaViewVolume& v, const fs::path& path, bool force) {
    writeTextFileAtomically(path, toParaView2dState(tf, v, path.string()), force);
}

std::optional<std::string> exportWarning(const TransferFunction& tf, TfFormat format) {
    validateTransferFunction(tf);
    const std::string written = ": the file holds the TF projected to 1D, with gradient opacity 1";
    switch (format) {
        case TfFormat::cbrtf:
        case TfFormat::slicerPresets: break;
        case TfFormat::slicerVp:
        case TfFormat::slicerVpJson:
            if (const auto why = sharedGradientMisfit(tf))
                return "a Slicer volume property has one gradient opacity for the whole TF, and " + *why + written;
            break;
        case TfFormat::paraview:
            if (hasGradientDimension(tf)) return "ParaView's colour-map JSON has no gradient dimension" + written;
            break;
        case TfFormat::paraview2d: break;
    }
    return std::nullopt;
}

std::optional<std::string> exportTransferFunction(const TransferFunction& tf, const fs::path& path, TfFormat format,
                                                  bool force) {
    std::string text;
    switch (format) {
        case TfFormat::cbrtf: text = formatTransferFunctionJson(tf); break;
        case TfFormat::slicerVp: text = toSlicerVp(tf); break;
        case TfFormat::slicerVpJson: text = toSlicerVpJson(tf); break;
        case TfFormat::slicerPresets:
            throw Error("cbrtf does not write Slicer presets files; write a .vp (slicer-vp), which Slicer loads",
                        path.string());
        case TfFormat::paraview: text = toParaViewJson(tf); break;
        case TfFormat::paraview2d:
            throw Error("a ParaView 2D TF is made for one volume's ranges: give the volume (--volume)", path.string());
    }
    writeTextFileAtomically(path, text, force);
    return exportWarning(tf, format);
}

std::vector<SlicerVolumeProperty> slicerPresetsFromXml(const std::string& text, const std::string& where) {
    const MrmlScan scan = scanMrml(text, where);
    std::vector<SlicerVolumeProperty> out;
    for (std::size_t i = 0; i < scan.properties.size(); ++i) out.push_back(presetOf(scan.properties[i], i, where));
    return out;
}

SlicerVolumeProperty slicerPresetFromXml(const std::string& text, const std::string& name, const std::string& where) {
    if (name.empty()) throw Error("an empty preset name", where);
    return selectPreset(text, name, where);
}

namespace {

TransferFunction transferFunctionOf(const LoadedFile& f) {
    switch (f.format) {
        case TfFormat::cbrtf: return parseTransferFunctionJson(f.text, f.where);
        case TfFormat::slicerVp:
        case TfFormat::slicerPresets: return slicerPropertyOf(f).tf;
        case TfFormat::slicerVpJson: {
            TransferFunction tf = fromSlicerVpJson(f.text, f.where);
            tf.name = stemWithout(f.ref.file, f.format);
            return tf;
        }
        case TfFormat::paraview: return fromParaViewJson(f.text, f.where);
        case TfFormat::paraview2d:
            throw Error("cbrtf writes ParaView state files (paraview-2d) but does not read them", f.where);
    }
    throw Error("unknown TF format", f.where);
}

}  // namespace

TransferFunction importTransferFunction(const fs::path& path, std::optional<TfFormat> format) {
    return transferFunctionOf(loadTfFile(path, format));
}

TransferFunction importTransferFunctionText(const std::string& text, const std::string& fileName) {
    // Only the name's last part counts, and nothing is looked up on disk: the text is all.
    const std::string name = fs::path(fileName).filename().string();
    if (name.empty()) throw Error("no file name", "file");
    LoadedFile f{splitPresetRef(name), text, name, TfFormat::cbrtf};
    f.format = detectTfFormat(f.ref.file, f.text);
    checkPresetRef(f);
    return transferFunctionOf(f);
}

ImportedTf importTransferFunctionAndLighting(const fs::path& path, std::optional<TfFormat> format) {
    const LoadedFile f = loadTfFile(path, format);
    if (f.format != TfFormat::slicerVp && f.format != TfFormat::slicerPresets) return {transferFunctionOf(f), std::nullopt};
    SlicerVolumeProperty p = slicerPropertyOf(f);
    return {std::move(p.tf), p.shading};
}

SlicerVolumeProperty importSlicerVolumeProperty(const fs::path& path) {
    const LoadedFile f = loadTfFile(path, std::nullopt);
    if (f.format != TfFormat::slicerVp && f.format != TfFormat::slicerPresets)
        throw Error("lighting is read from a Slicer .vp or presets file, and this is a " + tfFormatName(f.format) + " file",
                    f.where);
    return slicerPropertyOf(f);
}

std::vector<SlicerVolumeProperty> readSlicerPresets(const fs::path& path) {
    return slicerPresetsFromXml(readTextFile(path), path.string());
}

}  // namespace cbr
