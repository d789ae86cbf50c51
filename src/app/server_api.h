// The request handling of `cbrtf serve`, free of any socket code: each endpoint takes the
// request (a volume id or a JSON body) and returns status, content type and body, so it
// can be tested directly and the HTTP layer (server.h) only routes. State: the KB and its
// Retriever, loaded once and read-only afterwards, and a cache of the volumes found in the
// data folders, each read on first use.
#pragma once

#include <filesystem>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/error.h"
#include "design/query_context.h"
#include "render/raycaster.h"
#include "retrieval/ray_location.h"
#include "tf/tents.h"
#include "volume/volume.h"

namespace cbr {

// JSON answers, with the charset named. httplib compresses a body whose type is exactly
// "application/json", with brotli at quality 11 when the browser accepts it: 0.6 s for a
// 0.5 MB query answer that is mostly base64 PNGs, which hardly compress. With the charset
// the type is not on httplib's list and the answer goes out as it is.
inline constexpr const char* kJsonType = "application/json; charset=utf-8";

struct ApiResponse {
    int status = 200;
    std::string contentType = kJsonType;
    std::string body;
    std::vector<std::pair<std::string, std::string>> headers;
};

// An Error with the HTTP status it maps to; a plain cbr::Error is the client's fault (400).
class ApiError : public Error {
public:
    ApiError(int status, std::string reason, std::string where = {})
        : Error(std::move(reason), std::move(where)), status_(status) {}
    int status() const { return status_; }

private:
    int status_;
};

// `{"error": message}` with `status`.
ApiResponse errorResponse(int status, const std::string& message);

// A volume as the endpoints use it, built once per volume.
struct ServedVolume {
    std::filesystem::path path;
    CtVolume ct;
    BodyBox body;      // for the fused method's location prior
    RenderCache render;  // for rendering
};

class ServerApi {
public:
    // Loads the KB (image features of its first extractor, fused retrieval) and lists the
    // CT files and DICOM series folders under `dataDirs`: a volume's id is its path
    // relative to its folder, prefixed by the folder's name when there are several. Throws
    // Error for an unusable KB, a missing folder or two volumes with the same id.
    ServerApi(const std::filesystem::path& kb, const std::vector<std::filesystem::path>& dataDirs);
    ServerApi(const ServerApi&) = delete;
    ServerApi& operator=(const ServerApi&) = delete;

    // Every endpoint catches everything and answers with a status; none throws.
    ApiResponse kbInfo() const;                   // vocabulary, colours, the KB's own tents
    ApiResponse volumes() const;                  // ids only: nothing is loaded
    ApiResponse volumeInfo(const std::string& id);
    ApiResponse histogram(const std::string& id);
    ApiResponse voxels(const std::string& id);
    ApiResponse query(const std::string& body);
    ApiResponse pick(const std::string& body);
    ApiResponse render(const std::string& body);
    ApiResponse optimise(const std::string& body);
    ApiResponse exportTf(const std::string& body) const;
    // {"file": name, "text": contents} of a cbrtf, Slicer .vp / .vp.json or ParaView TF file
    // -> cbrtf TF JSON; writes nothing.
    ApiResponse importTf(const std::string& body) const;

    const std::vector<std::string>& volumeIds() const { return ids_; }

private:
    std::shared_ptr<const ServedVolume> volume(const std::string& id);
    // The design for the line from..to with the request's options: "targets" (text) and
    // "tf2d" (true: a TF over intensity and gradient magnitude).
    std::string designJson(const ServedVolume& v, Vec3 from, Vec3 to, const nlohmann::json& request);

    QueryContext context_;
    mutable std::mutex kbMutex_;  // one SQLite connection (the match figures' slice images), one reader at a time
    std::mutex extractorMutex_;   // FeatureExtractor::extract is not const: one query embeds at a time
    std::vector<Tent> kbTents_;

    std::vector<std::string> ids_;  // folder by folder as given, sorted within each
    std::map<std::string, std::filesystem::path> paths_;
    std::mutex cacheMutex_;
    std::map<std::string, std::shared_future<std::shared_ptr<const ServedVolume>>> cache_;
};

}  // namespace cbr
