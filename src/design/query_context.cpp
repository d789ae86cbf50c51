// Opening a query context.
#include "design/query_context.h"

#include "core/error.h"
#include "retrieval/image_index.h"
#include "retrieval/retrieval_kb.h"

namespace cbr {

std::string QueryContext::volumeName(std::int64_t id) const {
    const auto it = volumeNames.find(id);
    return it == volumeNames.end() ? std::to_string(id) : it->second;
}

ExtractorInfo kbExtractor(const KbStore& kb, const std::string& wanted) {
    const auto all = kb.extractors();
    for (const auto& e : all)
        if (wanted.empty() || e.id == wanted) return e;
    throw Error(wanted.empty() ? "the KB has no image features; run `cbrtf kb features`"
                               : "the KB has no features for extractor '" + wanted + "'",
                kb.path().string());
}

QueryContext openQueryContext(const std::filesystem::path& kb, const QueryContextOptions& o) {
    QueryContext c{KbStore::open(kb, false), {}, {}, {}, {}, {}};
    if (o.images) {
        c.extractorInfo = kbExtractor(c.kb, o.extractorId);
        c.extractor = extractorForKb(*c.extractorInfo);
    }
    auto retriever = std::make_unique<Retriever>(loadRetrievalKb(c.kb, c.extractorId()), o.dtw, o.threads);
    if (o.images && !o.exactImages) attachStoredImageIndex(*retriever, c.kb);
    c.retriever = std::move(retriever);
    std::vector<std::vector<LabelIntensityStats>> perVolume;
    for (KbVolumeRecord& v : c.kb.volumes()) {
        c.volumeNames[v.id] = v.name;
        perVolume.push_back(std::move(v.stats));
    }
    c.kbStats = poolIntensityStats(perVolume);
    return c;
}

}  // namespace cbr
