// KB summary formatting.
#include "kb/kb_info.h"

#include <cstdio>

#include <nlohmann/json.hpp>

namespace cbr {

std::string soiOccurrenceLine(const KbSummary& s) {
    std::string out;
    for (std::size_t v = 2; v < s.vocab.size(); ++v) {
        const auto it = s.raysPerSoi.find(s.vocab.names[v]);
        out += (out.empty() ? "" : ", ") + s.vocab.names[v] + " " + std::to_string(it == s.raysPerSoi.end() ? 0 : it->second);
    }
    return out;
}

std::string formatKbInfo(const KbSummary& s) {
    char size[32];
    std::snprintf(size, sizeof size, "%.1f MB", s.fileBytes / 1e6);
    std::string out = "schema version " + std::to_string(s.schemaVersion) + ", " + size + "\n";
    out += "volumes " + std::to_string(s.volumes) + ", rays " + std::to_string(s.rays) + ", images " +
           std::to_string(s.images) + "\n";
    char params[128];
    std::snprintf(params, sizeof params, "rays per axis %d, step %.3g mm, min run %d\n", s.params.raysPerAxis,
                  s.params.stepMm, s.params.minRun);
    out += params;
    out += "SOI occurrences over rays: " + soiOccurrenceLine(s) + "\n";
    if (s.featuresPerExtractor.empty())
        out += "features: none\n";
    for (const auto& [id, n] : s.featuresPerExtractor) out += "features " + id + ": " + std::to_string(n) + " vectors\n";
    for (const auto& [id, bytes] : s.imageIndexBytes) {
        char line[256];
        std::snprintf(line, sizeof line, "image index %s: %.1f MB\n", id.c_str(), bytes / 1e6);
        out += line;
    }
    return out;
}

std::string formatVolumeList(const std::vector<KbVolumeRecord>& volumes) {
    std::string out;
    for (const auto& v : volumes) {
        char line[512];
        std::snprintf(line, sizeof line, "%s  %dx%dx%d  %.3gx%.3gx%.3g mm  %s\n", v.name.c_str(), v.geom.dims[0],
                      v.geom.dims[1], v.geom.dims[2], v.geom.spacing.x, v.geom.spacing.y, v.geom.spacing.z, v.source.c_str());
        out += line;
    }
    return out;
}

nlohmann::json kbInfoJson(const KbSummary& s) {
    return {{"schema_version", s.schemaVersion},
            {"file_bytes", s.fileBytes},
            {"volumes", s.volumes},
            {"rays", s.rays},
            {"images", s.images},
            {"vocabulary", s.vocab.names},
            {"ray_params", {{"rays_per_axis", s.params.raysPerAxis}, {"step_mm", s.params.stepMm}, {"min_run", s.params.minRun}}},
            {"soi_occurrences", s.raysPerSoi},
            {"features", s.featuresPerExtractor},
            {"image_index_bytes", s.imageIndexBytes}};
}

}  // namespace cbr
