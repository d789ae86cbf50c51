// The HNSW image index: hnswlib's graphs over rows that point into the RetrievalKb, their
// bytes as the KB stores them, and the checks a stored index must pass before a query
// trusts it. The only file that includes hnswlib (its main header also defines functions).
#include "retrieval/image_index.h"

#include <sys/mman.h>
#include <unistd.h>
#include <zlib.h>

#include <hnswlib/hnswlib.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>
#include <unordered_set>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/progress.h"
#include "retrieval/confidence.h"
#include "retrieval/retrieval_kb.h"

namespace cbr {
namespace {

// What a node holds: its ray's feature vectors in the RetrievalKb. A query is a row too;
// its band pointers are null when the method compares no bands.
struct Row {
    const float* a = nullptr;
    const float* b = nullptr;
    const float* bandA = nullptr;
    const float* bandB = nullptr;
};

// hnswlib's own SIMD squared-L2 kernels for each part, combined into the image distance.
struct DistanceParts {
    hnswlib::DISTFUNC<float> image, band;
    void *imageDim, *bandDim;
};

float rowDistance(const void* x, const void* y, const void* parts) {
    const Row& p = *static_cast<const Row*>(x);
    const Row& q = *static_cast<const Row*>(y);
    const DistanceParts& d = *static_cast<const DistanceParts*>(parts);
    float s = std::sqrt(d.image(p.a, q.a, d.imageDim)) + std::sqrt(d.image(p.b, q.b, d.imageDim));
    if (p.bandA && q.bandA) s += std::sqrt(d.band(p.bandA, q.bandA, d.bandDim)) + std::sqrt(d.band(p.bandB, q.bandB, d.bandDim));
    return s;
}

class RowSpace : public hnswlib::SpaceInterface<float> {
public:
    RowSpace(int dim, int bandDim) : image_(std::size_t(dim)), band_(std::size_t(std::max(bandDim, 1))) {
        parts_ = {image_.get_dist_func(), band_.get_dist_func(), image_.get_dist_func_param(), band_.get_dist_func_param()};
    }
    std::size_t get_data_size() override { return sizeof(Row); }
    hnswlib::DISTFUNC<float> get_dist_func() override { return rowDistance; }
    void* get_dist_func_param() override { return &parts_; }

private:
    hnswlib::L2Space image_, band_;
    DistanceParts parts_;
};

using Graph = hnswlib::HierarchicalNSW<float>;

Row rowOf(const RetrievalKb& kb, std::size_t ray) {
    Row r{kb.featureA(ray), kb.featureB(ray)};
    if (kb.hasBandFeatures()) r.bandA = kb.bandFeatureA(ray), r.bandB = kb.bandFeatureB(ray);
    return r;
}

void bindRows(Graph& g, const RetrievalKb& kb) {
    for (std::size_t i = 0; i < g.cur_element_count; ++i) {
        const Row r = rowOf(kb, g.getExternalLabel(hnswlib::tableint(i)));
        std::memcpy(g.getDataByInternalId(hnswlib::tableint(i)), &r, sizeof r);
    }
}

// hnswlib reads and writes only named files: an anonymous in-memory one stands in, so the
// bytes go to and from the KB without touching the disk.
class MemFile {
public:
    MemFile() : fd_(memfd_create("cbrtf-image-index", MFD_CLOEXEC)) {
        if (fd_ < 0) throw Error("cannot create an in-memory file for the image index");
    }
    ~MemFile() { close(fd_); }
    MemFile(const MemFile&) = delete;
    MemFile& operator=(const MemFile&) = delete;
    std::string path() const { return "/proc/self/fd/" + std::to_string(fd_); }
    void write(const unsigned char* p, std::size_t n) {
        for (std::size_t done = 0; done < n;) {
            const ssize_t w = pwrite(fd_, p + done, n - done, off_t(done));
            if (w <= 0) throw Error("cannot write the image index to memory");
            done += std::size_t(w);
        }
    }
    std::vector<unsigned char> read() const {
        std::vector<unsigned char> out(std::size_t(lseek(fd_, 0, SEEK_END)));
        for (std::size_t done = 0; done < out.size();) {
            const ssize_t r = pread(fd_, out.data() + done, out.size() - done, off_t(done));
            if (r <= 0) throw Error("cannot read the image index back from memory");
            done += std::size_t(r);
        }
        return out;
    }

private:
    int fd_;
};

// The stored bytes: a header, then each axis's graph as hnswlib saves it (none for an axis
// without rays), each with its length and CRC-32.
constexpr char kMagic[8] = {'c', 'b', 'r', 'H', 'N', 'S', 'W', '1'};
constexpr std::size_t kHeaderBytes = sizeof kMagic + 3 * (8 + 4);

void putU64(std::vector<unsigned char>& out, std::uint64_t v) {
    for (int i = 0; i < 8; ++i) out.push_back(static_cast<unsigned char>(v >> (8 * i)));
}
std::uint64_t getU64(const unsigned char* p) {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= std::uint64_t(p[i]) << (8 * i);
    return v;
}

std::uint32_t crc(const unsigned char* p, std::size_t n) {
    uLong c = crc32(0L, Z_NULL, 0);
    for (std::size_t done = 0; done < n;) {
        const std::size_t part = std::min<std::size_t>(n - done, 1u << 30);
        c = crc32(c, p + done, uInt(part));
        done += part;
    }
    return std::uint32_t(c);
}

// The digest: four independent 64-bit multiply-xorshift lanes over the data's 8-byte words
// (fast enough to run on every load of a million-ray KB), folded into 128 bits of hex.
class Digest {
public:
    void add(const void* data, std::size_t n) {
        absorb(data, n);
        mix(lanes_[0], n);
    }
    // add() of a block's values, taken from it a piece at a time: the same digest as one
    // add() of them all, since every piece but the last is a whole number of 32-byte words.
    void add(const FeatureBlock& b) {
        static_assert(FeatureBlock::kPiece * sizeof(float) % 32 == 0);
        b.forEachPiece([&](const float* v, std::size_t n) { absorb(v, n * sizeof(float)); });
        mix(lanes_[0], b.size() * sizeof(float));
    }
    void add(const std::string& s) { add(s.data(), s.size()); }
    template <class T>
    void addValue(T v) { add(&v, sizeof v); }
    std::string hex() const {
        std::uint64_t h[2] = {0x9e3779b97f4a7c15ull, 0xc2b2ae3d27d4eb4full};
        for (int l = 0; l < 4; ++l) {
            mix(h[0], lanes_[l]);
            mix(h[1], lanes_[l] ^ h[0]);
        }
        char b[40];
        std::snprintf(b, sizeof b, "%016llx%016llx", (unsigned long long)h[0], (unsigned long long)h[1]);
        return b;
    }

private:
    void absorb(const void* data, std::size_t n) {
        const auto* p = static_cast<const unsigned char*>(data);
        std::size_t i = 0;
        for (; i + 32 <= n; i += 32)
            for (int l = 0; l < 4; ++l) {
                std::uint64_t w;
                std::memcpy(&w, p + i + 8 * l, 8);
                mix(lanes_[l], w);
            }
        for (; i < n; ++i) mix(lanes_[i % 4], p[i] | 0x100u);
    }
    static void mix(std::uint64_t& h, std::uint64_t w) {
        h ^= w * 0x9fb21c651e98df25ull;
        h ^= h >> 29;
        h *= 0xbf58476d1ce4e5b9ull;
        h ^= h >> 32;
    }
    std::array<std::uint64_t, 4> lanes_{1, 2, 3, 4};
};

[[noreturn]] void refuse(const std::string& why, const std::string& where) {
    throw Error("the KB's image index " + why + "; rebuild it with `cbrtf kb index --kb " + where +
                    "` (or query with --exact-images)",
                where);
}

std::string damaged(const std::string& what) { return "is damaged (" + what + ")"; }

// The hnswlib header fields of one graph's bytes, in the order it writes them.
struct GraphHeader {
    std::size_t offsetLevel0, maxElements, count, sizePerElement, labelOffset, offsetData;
    int maxLevel;
    hnswlib::tableint enterPoint;
    std::size_t maxM, maxM0, m;
    double mult;
    std::size_t efConstruction;
};

// The header must describe exactly the graph this KB's axis would have, before hnswlib
// sizes any allocation from it.
void checkGraphHeader(const unsigned char* p, std::size_t n, std::size_t rays, const std::string& where) {
    GraphHeader h;
    std::size_t at = 0;
    auto take = [&](auto& field) {
        if (at + sizeof field > n) refuse(damaged("a graph is shorter than its header"), where);
        std::memcpy(&field, p + at, sizeof field);
        at += sizeof field;
    };
    take(h.offsetLevel0);
    take(h.maxElements);
    take(h.count);
    take(h.sizePerElement);
    take(h.labelOffset);
    take(h.offsetData);
    take(h.maxLevel);
    take(h.enterPoint);
    take(h.maxM);
    take(h.maxM0);
    take(h.m);
    take(h.mult);
    take(h.efConstruction);
    const std::size_t links0 = h.maxM0 * sizeof(hnswlib::tableint) + sizeof(hnswlib::linklistsizeint);
    const bool ok = h.offsetLevel0 == 0 && h.count == rays && h.maxElements == rays && h.m >= 2 && h.m <= 10000 &&
                    h.maxM == h.m && h.maxM0 == 2 * h.m && h.offsetData == links0 && h.labelOffset == links0 + sizeof(Row) &&
                    h.sizePerElement == h.labelOffset + sizeof(hnswlib::labeltype) && h.maxLevel >= 0 && h.maxLevel < 64 &&
                    h.enterPoint < rays && n >= at + rays * h.sizePerElement;
    if (!ok) refuse(damaged("a graph's header does not describe this KB's rays"), where);
}

// After hnswlib has read a graph: every label one of this axis's rays, once; no node deleted
// (cbrtf deletes none); every link inside the graph; levels consistent. Then searches
// cannot leave the graph's memory.
void checkGraph(Graph& g, const RetrievalKb& kb, int axis, const std::string& where) {
    std::unordered_set<std::size_t> seen;
    const std::size_t n = g.cur_element_count;
    if (g.element_levels_[g.enterpoint_node_] != g.maxlevel_) refuse(damaged("the entry point is not on the top layer"), where);
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t label = g.getExternalLabel(hnswlib::tableint(i));
        if (label >= kb.size() || kb.rays[label].ray.axis != axis || !seen.insert(label).second)
            refuse(damaged("a node names a ray it cannot index"), where);
        if (g.isMarkedDeleted(hnswlib::tableint(i))) refuse(damaged("a node is marked deleted"), where);
        const int levels = g.element_levels_[i];
        if (levels < 0 || levels > g.maxlevel_) refuse(damaged("a node lies above the top layer"), where);
        for (int l = 0; l <= levels; ++l) {
            hnswlib::linklistsizeint* list = g.get_linklist_at_level(hnswlib::tableint(i), l);
            const std::size_t links = g.getListCount(list);
            if (links > (l == 0 ? g.maxM0_ : g.maxM_)) refuse(damaged("a node has too many links"), where);
            const auto* ids = reinterpret_cast<const hnswlib::tableint*>(list + 1);
            for (std::size_t j = 0; j < links; ++j)
                if (ids[j] >= n) refuse(damaged("a link leads outside the graph"), where);
        }
    }
    g.num_deleted_ = 0;  // hnswlib's loader only adds to it, never sets it
}

const char* referenceKey(bool withBands) { return withBands ? "images_and_bands" : "images"; }

nlohmann::json paramsJson(const ImageIndexParams& p) {
    return {{"kind", "hnsw"}, {"links", p.links}, {"ef_construction", p.efConstruction}, {"seed", p.seed}};
}

}  // namespace

