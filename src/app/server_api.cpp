// The endpoints of `cbrtf serve` as pure functions over the loaded KB and volume cache.
#include "app/server_api.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>

#include <nlohmann/json.hpp>

#include "design/design_json.h"
#include "design/tf_design.h"
#include "design/view.h"
#include "render/camera.h"
#include "render/plane_image.h"
#include "render/png_image.h"
#include "render/raycaster.h"
#include "volume/soi_colours.h"
#include "tf/targets.h"
#include "tf/tf_exchange.h"
#include "tf/tf_json.h"
#include "volume/dataset.h"
#include "volume/dicom_series.h"
#include "volume/volume_io.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace cbr {

namespace {

constexpr double kHistogramLo = -1024, kHistogramBinWidth = 16;
constexpr int kHistogramBins = 256;  // -1024..3071 HU, the range of 12-bit CT

// The match figures' slice pictures: soft-tissue window, small enough to send ten inline.
constexpr Window kPlaneWindow{40, 400};
constexpr int kPlaneSide = 192;

// The largest image side the API renders: larger ones cost seconds and hundreds of MB.
constexpr int kMaxRenderSide = 2048;

// JSON text that stays valid whatever bytes a client sent (they are echoed in errors).
std::string dumped(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

bool validUtf8(const std::string& text) {
    try {
        (void)json(text).dump();
        return true;
    } catch (const json::type_error&) {
        return false;
    }
}

bool isCtFile(const fs::path& p) {
    const std::string name = p.filename().string();
    for (const char* ext : {".nii.gz", ".nii", ".nrrd", ".nhdr", ".mha", ".mhd"})
        if (name.size() > std::string(ext).size() && name.ends_with(ext)) return true;
    return false;
}

// Label images named in a folder's labels.json are not CTs to show.
std::set<fs::path> labelFiles(const fs::path& folder) {
    std::set<fs::path> out;
    try {
        for (const CaseSpec& c : discoverCases(folder))
            if (!c.labels.empty()) out.insert(fs::weakly_canonical(c.labels));
    } catch (const Error&) {  // a malformed labels.json hides nothing
    }
    return out;
}

json parseBody(const std::string& body) {
    try {
        json j = json::parse(body);
        if (!j.is_object()) throw Error("the request body must be a JSON object", "body");
        return j;
    } catch (const json::parse_error& e) {
        throw Error(std::string("malformed JSON: ") + e.what(), "body");
    }
}

const json& field(const json& j, const std::string& key) {
    const auto it = j.find(key);
    if (it == j.end()) throw Error("missing field", key);
    return *it;
}

double number(const json& j, const std::string& key) {
    const json& v = field(j, key);
    if (!v.is_number() || !std::isfinite(v.get<double>())) throw Error("must be a finite number", key);
    return v.get<double>();
}

double numberOr(const json& j, const std::string& key, double fallback) {
    return j.contains(key) ? number(j, key) : fallback;
}

std::string text(const json& j, const std::string& key) {
    const json& v = field(j, key);
    if (!v.is_string()) throw Error("must be a string", key);
    return v.get<std::string>();
}

std::string textOr(const json& j, const std::string& key) { return j.contains(key) ? text(j, key) : ""; }

bool flagOr(const json& j, const std::string& key, bool fallback) {
    if (!j.contains(key)) return fallback;
    if (!j[key].is_boolean()) throw Error("must be true or false", key);
    return j[key].get<bool>();
}

int integer(const json& j, const std::string& key) {
    const double v = number(j, key);
    if (v != std::floor(v) || std::abs(v) > 1e6) throw Error("must be an integer", key);
    return int(v);
}

Vec3 point(const json& j, const std::string& key) {
    const json& v = field(j, key);
    if (!v.is_array() || v.size() != 3) throw Error("must be [x, y, z] in mm", key);
    double c[3];
    for (int a = 0; a < 3; ++a) {
        if (!v[a].is_number() || !std::isfinite(v[a].get<double>())) throw Error("must be [x, y, z] in mm", key);
        c[a] = v[a].get<double>();
    }
    return {c[0], c[1], c[2]};
}

json vec(Vec3 v) { return {v.x, v.y, v.z}; }

// {azimuth, elevation, roll?, zoom?, width, height, perspective?} -> a validated Camera,
// framed on the volume's body.
Camera camera(const json& j, const ServedVolume& v) {
    const json& c = field(j, "camera");
    if (!c.is_object()) throw Error("must be an object", "camera");
    CameraSpec s;
    s.azimuthDeg = numberOr(c, "azimuth", 0);
    s.elevationDeg = numberOr(c, "elevation", 0);
    s.rollDeg = numberOr(c, "roll", 0);
    s.zoom = numberOr(c, "zoom", 1);
    s.width = integer(c, "width");
    s.height = integer(c, "height");
    if (s.width > kMaxRenderSide) throw Error("must be at most " + std::to_string(kMaxRenderSide) + " pixels", "camera.width");
    if (s.height > kMaxRenderSide) throw Error("must be at most " + std::to_string(kMaxRenderSide) + " pixels", "camera.height");
    if (c.contains("perspective")) {
        if (!c["perspective"].is_boolean()) throw Error("must be true or false", "camera.perspective");
        if (c["perspective"].get<bool>()) s.projection = Projection::perspective;
    }
    try {
        return makeCamera(v.ct.geom, s, viewBoxOf(v.body));
    } catch (const Error& e) {
        throw Error(e.reason(), "camera." + e.where());
    }
}

TransferFunction transferFunction(const json& j) {
    const json& tf = field(j, "tf");
    if (!tf.is_object()) throw Error("must be a cbrtf TF JSON object", "tf");
    return transferFunctionFromJson(tf, "tf");
}

ApiResponse jsonResponse(const json& j) { return {200, kJsonType, dumped(j), {}}; }

// Maps what an endpoint throws to a status: ApiError its own, a cbr::Error (bad input) 400,
// a JSON access error 400, anything else 500.
template <class F>
ApiResponse answer(F&& f) {
    try {
        return f();
    } catch (const ApiError& e) {
        return errorResponse(e.status(), e.what());
    } catch (const Error& e) {
        return errorResponse(400, e.what());
    } catch (const json::exception& e) {
        return errorResponse(400, e.what());
    } catch (const std::exception& e) {
        return errorResponse(500, e.what());
    } catch (...) {
        return errorResponse(500, "unknown failure");
    }
}

}  // namespace

ApiResponse errorResponse(int status, const std::string& message) {
    return {status, kJsonType, dumped(json{{"error", message}}), {}};
}

ServerApi::ServerApi(const fs::path& kbPath, const std::vector<fs::path>& dataDirs) : context_(openQueryContext(kbPath)) {
    const KbStore& kb = context_.kb;

    for (const fs::path& dir : dataDirs) {
        std::error_code ec;
        if (!fs::is_directory(dir, ec)) throw Error("not a folder", dir.string());
        fs::path prefix;
        if (dataDirs.size() > 1) {
            const fs::path folder = fs::weakly_canonical(dir);
            prefix = folder.filename().empty() ? folder.parent_path().filename() : folder.filename();
        }
        std::vector<std::string> found;
        std::set<fs::path> labels = labelFiles(dir);
        for (auto it = fs::recursive_directory_iterator(dir, fs::directory_options::skip_permission_denied, ec);
             it != fs::recursive_directory_iterator(); it.increment(ec)) {
            if (ec) throw Error("cannot list: " + ec.message(), dir.string());
            if (it->is_directory(ec)) {
                if (fs::exists(it->path() / "labels.json", ec)) labels.merge(labelFiles(it->path()));
                // 3D-IRCADb's masks are labels, not CTs; a DICOM series folder is one volume.
                const bool masks = it->path().filename() == "MASKS_DICOM";
                const bool series = !masks && looksLikeDicomSeries(it->path());
                if (masks || series) it.disable_recursion_pending();
                if (!series) continue;
            } else if (!it->is_regular_file(ec) || !isCtFile(it->path())) {
                continue;
            }
            if (labels.count(fs::weakly_canonical(it->path()))) continue;
            const std::string id = (prefix / it->path().lexically_relative(dir)).generic_string();
            if (!paths_.emplace(id, it->path()).second)
                throw Error("two data folders hold a volume '" + id + "'", it->path().string());
            found.push_back(id);
        }
        std::sort(found.begin(), found.end());
        ids_.insert(ids_.end(), found.begin(), found.end());
    }
    // Tents from the KB's statistics alone, for SOIs a user adds by hand.
    std::vector<std::uint8_t> known;
    for (const SoiIntensityStats& st : context_.kbStats)
        if (kb.vocab().isSoi(st.label) && st.voxels > 0) known.push_back(st.label);
    kbTents_ = tentsFromLabelledSamples({}, {}, known, kb.vocab(), context_.kbStats);
}

// Only ids from the discovered list reach the file system, so "..", absolute paths and
// anything else a client makes up are unknown volumes.
std::shared_ptr<const ServedVolume> ServerApi::volume(const std::string& id) {
    if (!validUtf8(id)) throw Error("the volume id is not valid UTF-8", "volume");
    const auto path = paths_.find(id);
    if (path == paths_.end()) throw ApiError(404, "unknown volume", id);
    std::promise<std::shared_ptr<const ServedVolume>> promise;
    std::shared_future<std::shared_ptr<const ServedVolume>> future;
    bool load = false;
    {
        const std::lock_guard lock(cacheMutex_);
        auto [it, inserted] = cache_.try_emplace(id);
        if (inserted) {
            it->second = promise.get_future().share();
            load = true;
        }
        future = it->second;
    }
    // The first request reads the volume outside the lock; concurrent ones wait for it.
    if (load) {
        try {
            auto v = std::make_shared<ServedVolume>();
            v->path = path->second;
            v->ct = readCtVolume(path->second);
            v->body = bodyBoxOfVolume(v->ct);
            v->render = buildRenderCache(v->ct);
            promise.set_value(std::move(v));
        } catch (const Error& e) {  // a broken file in the data folder is the server's fault
            promise.set_exception(std::make_exception_ptr(ApiError(500, e.reason(), e.where())));
        } catch (...) {
            promise.set_exception(std::current_exception());
        }
    }
    return future.get();
}

namespace {

// The geometry, and the direction the 3D view starts from (design/view.h).
json volumeJson(const std::string& id, const ServedVolume& v) {
    const Geometry& g = v.ct.geom;
    const CameraSpec start = defaultDirection(g, viewBoxOf(v.body), {});
    return {{"id", id},
            {"dims", g.dims},
            {"spacing", vec(g.spacing)},
            {"origin", vec(g.origin)},
            {"direction", g.direction},
            {"default_view", {{"azimuth", start.azimuthDeg}, {"elevation", start.elevationDeg}}}};
}

std::string commaList(const json& array) {  // [1,2,3] -> "1,2,3", for headers
    const std::string s = array.dump();
    return s.substr(1, s.size() - 2);
}

}  // namespace

ApiResponse ServerApi::kbInfo() const {
    return answer([&] {
        const RetrievalKb& kb = context_.retriever->kb();
        const SoiVocabulary& vocab = kb.vocab;
        json colours = json::object();
        for (std::size_t l = 0; l < vocab.size(); ++l)
            if (vocab.isSoi(std::uint8_t(l))) colours[vocab.names[l]] = soiColour(std::uint8_t(l));
        return jsonResponse({{"vocabulary", vocab.names},
                             {"colours", colours},
                             {"kb_tents", tentsToJson(kbTents_)},
                             {"rays", kb.size()},
                             {"extractor", kb.extractorId}});
    });
}

ApiResponse ServerApi::volumes() const {
    return answer([&] {
        json out = json::array();
        for (const std::string& id : ids_) out.push_back({{"id", id}});
        return jsonResponse(out);
    });
}

ApiResponse ServerApi::volumeInfo(const std::string& id) {
    return answer([&] { return jsonResponse(volumeJson(id, *volume(id))); });
}

ApiResponse ServerApi::histogram(const std::string& id) {
    return answer([&] {
        const auto v = volume(id);
        std::vector<std::uint64_t> counts(kHistogramBins, 0);
        std::uint64_t below = 0, above = 0;
        for (float hu : v->ct.voxels) {
            const double bin = std::floor((hu - kHistogramLo) / kHistogramBinWidth);
            if (bin < 0) ++below;
            else if (bin >= kHistogramBins) ++above;
            else ++counts[std::size_t(bin)];
        }
        return jsonResponse({{"lo_hu", kHistogramLo},
                             {"bin_width_hu", kHistogramBinWidth},
                             {"counts", counts},
                             {"below", below},
                             {"above", above}});
    });
}

// Rounded and clamped to int16, little-endian whatever the host, x fastest.
ApiResponse ServerApi::voxels(const std::string& id) {
    return answer([&] {
        const auto v = volume(id);
        const Geometry& g = v->ct.geom;
        ApiResponse r{200, "application/octet-stream", std::string(v->ct.voxels.size() * 2, '\0'), {}};
        for (std::size_t i = 0; i < v->ct.voxels.size(); ++i) {
            const auto s = std::uint16_t(std::int16_t(std::clamp(std::lround(v->ct.voxels[i]), -32768L, 32767L)));
            r.body[2 * i] = char(s & 0xff);
            r.body[2 * i + 1] = char(s >> 8);
        }
        r.headers = {{"X-Dims", commaList(g.dims)},
                     {"X-Spacing", commaList(vec(g.spacing))},
                     {"X-Origin", commaList(vec(g.origin))}};
        return r;
    });
}

// The design with the slice pictures the match panel shows: the query's co-planar images and
// each match's, with their rays drawn in.
std::string ServerApi::designJson(const ServedVolume& v, Vec3 from, Vec3 to, const json& request) {
    TfDesignOptions o;  // fused retrieval, uniform or given targets, the optimiser's view
    o.targets = textOr(request, "targets");
    o.gradient = flagOr(request, "tf2d", false);
    TfDesign d;
    {
        const std::lock_guard lock(extractorMutex_);
        d = designTransferFunction(context_, v.ct, from, to, o, &v.body);
    }
    json out = cbr::designJson(context_, d);
    const RetrievalKb& kb = context_.retriever->kb();
    for (std::size_t i = 0; i < d.query.matches.size(); ++i) {
        const KbRay& ray = kb.rays.at(d.query.matches[i].ray);
        const RayProfile& rp = ray.ray.profile;
        const QueryLine line{rp.entryMm, rp.exitMm, rp.stepMm, rp.labels};
        json images = json::array();
        {
            const std::lock_guard lock(kbMutex_);
            for (const int image : {ray.ray.imageA, ray.ray.imageB})
                images.push_back(pngDataUrl(planeImage(context_.kb.image(image), kPlaneWindow, kPlaneSide, line)));
        }
        out["matches"][i]["images"] = images;
    }
    const auto& p = d.query.ray.profile;
    const QueryLine queryLine{p.entryMm, p.exitMm, p.stepMm, d.query.sampleLabels};
    json queryImages = json::array();
    for (const SliceImage& plane : d.query.ray.images)
        queryImages.push_back(pngDataUrl(planeImage(plane, kPlaneWindow, kPlaneSide, queryLine)));
    out["query"]["images"] = queryImages;
    return dumped(out);
}

ApiResponse ServerApi::query(const std::string& body) {
    return answer([&] {
        const json j = parseBody(body);
        const auto v = volume(text(j, "volume"));
        return ApiResponse{200, kJsonType, designJson(*v, point(j, "from"), point(j, "to"), j), {}};
    });
}

ApiResponse ServerApi::pick(const std::string& body) {
    return answer([&] {
        const json j = parseBody(body);
        const auto v = volume(text(j, "volume"));
        const Camera cam = camera(j, *v);
        const double x = number(j, "x"), y = number(j, "y");
        std::optional<PickedRay> ray;
        try {
            ray = pickRay(cam, v->ct.geom, x, y);
        } catch (const Error& e) {
            throw Error(e.reason(), "x/y");
        }
        if (!ray) throw Error("the ray misses the volume", "x/y");
        return ApiResponse{200, kJsonType, designJson(*v, ray->entry(), ray->exit(), j), {}};
    });
}

ApiResponse ServerApi::render(const std::string& body) {
    return answer([&] {
        const json j = parseBody(body);
        const auto v = volume(text(j, "volume"));
        const TransferFunction tf = transferFunction(j);
        const Camera cam = camera(j, *v);
        RenderOptions o;
        o.shading = flagOr(j, "shading", o.shading);
        const RgbImage image = renderDvr(v->ct, v->render, toLut(tf), cam, o);
        try {
            return ApiResponse{200, "image/png", encodePng(image), {}};
        } catch (const Error& e) {
            throw ApiError(500, e.reason());
        }
    });
}

ApiResponse ServerApi::optimise(const std::string& body) {
    return answer([&] {
        const json j = parseBody(body);
        const auto v = volume(text(j, "volume"));
        const TransferFunction tf = transferFunction(j);
        const std::vector<double> targets = parseTargets(textOr(j, "targets"), tf);
        return jsonResponse(optimisedJson(optimiseForView(v->ct, tf, targets, {}, {}, {}, &v->body)));
    });
}

ApiResponse ServerApi::exportTf(const std::string& body) const {
    return answer([&] {
        const json j = parseBody(body);
        const TransferFunction tf = transferFunction(j);
        TfFormat format;
        try {
            format = parseTfFormat(text(j, "format"));
        } catch (const Error& e) {
            throw Error(e.reason(), "format");
        }
        ApiResponse r;
        std::string file;
        switch (format) {
            case TfFormat::slicerVp: r.body = toSlicerVp(tf), r.contentType = "text/plain", file = "tf.vp"; break;
            case TfFormat::slicerVpJson: r.body = toSlicerVpJson(tf), file = "tf.vp.json"; break;
            case TfFormat::paraview: r.body = toParaViewJson(tf), file = "tf-paraview.json"; break;
            case TfFormat::cbrtf: r.body = formatTransferFunctionJson(tf), file = "tf.json"; break;
            case TfFormat::slicerPresets: throw Error("cbrtf does not write Slicer presets files", "format");
            case TfFormat::paraview2d:
                throw Error("a ParaView 2D TF is made for one volume's ranges: write it with cbrtf tf export --volume",
                            "format");
        }
        r.headers = {{"Content-Disposition", "attachment; filename=\"" + file + "\""}};
        // What the file could not hold (a 2D TF in a 1D format), for the page to say.
        if (const auto warning = exportWarning(tf, format)) r.headers.push_back({"X-Cbrtf-Warning", *warning});
        return r;
    });
}

ApiResponse ServerApi::importTf(const std::string& body) const {
    return answer([&] {
        const json j = parseBody(body);
        const std::string file = text(j, "file"), contents = text(j, "text");
        if (!validUtf8(file)) throw Error("the file name is not valid UTF-8", "file");
        return jsonResponse(transferFunctionToJson(importTransferFunctionText(contents, file)));
    });
}

}  // namespace cbr
