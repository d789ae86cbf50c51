// The image stage's approximate nearest-neighbour index (issue 15): one HNSW graph per
// patient axis over the KB rays' image features, searched in the image distance itself
// (retrieval.h: the sum of the two images' Euclidean distances, plus the two ray bands' when
// the KB has them), so that its candidates need only exact re-scoring, never a re-ranking
// by another measure. The exhaustive scan stays the reference (RetrievalOptions::exactImages).
//
// hnswlib (Debian's libhnswlib-dev, header-only) rather than FAISS (libfaiss-dev): FAISS's
// indexes hold their own copies of the vectors in one fixed L2 or inner-product metric, so
// the image distance (a sum of per-image distances) could only be approximated and a
// million rays' 2 x 1024 floats would be held twice; hnswlib takes the distance as a plain
// function over whatever a node stores. Here a node stores pointers to its ray's features
// in the RetrievalKb, so the graph costs ~170 bytes a ray and no vector is copied. hnswlib
// stays inside image_index.cpp.
//
// Stored in the KB (KbStore::putImageIndex) with the KB's uid and a fingerprint of every
// ray id, axis and feature vector it covers: a stored index whose uid or fingerprint differs
// from the KB's is foreign or stale, and is refused, as are bytes that are truncated or do
// not check out; never read past.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "kb/kb_store.h"
#include "profile/search.h"
#include "retrieval/retrieval.h"

namespace cbr {

struct ImageIndexParams {
    std::size_t links = 16;            // hnswlib's M: links per node and layer (twice that on layer 0)
    std::size_t efConstruction = 200;  // candidates kept while inserting a node
    std::uint64_t seed = 100;          // the layer draws
    bool progress = false;
};

// Candidates searched per query unless RetrievalOptions::indexBreadth says otherwise:
// hnswlib's ef, the width of its best-first search. Re-scoring them all is cheap.
inline constexpr std::size_t kDefaultIndexBreadth = 256;

class ImageIndex {
public:
    // Over `kb`'s image features (and ray bands, when it has them); `kb` must outlive it.
    // One thread, so the graphs are deterministic: hnswlib 0.6.2 draws each node's layer
    // from one unguarded generator, so its concurrent inserts race.
    static std::unique_ptr<ImageIndex> build(const RetrievalKb& kb, const ImageIndexParams& params);
    // The stored index, checked: built on the KB of `kbUid` (else "another KB"), over exactly
    // `kb`'s content (else "stale"), and its bytes whole and well-formed (else "damaged").
    // Errors name `where` (the KB file) and say how to rebuild.
    static std::unique_ptr<ImageIndex> load(const KbImageIndex& stored, const std::string& kbUid, const RetrievalKb& kb,
                                            const std::string& where);
    ~ImageIndex();
    ImageIndex(const ImageIndex&) = delete;
    ImageIndex& operator=(const ImageIndex&) = delete;

    const RetrievalKb& kb() const;
    // What putImageIndex stores (the uid is the store's to stamp).
    KbImageIndex toStored() const;
    // KB rays of the query's axis near the query in the image distance (with the ray bands
    // when `withBands` and the query and KB have them), nearest first: about `breadth` of
    // them, or more when `allow` rejects many, and at least `k` where the axis has that many
    // allowed rays. Approximate; the caller re-scores exactly. Thread-safe.
    std::vector<std::size_t> candidates(const Tiq& q, bool withBands, std::size_t k, std::size_t breadth,
                                        const IdFilter& allow = {}) const;
    // imageDistanceReference(kb, withBands, kReferenceSamples, this), as computed when the
    // index was built and stored with it; null for an index stored without it.
    const DistanceReference* reference(bool withBands) const;

private:
    struct Impl;
    explicit ImageIndex(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

// A digest of everything the index covers: the extractor and band ids and dimensions, and
// every ray's id, volume, axis and feature vectors, in KB order.
std::string imageIndexFingerprint(const RetrievalKb& kb);

struct KbIndexReport {
    std::string extractorId;
    std::size_t rays = 0, bytes = 0;
    double seconds = 0;
};

// `cbrtf kb index`: builds the index of one extractor's features (`extractorId` empty: the
// KB's first) and stores it in the KB, replacing an earlier one, in one transaction.
KbIndexReport indexKb(KbStore& kb, const std::string& extractorId, const ImageIndexParams& params);

// The KB's stored index for `retriever`'s extractor, checked (ImageIndex::load) and attached;
// false when the KB has none. Throws Error naming the KB when it is foreign, stale or damaged.
bool attachStoredImageIndex(Retriever& retriever, const KbStore& kb);

// `kb check`'s part: one fault per stored index that would be refused, with the reason.
std::vector<std::string> imageIndexFaults(const KbStore& kb);

}  // namespace cbr