struct ImageIndex::Impl {
    const RetrievalKb* kb = nullptr;
    std::unique_ptr<RowSpace> space;
    std::array<std::unique_ptr<Graph>, 3> graphs;  // per axis; null for an axis without rays
    std::array<std::vector<std::size_t>, 3> axisRays;
    std::string fingerprint, params;
    // The KB's nearest-distance yardsticks, without and with the ray bands, computed through
    // the graphs when they were built; absent from an index stored before they were kept.
    std::array<std::optional<DistanceReference>, 2> references;

    explicit Impl(const RetrievalKb& k) : kb(&k), space(std::make_unique<RowSpace>(k.dim, k.bandDim)) {
        for (std::size_t i = 0; i < k.size(); ++i) axisRays[std::size_t(k.rays[i].ray.axis)].push_back(i);
    }
};

ImageIndex::ImageIndex(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ImageIndex::~ImageIndex() = default;

const RetrievalKb& ImageIndex::kb() const { return *impl_->kb; }

std::string imageIndexFingerprint(const RetrievalKb& kb) {
    Digest d;
    d.add(kb.extractorId);
    d.addValue(kb.dim);
    d.add(kb.bandExtractorId);
    d.addValue(kb.bandDim);
    d.addValue(kb.size());
    for (const KbRay& r : kb.rays) d.addValue(r.id), d.addValue(r.volumeId), d.addValue(r.ray.axis);
    d.add(kb.imageFeatures);
    d.add(kb.imageA.data(), kb.imageA.size() * sizeof(std::uint32_t));
    d.add(kb.imageB.data(), kb.imageB.size() * sizeof(std::uint32_t));
    d.add(kb.bandA);
    d.add(kb.bandB);
    return d.hex();
}

std::unique_ptr<ImageIndex> ImageIndex::build(const RetrievalKb& kb, const ImageIndexParams& p) {
    if (!kb.hasFeatures()) throw Error("an image index needs the KB loaded with image features");
    if (p.links < 2 || p.links > 1000) throw Error("links per node must be 2..1000", "links");
    if (p.efConstruction < 1) throw Error("the construction breadth must be positive", "ef-construction");
    auto impl = std::make_unique<Impl>(kb);
    impl->fingerprint = imageIndexFingerprint(kb);
    constexpr std::size_t kChunk = 256;  // rays inserted between progress steps
    std::size_t chunks = 0;
    for (const auto& rays : impl->axisRays) chunks += (rays.size() + kChunk - 1) / kChunk;
    Progress progress("indexing " + std::to_string(kb.size()) + " rays", chunks, p.progress);
    for (int axis = 0; axis < 3; ++axis) {
        const std::vector<std::size_t>& rays = impl->axisRays[std::size_t(axis)];
        if (rays.empty()) continue;
        auto g = std::make_unique<Graph>(impl->space.get(), rays.size(), p.links, p.efConstruction, p.seed + std::size_t(axis));
        for (std::size_t k = 0; k < rays.size(); ++k) {
            const Row r = rowOf(kb, rays[k]);
            g->addPoint(&r, rays[k]);
            if ((k + 1) % kChunk == 0 || k + 1 == rays.size()) progress.step();
        }
        impl->graphs[std::size_t(axis)] = std::move(g);
    }
    progress.finish();
    std::unique_ptr<ImageIndex> index(new ImageIndex(std::move(impl)));
    // Kept with the index so that a query process need not find them: 256 searches wide
    // enough to read most of a large KB's features, which would all become resident.
    nlohmann::json params = paramsJson(p), stored = nlohmann::json::object();
    for (const bool withBands : {false, true}) {
        const DistanceReference r = imageDistanceReference(kb, withBands, kReferenceSamples, index.get());
        index->impl_->references[withBands] = r;
        stored[referenceKey(withBands)] = {{"samples", r.samples}, {"median", r.median}, {"p99", r.p99}};
    }
    params["reference"] = stored;
    index->impl_->params = params.dump();
    return index;
}

const DistanceReference* ImageIndex::reference(bool withBands) const {
    const auto& r = impl_->references[withBands];
    return r ? &*r : nullptr;
}

KbImageIndex ImageIndex::toStored() const {
    std::vector<unsigned char> out(kMagic, kMagic + sizeof kMagic);
    std::vector<unsigned char> body;
    for (const auto& g : impl_->graphs) {
        std::vector<unsigned char> bytes;
        if (g) {
            // The rows' pointers mean nothing outside this process: stored as zeros.
            for (std::size_t i = 0; i < g->cur_element_count; ++i)
                std::memset(g->getDataByInternalId(hnswlib::tableint(i)), 0, sizeof(Row));
            MemFile f;
            g->saveIndex(f.path());
            bindRows(*g, *impl_->kb);
            bytes = f.read();
        }
        putU64(out, bytes.size());
        const std::uint32_t c = crc(bytes.data(), bytes.size());
        for (int i = 0; i < 4; ++i) out.push_back(static_cast<unsigned char>(c >> (8 * i)));
        body.insert(body.end(), bytes.begin(), bytes.end());
    }
    out.insert(out.end(), body.begin(), body.end());
    return {impl_->kb->extractorId, "", impl_->fingerprint, impl_->params, std::move(out)};
}

std::unique_ptr<ImageIndex> ImageIndex::load(const KbImageIndex& stored, const std::string& kbUid, const RetrievalKb& kb,
                                             const std::string& where) {
    if (stored.kbUid.empty() || stored.kbUid != kbUid) refuse("was built for another KB", where);
    if (stored.extractorId != kb.extractorId) refuse("indexes the features of " + stored.extractorId + ", not " + kb.extractorId, where);
    const std::vector<unsigned char>& bytes = stored.data;
    if (bytes.size() < kHeaderBytes || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
        refuse(damaged("not an index cbrtf wrote, or cut short"), where);
    auto impl = std::make_unique<Impl>(kb);
    if (imageIndexFingerprint(kb) != stored.fingerprint)
        refuse("is stale: the KB's rays or features changed since it was built", where);
    impl->fingerprint = stored.fingerprint;
    impl->params = stored.params;
    const nlohmann::json params = nlohmann::json::parse(stored.params, nullptr, false);
    if (!params.is_object()) refuse(damaged("its parameters are not a JSON object"), where);
    if (const auto r = params.find("reference"); r != params.end()) {
        for (const bool withBands : {false, true}) {
            const auto e = r->find(referenceKey(withBands));
            const auto has = [&](const char* key) { return e != r->end() && e->is_object() && e->contains(key) && e->at(key).is_number(); };
            if (!has("samples") || !e->at("samples").is_number_unsigned() || !has("median") || !has("p99"))
                refuse(damaged("its distance reference is incomplete"), where);
            impl->references[withBands] =
                DistanceReference{e->at("samples").get<std::size_t>(), e->at("median").get<double>(), e->at("p99").get<double>()};
        }
    }
    std::size_t at = kHeaderBytes;
    for (std::size_t axis = 0; axis < 3; ++axis) {
        const unsigned char* h = bytes.data() + sizeof kMagic + axis * 12;
        const std::uint64_t length = getU64(h);
        const std::uint32_t sum = std::uint32_t(h[8]) | std::uint32_t(h[9]) << 8 | std::uint32_t(h[10]) << 16 |
                                  std::uint32_t(h[11]) << 24;
        if (length > bytes.size() - at) refuse(damaged("truncated: " + std::to_string(bytes.size()) + " bytes"), where);
        const unsigned char* graph = bytes.data() + at;
        at += length;
        if (crc(graph, length) != sum) refuse(damaged("a graph's checksum does not match"), where);
        const std::vector<std::size_t>& rays = impl->axisRays[axis];
        if (rays.empty() != (length == 0)) refuse(damaged("its graphs do not match this KB's axes"), where);
        if (rays.empty()) continue;
        checkGraphHeader(graph, length, rays.size(), where);
        MemFile f;
        f.write(graph, length);
        std::unique_ptr<Graph> g;
        try {
            g = std::make_unique<Graph>(impl->space.get(), f.path());
        } catch (const std::exception& e) {
            refuse(damaged(std::string("hnswlib: ") + e.what()), where);
        }
        checkGraph(*g, kb, int(axis), where);
        bindRows(*g, kb);
        impl->graphs[axis] = std::move(g);
    }
    if (at != bytes.size()) refuse(damaged("bytes beyond its graphs"), where);
    return std::unique_ptr<ImageIndex>(new ImageIndex(std::move(impl)));
}

std::vector<std::size_t> ImageIndex::candidates(const Tiq& q, bool withBands, std::size_t k, std::size_t breadth,
                                                const IdFilter& allow) const {
    if (q.axis < 0 || q.axis > 2 || !impl_->graphs[std::size_t(q.axis)]) return {};
    const Graph& g = *impl_->graphs[std::size_t(q.axis)];
    Row query{q.featureA, q.featureB};
    if (withBands && q.bandA && q.bandB && impl_->kb->hasBandFeatures()) query.bandA = q.bandA, query.bandB = q.bandB;
    const std::size_t n = g.cur_element_count;
    std::size_t want = std::min(n, std::max(k, breadth));
    for (;;) {
        // hnswlib's search breadth is max(ef, k): asking for `want` results searches that wide.
        std::vector<std::size_t> out;
        for (const auto& [d, label] : g.searchKnnCloserFirst(&query, want))
            if (!allow || allow(label)) out.push_back(label);
        if (out.size() >= k || want == n) return out;
        want = std::min(n, 2 * want);
    }
}

KbIndexReport indexKb(KbStore& kb, const std::string& extractorId, const ImageIndexParams& params) {
    const auto t0 = std::chrono::steady_clock::now();
    std::string id = extractorId;
    if (id.empty()) {
        const auto all = kb.extractors();
        if (all.empty()) throw Error("the KB has no image features to index; run `cbrtf kb features`", kb.path().string());
        id = all.front().id;
    }
    const RetrievalKb rk = loadRetrievalKb(kb, id);
    const auto index = ImageIndex::build(rk, params);
    KbImageIndex stored = index->toStored();
    const std::size_t bytes = stored.data.size();
    kb.putImageIndex(std::move(stored));
    return {id, rk.size(), bytes, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()};
}

bool attachStoredImageIndex(Retriever& retriever, const KbStore& kb) {
    const RetrievalKb& rk = retriever.kb();
    if (!rk.hasFeatures()) return false;
    const auto stored = kb.imageIndex(rk.extractorId);
    if (!stored) return false;
    retriever.setImageIndex(ImageIndex::load(*stored, kb.uid(), rk, kb.path().string()));
    return true;
}

std::vector<std::string> imageIndexFaults(const KbStore& kb) {
    std::vector<std::string> faults;
    for (const std::string& id : kb.imageIndexExtractors()) {
        try {
            const auto stored = kb.imageIndex(id);
            const RetrievalKb rk = loadRetrievalKb(kb, id);
            ImageIndex::load(*stored, kb.uid(), rk, kb.path().string());
        } catch (const Error& e) {
            faults.push_back("image index of " + id + ": " + e.reason());
        }
    }
    return faults;
}

}  // namespace cbr
