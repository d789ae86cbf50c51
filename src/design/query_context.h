// What every query needs, opened once: the KB store, the extractor its image features came
// from, the Retriever over the in-memory KB, the KB's pooled intensity statistics and the
// names of its volumes. The CLI commands, the demo and the server all start here, so a
// query is set up the same way everywhere.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "features/extractor.h"
#include "kb/kb_store.h"
#include "retrieval/retrieval.h"
#include "tf/tents.h"

namespace cbr {

struct QueryContextOptions {
    bool images = true;        // load image features and their extractor (cnn, two-stage, fused)
    std::string extractorId;   // the KB's extractor to use; empty: its first
    DtwOptions dtw;
    unsigned threads = 0;      // per query's profile search (core/parallel.h: 0 = all cores)
    // Ignore the KB's image index (retrieval/image_index.h) and scan every ray: the reference.
    bool exactImages = false;
};

struct QueryContext {
    KbStore kb;
    std::optional<ExtractorInfo> extractorInfo;    // set when images were asked for
    std::unique_ptr<FeatureExtractor> extractor;   // likewise; extract() is not thread-safe
    std::unique_ptr<const Retriever> retriever;  // with the KB's image index when it has one
    std::vector<SoiIntensityStats> kbStats;
    std::map<std::int64_t, std::string> volumeNames;  // KB volume id -> name

    std::string extractorId() const { return extractorInfo ? extractorInfo->id : ""; }
    // The KB's name of a volume id, or the id itself.
    std::string volumeName(std::int64_t id) const;
};

// Throws Error naming the KB when it cannot be opened, is empty, or lacks the features asked
// for, or when its image index for them is stale, foreign or damaged; and naming the model
// when the extractor found now differs from the KB's.
QueryContext openQueryContext(const std::filesystem::path& kb, const QueryContextOptions& options = {});

// The KB's image extractor with id `wanted`, or its first one; throws naming the KB.
ExtractorInfo kbExtractor(const KbStore& kb, const std::string& wanted);

}  // namespace cbr
