// Single- and two-stage retrieval (METHOD.md, paper section 3.3) over a RetrievalKb:
// ED and DTW on profiles, CNN on the two co-planar images, and the two-stage method (top N
// by image distance, re-ranked by DTW). Also what follows from the retrieved rays: the
// query's SOI set, per-sample labels by label transfer along the DTW warping path, and
// top-k voting as an extension.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "profile/search.h"
#include "retrieval/retrieval_kb.h"

namespace cbr {

// `fused` is ours, beyond the paper: the two-stage method with the ray-band features added
// to the image stage, and the N candidates re-ranked by a sum of normalised image and DTW
// distances plus a location prior instead of by DTW alone (see Retriever::retrieve).
enum class RetrievalMethod { ed, dtw, cnn, twoStage, fused };
std::string methodName(RetrievalMethod m);  // "ed", "dtw", "cnn", "two-stage", "fused"
RetrievalMethod parseMethod(const std::string& name);            // throws Error on an unknown name

// What a query brings: its profile, the volume axis it runs closest to, and the feature
// vectors of its two co-planar images ([0] pairs with KB image A, [1] with image B); for
// the fused method also its band features and its location in the body.
struct Tiq {
    std::span<const float> profile;
    int axis = 0;
    const float* featureA = nullptr;
    const float* featureB = nullptr;
    const float* bandA = nullptr;
    const float* bandB = nullptr;
    std::optional<RayLocation> location;
};

// The fused re-ranking score of candidate c among the N: dtw_c / median(dtw) +
// imageWeight * image_c / median(image) + locationWeight * location distance. The medians
// make the two distances commensurable per query whatever the extractor's scale. The
// defaults were chosen on the phantoms of seed 1 (a grid over N 10-40, image weight 1-8,
// location weight 0-10) and are checked on the held-out seed 2 by bench/evaluation.sh.
struct FusionWeights {
    double image = 1.0;
    double location = 2.5;
};

struct RetrievalOptions {
    RetrievalMethod method = RetrievalMethod::twoStage;
    std::size_t topN = 40;   // image-stage candidates kept for DTW re-ranking
    std::size_t keep = 5;    // matches reported
    // Image methods match only KB rays of the query's axis (images paired by normal);
    // profile-only methods search every ray unless this is set.
    bool profileSameAxis = false;
    FusionWeights fusion;
    // The image stage scans every ray even when the retriever has an index: the reference.
    bool exactImages = false;
    std::size_t indexBreadth = 0;  // candidates the index searches; 0: kDefaultIndexBreadth
};

bool usesImages(RetrievalMethod m);  // cnn, two-stage and fused need the query's image features

struct Match {
    std::size_t ray = 0;  // index into RetrievalKb::rays
    double imageDistance = -1;    // -1 where the method did not compute it
    double profileDistance = -1;
};

class ImageIndex;

// Owns the in-memory KB and the profile searches built over it once (the pruned DTW
// search precomputes per-ray bounds), and optionally an image index over it whose
// candidates the image stage re-scores exactly instead of scanning every ray
// (image_index.h). Not copyable or movable: the searches and the index point into it.
class Retriever {
public:
    // `threads` (core/parallel.h: 0 all cores) parallelises each query's profile searches
    // and re-ranking; 1 for evaluation, which runs queries in parallel instead.
    explicit Retriever(RetrievalKb kb, DtwOptions dtw = {}, unsigned threads = 1);
    Retriever(const Retriever&) = delete;
    Retriever& operator=(const Retriever&) = delete;

    const RetrievalKb& kb() const { return kb_; }
    const DtwOptions& dtwOptions() const { return dtwOptions_; }
    unsigned threads() const { return threads_; }
    // The KB's nearest-distance yardstick for the image stage with or without ray bands,
    // computed on first use (about a second on a 3840-ray KB; through the image index when
    // there is one) and kept; thread-safe.
    const DistanceReference& imageReference(bool withBands) const;
    // Best match first. `allow` keeps rays out (e.g. the query volumes during evaluation).
    std::vector<Match> retrieve(const Tiq& q, const RetrievalOptions& o, const IdFilter& allow = {}) const;
    // The image stage's best `n` rays of the query's axis that `allow` admits, by exact image
    // distance (with the ray bands when `withBands`), nearest first (ties by ray): from the
    // index's candidates when there is one and `exact` is false, else from every ray.
    std::vector<std::pair<double, std::size_t>> imageStage(const Tiq& q, std::size_t n, const IdFilter& allow,
                                                           bool withBands, bool exact = false,
                                                           std::size_t breadth = 0) const;
    // Throws Error unless `index` was built or loaded over kb().
    void setImageIndex(std::shared_ptr<const ImageIndex> index);
    const ImageIndex* imageIndex() const { return index_.get(); }

private:
    RetrievalKb kb_;
    DtwOptions dtwOptions_;
    unsigned threads_;
    mutable std::array<std::once_flag, 2> referenceOnce_;
    mutable std::array<DistanceReference, 2> reference_;
    ExhaustiveSearch ed_;
    // The pruned DTW search's per-profile bounds cost about 4.6 KB a ray, and only the DTW
    // and two-stage methods use them: built on first use, so a fused-only process (the
    // server's default) never holds them.
    mutable std::once_flag dtwOnce_;
    mutable std::unique_ptr<PrunedDtwSearch> dtw_;
    const PrunedDtwSearch& dtwSearch() const;
    std::shared_ptr<const ImageIndex> index_;
};

// KB ray `ray` as a query: its profile, axis and location, and its image and band features
// where the KB has them loaded (null otherwise). Queries taken from a KB of query rays.
Tiq rayTiq(const RetrievalKb& kb, std::size_t ray);

// Image distance: the sum over the two images of the Euclidean distance of their features;
// `withBands` adds the same sum over the two ray bands (when the query and KB have them).
double imageDistance(const RetrievalKb& kb, const Tiq& q, std::size_t ray, bool withBands = false);

// The SOIs a query is said to contain: those of the best match, or with `votes` > 1, the
// SOIs contained by more than half of the best `votes` matches.
std::vector<std::uint8_t> retrievedSois(const RetrievalKb& kb, const std::vector<Match>& matches, std::size_t votes = 1);

// Each query sample takes the label of the retrieved ray's sample that the DTW warping
// path maps it to (the first, where several are): the match's intensity profile (its
// RetrievalKb::profiles entry) and its labels, one per sample.
std::vector<std::uint8_t> transferLabels(std::span<const float> query, std::span<const float> matchProfile,
                                         std::span<const std::uint8_t> matchLabels, const DtwOptions& dtw);

// Matches whose warping paths vote on each query sample's label (chosen on phantoms).
inline constexpr std::size_t kLabelVotes = 5;

// Label transfer from the best `k` matches: each sample takes the label most of them give
// it along their own warping paths (ties: the better-ranked match's). k = 1 is
// transferLabels of the best match. `threads` (core/parallel.h) share the k warping paths.
std::vector<std::uint8_t> transferLabelsVoted(std::span<const float> query, const RetrievalKb& kb,
                                              const std::vector<Match>& matches, std::size_t k, const DtwOptions& dtw,
                                              unsigned threads = 1);

}  // namespace cbr
