// The knowledge database: one SQLite file holding the schema version, the SOI vocabulary
// and ray parameters, the volumes (source, geometry, per-SOI intensity statistics), the
// deduplicated co-planar slice images, the rays (geometry, profiles, SOI sets) and image
// features keyed by extractor id, and the image-stage indexes built over those features (as
// opaque bytes: retrieval/image_index.h makes and reads them). SQLite stays inside
// kb_store.cpp.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "features/extractor_info.h"
#include "rays/ray_types.h"
#include "volume/intensity_stats.h"
#include "volume/soi.h"

namespace cbr {

// 2: per-ray band features (ray_features).
inline constexpr int kKbSchemaVersion = 3;  // 3: rays and images in the patient frame
inline constexpr const char* kKbApplication = "cbrtf-kb";

struct KbVolumeRecord {
    std::int64_t id = 0;
    std::string name, source;
    Geometry geom;
    std::vector<LabelIntensityStats> stats;
};

struct KbSummary {
    int schemaVersion = 0;
    SoiVocabulary vocab;
    RayParams params;
    std::int64_t volumes = 0, images = 0, rays = 0;
    std::map<std::string, std::int64_t> raysPerSoi;      // rays containing each SOI
    std::map<std::string, std::int64_t> featuresPerExtractor;
    std::map<std::string, std::uint64_t> imageIndexBytes;  // per extractor with a stored index
    std::uint64_t fileBytes = 0;
};

struct KbRayTotals {
    std::int64_t rays = 0, samples = 0;
};

struct RayFeatureRow {
    std::int64_t rayId = 0;
    std::vector<float> a, b;  // the ray's band in image A and in image B
};

// An image-stage index as the KB stores it: its bytes and what they were built from, so a
// reader can tell an index of this KB's current content from a stale or foreign one.
struct KbImageIndex {
    std::string extractorId;  // the image features it indexes
    std::string kbUid;        // uid() of the KB it was built on
    std::string fingerprint;  // of the rays and features it indexes, as its builder computed it
    std::string params;       // JSON: how it was built
    std::vector<unsigned char> data;
};

struct KbRay {
    std::int64_t id = 0, volumeId = 0;
    RayRecord ray;  // imageA/imageB hold image row ids
};

class KbStore {
public:
    // A new KB at `path` (which must not exist).
    static KbStore create(const std::filesystem::path& path, const SoiVocabulary& vocab, const RayParams& params);
    // An existing KB; throws Error if the file is missing, not SQLite, not a cbrtf KB, or
    // of another schema version.
    static KbStore open(const std::filesystem::path& path, bool writable);

    KbStore(KbStore&&) noexcept;
    KbStore& operator=(KbStore&&) noexcept;
    ~KbStore();

    const SoiVocabulary& vocab() const;
    const RayParams& params() const;
    const std::filesystem::path& path() const;

    std::optional<KbVolumeRecord> findVolume(const std::string& name) const;
    std::vector<KbVolumeRecord> volumes() const;
    // Adds a volume with its images and rays in one transaction: all or nothing.
    std::int64_t addVolume(const std::string& name, const std::string& source, const Geometry& geom,
                           const std::vector<LabelIntensityStats>& stats, const VolumeRays& rays);
    std::vector<KbRay> rays() const;
    // How many rays, and intensity samples over all of them: what a loader reserves.
    KbRayTotals rayTotals() const;
    // Each ray in turn, as rays() reads it, without holding them all: a loader keeps what it
    // needs (and may take the ray's vectors).
    void forEachRay(const std::function<void(KbRay&)>& visit) const;
    SliceImage image(std::int64_t imageId) const;
    std::vector<std::int64_t> imageIds() const;
    KbSummary summary() const;

    // Rows are validated as they are read (blob sizes, label values within the vocabulary,
    // SOI names, geometry, JSON): a damaged row throws one Error naming the KB, the table and
    // the row, never a crash.

    // SQLite's quick check; throws Error naming the KB when the file is damaged.
    void requireIntact() const;
    // Every fault found: SQLite's integrity check, then every row of every table read and
    // validated as the loaders do, and rays whose images or features are missing. Empty: none.
    std::vector<std::string> check() const;

    std::vector<ExtractorInfo> extractors() const;     // those with per-image features
    std::vector<ExtractorInfo> rayExtractors() const;  // those with per-ray (band) features
    // Stores (replacing any earlier run of the same extractor) one vector per image, all
    // in one transaction. Every vector must have `info.dim` values.
    void putFeatures(const ExtractorInfo& info, const std::vector<std::pair<std::int64_t, std::vector<float>>>& byImage);
    // image id -> vector; throws Error naming the KB when the extractor has no features.
    std::map<std::int64_t, std::vector<float>> features(const std::string& extractorId) const;
    // The same vectors in turn (image id, vector), without holding them all; the same Error.
    void forEachFeature(const std::string& extractorId,
                        const std::function<void(std::int64_t, std::vector<float>&)>& visit) const;
    std::size_t extractorDim(const std::string& extractorId) const;  // 0 when not stored
    // Per-ray features (ray bands) of one extractor, replacing earlier ones, in one
    // transaction; and reading them back (empty when the extractor has none).
    void putRayFeatures(const ExtractorInfo& info, const std::vector<RayFeatureRow>& rows);
    std::map<std::int64_t, std::pair<std::vector<float>, std::vector<float>>> rayFeatures(const std::string& extractorId) const;
    // The same rows in turn (ray id, vector A, vector B), without holding them all.
    void forEachRayFeature(const std::string& extractorId,
                           const std::function<void(std::int64_t, std::vector<float>&, std::vector<float>&)>& visit) const;

    // The KB's identity, given (at random) when its first image index is stored; "" before.
    // Copies of the file share it; `kb build` makes a new KB and so a new one.
    std::string uid() const;
    // Stores `index` under its extractor (replacing an earlier one) in one transaction,
    // stamped with uid(), which it first creates when the KB has none. Returns the uid.
    std::string putImageIndex(KbImageIndex index);
    // The stored index of an extractor, if any (the bytes unchecked: the reader checks them).
    std::optional<KbImageIndex> imageIndex(const std::string& extractorId) const;
    std::vector<std::string> imageIndexExtractors() const;

private:
    struct Impl;
    explicit KbStore(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace cbr
