// SQLite storage of the KB. Small RAII wrappers keep statements and transactions safe;
// vectors and images go in as little-endian BLOBs (pixels as zlib-compressed int16).
#include "kb/kb_store.h"

#include <sqlite3.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>

#include <nlohmann/json.hpp>

#include "core/error.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace cbr {
namespace {

// Larger slice images are not something cbrtf writes: a KB claiming them is damaged.
constexpr int kMaxImageSide = 1 << 14;

// Readers (another `kb info`, a server) may hold the file briefly while a build commits.
constexpr int kBusyTimeoutMs = 10000;

const char* kSchema = R"SQL(
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE volumes(
  id INTEGER PRIMARY KEY, name TEXT NOT NULL UNIQUE, source TEXT NOT NULL,
  geometry TEXT NOT NULL,          -- {"dims":[..],"spacing":[..],"origin":[..],"direction":[9]}
  soi_stats TEXT NOT NULL,         -- per label: voxels, mean, stddev, min, max, p02, p50, p98
  added_at TEXT NOT NULL DEFAULT (datetime('now')));
CREATE TABLE images(
  id INTEGER PRIMARY KEY, volume_id INTEGER NOT NULL REFERENCES volumes(id),
  normal_axis INTEGER NOT NULL, slice_index INTEGER NOT NULL,
  width INTEGER NOT NULL, height INTEGER NOT NULL,
  frame TEXT NOT NULL,             -- {"origin":[..],"u":[..],"v":[..],"u_spacing":..,"v_spacing":..}
  pixels BLOB NOT NULL);           -- zlib(int16 HU, row-major)
CREATE TABLE rays(
  id INTEGER PRIMARY KEY, volume_id INTEGER NOT NULL REFERENCES volumes(id),
  axis INTEGER NOT NULL, grid_u INTEGER NOT NULL, grid_v INTEGER NOT NULL,
  entry_mm TEXT NOT NULL, exit_mm TEXT NOT NULL, entry_voxel TEXT NOT NULL, exit_voxel TEXT NOT NULL,
  step_mm REAL NOT NULL, samples INTEGER NOT NULL,
  intensity BLOB NOT NULL,         -- float32 HU
  labels BLOB NOT NULL,            -- uint8 label values
  sois TEXT NOT NULL,              -- comma-separated SOI names
  image_a INTEGER NOT NULL REFERENCES images(id), image_b INTEGER NOT NULL REFERENCES images(id));
CREATE INDEX rays_by_volume ON rays(volume_id);
CREATE INDEX images_by_volume ON images(volume_id);
CREATE TABLE extractors(id TEXT PRIMARY KEY, dim INTEGER NOT NULL, description TEXT NOT NULL, params TEXT NOT NULL);
CREATE TABLE features(
  extractor TEXT NOT NULL REFERENCES extractors(id), image_id INTEGER NOT NULL REFERENCES images(id),
  vec BLOB NOT NULL, PRIMARY KEY(extractor, image_id));
CREATE TABLE ray_features(         -- per-ray features of the ray's band in each co-planar image
  extractor TEXT NOT NULL REFERENCES extractors(id), ray_id INTEGER NOT NULL REFERENCES rays(id),
  vec_a BLOB NOT NULL, vec_b BLOB NOT NULL, PRIMARY KEY(extractor, ray_id));
)SQL";

// Image-stage indexes came after schema 3: KBs made before have no such table until their
// first index is stored, and readers take a missing table as no index.
const char* kImageIndexTable = R"SQL(
CREATE TABLE IF NOT EXISTS image_index(
  extractor TEXT PRIMARY KEY,      -- the image features it indexes
  kb_uid TEXT NOT NULL,            -- meta 'kb_uid' of the KB it was built on
  fingerprint TEXT NOT NULL,       -- of the rays and features it indexes
  params TEXT NOT NULL,            -- JSON: how it was built
  data BLOB NOT NULL);
)SQL";

class Stmt {
public:
    Stmt(sqlite3* db, const char* sql, const std::string& where) : db_(db), where_(where) {
        if (sqlite3_prepare_v2(db, sql, -1, &s_, nullptr) != SQLITE_OK) fail();
    }
    ~Stmt() { sqlite3_finalize(s_); }
    Stmt(const Stmt&) = delete;
    Stmt& operator=(const Stmt&) = delete;

    Stmt& bind(int i, std::int64_t v) { return check(sqlite3_bind_int64(s_, i, v)); }
    Stmt& bind(int i, double v) { return check(sqlite3_bind_double(s_, i, v)); }
    Stmt& bind(int i, const std::string& v) { return check(sqlite3_bind_text(s_, i, v.c_str(), int(v.size()), SQLITE_TRANSIENT)); }
    Stmt& blob(int i, const void* p, std::size_t n) { return check(sqlite3_bind_blob(s_, i, p, int(n), SQLITE_TRANSIENT)); }
    bool step() {
        const int rc = sqlite3_step(s_);
        if (rc == SQLITE_ROW) return true;
        if (rc != SQLITE_DONE) fail();
        return false;
    }
    void run() {
        step();
        sqlite3_reset(s_);
    }
    std::int64_t i64(int c) const { return sqlite3_column_int64(s_, c); }
    std::size_t bytes(int c) const { return std::size_t(sqlite3_column_bytes(s_, c)); }
    double real(int c) const { return sqlite3_column_double(s_, c); }
    std::string text(int c) const {
        const auto* p = sqlite3_column_text(s_, c);
        return p ? reinterpret_cast<const char*>(p) : "";
    }
    template <class T>
    std::vector<T> vec(int c) const {
        const auto n = std::size_t(sqlite3_column_bytes(s_, c));
        std::vector<T> out(n / sizeof(T));
        if (n) std::memcpy(out.data(), sqlite3_column_blob(s_, c), out.size() * sizeof(T));
        return out;
    }

private:
    Stmt& check(int rc) {
        if (rc != SQLITE_OK) fail();
        return *this;
    }
    [[noreturn]] void fail() {
        const int code = sqlite3_errcode(db_);
        if (code == SQLITE_NOTADB) throw Error("not a cbrtf KB (the file is not an SQLite database)", where_);
        if (code == SQLITE_CORRUPT) throw Error("the KB file is corrupt", where_);
        throw Error(std::string("database error: ") + sqlite3_errmsg(db_), where_);
    }
    sqlite3* db_;
    sqlite3_stmt* s_ = nullptr;
    std::string where_;
};

json vecJson(Vec3 v) { return json::array({v.x, v.y, v.z}); }
Vec3 jsonVec(const json& j) { return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()}; }

json geometryJson(const Geometry& g) {
    return {{"dims", g.dims}, {"spacing", vecJson(g.spacing)}, {"origin", vecJson(g.origin)}, {"direction", g.direction}};
}
Geometry jsonGeometry(const json& j) {
    Geometry g;
    g.dims = j.at("dims").get<std::array<int, 3>>();
    g.spacing = jsonVec(j.at("spacing"));
    g.origin = jsonVec(j.at("origin"));
    g.direction = j.at("direction").get<std::array<double, 9>>();
    return g;
}

json statsJson(const std::vector<LabelIntensityStats>& stats, const SoiVocabulary& vocab) {
    json out = json::object();
    for (const auto& s : stats)
        out[s.label < vocab.size() ? vocab.names[s.label] : std::to_string(s.label)] = {
            {"label", s.label}, {"voxels", s.voxels}, {"mean", s.mean}, {"stddev", s.stddev}, {"min", s.min},
            {"max", s.max}, {"p02", s.p02}, {"p50", s.p50}, {"p98", s.p98}};
    return out;
}
std::vector<LabelIntensityStats> jsonStats(const json& j) {
    std::vector<LabelIntensityStats> out;
    for (const auto& [name, s] : j.items())
        out.push_back({s.at("label").get<std::uint8_t>(), s.at("voxels").get<std::uint64_t>(), s.at("mean"), s.at("stddev"),
                       s.at("min"), s.at("max"), s.at("p02"), s.at("p50"), s.at("p98")});
    std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.label < b.label; });
    return out;
}

std::vector<unsigned char> compressPixels(const std::vector<float>& px) {
    std::vector<std::int16_t> hu(px.size());
    for (std::size_t i = 0; i < px.size(); ++i) hu[i] = std::int16_t(std::clamp(std::lround(px[i]), -32768L, 32767L));
    uLongf n = compressBound(hu.size() * 2);
    std::vector<unsigned char> out(n);
    if (compress2(out.data(), &n, reinterpret_cast<const Bytef*>(hu.data()), hu.size() * 2, 1) != Z_OK)
        throw Error("cannot compress a slice image");
    out.resize(n);
    return out;
}

std::vector<float> decompressPixels(const std::vector<unsigned char>& z, std::size_t count, const std::string& where) {
    std::vector<std::int16_t> hu(count);
    uLongf n = count * 2;
    if (uncompress(reinterpret_cast<Bytef*>(hu.data()), &n, z.data(), z.size()) != Z_OK || n != count * 2)
        throw Error("a slice image in the KB is corrupt", where);
    return {hu.begin(), hu.end()};
}

// What a loader found wrong in a row: one line naming the table, the row and the fault.
[[noreturn]] void damaged(const std::string& where, const std::string& table, std::int64_t row, const std::string& what) {
    throw Error("the KB is damaged: table " + table + ", row " + std::to_string(row) + ": " + what +
                    " (`cbrtf kb check` lists every fault)",
                where);
}

// `read()` with a malformed JSON column reported as damage instead of the JSON library's words.
template <class Read>
auto withJson(const std::string& where, const std::string& table, std::int64_t row, Read&& read) {
    try {
        return read();
    } catch (const json::exception&) {
        damaged(where, table, row, "a JSON column is malformed or lacks a field");
    }
}

// A row of (id, name, source, geometry, soi_stats).
KbVolumeRecord volumeRecord(const Stmt& s, const std::string& where) {
    const std::int64_t id = s.i64(0);
    KbVolumeRecord v = withJson(where, "volumes", id, [&] {
        return KbVolumeRecord{id, s.text(1), s.text(2), jsonGeometry(json::parse(s.text(3))), jsonStats(json::parse(s.text(4)))};
    });
    for (int a = 0; a < 3; ++a)
        if (v.geom.dims[a] < 1 || !std::isfinite(v.geom.spacing[a]) || !(v.geom.spacing[a] > 0) || !std::isfinite(v.geom.origin[a]))
            damaged(where, "volumes", id, "the geometry needs positive dims and spacings and a finite origin");
    return v;
}

std::vector<std::string> splitNames(const std::string& csv) {
    std::vector<std::string> out;
    std::size_t start = 0;
    while (start < csv.size()) {
        const std::size_t end = std::min(csv.find(',', start), csv.size());
        out.push_back(csv.substr(start, end - start));
        start = end + 1;
    }
    return out;
}

std::string soiNames(const std::vector<std::uint8_t>& sois, const SoiVocabulary& vocab) {
    std::string out;
    for (auto s : sois) out += (out.empty() ? "" : ",") + vocab.names.at(s);
    return out;
}

}  // namespace

struct KbStore::Impl {
    fs::path path;
    sqlite3* db = nullptr;
    SoiVocabulary vocab;
    RayParams params;

    ~Impl() { sqlite3_close(db); }
    std::string where() const { return path.string(); }
    void exec(const char* sql) {
        char* msg = nullptr;
        if (sqlite3_exec(db, sql, nullptr, nullptr, &msg) != SQLITE_OK) {
            const int code = sqlite3_errcode(db);
            std::string m = msg ? msg : "unknown";
            sqlite3_free(msg);
            if (code == SQLITE_NOTADB) throw Error("not a cbrtf KB (the file is not an SQLite database)", where());
            throw Error("database error: " + m, where());
        }
    }
    std::string metaValue(const std::string& key) {
        Stmt s(db, "SELECT value FROM meta WHERE key = ?", where());
        s.bind(1, key);
        if (!s.step()) throw Error("not a cbrtf KB (meta has no '" + key + "')", where());
        return s.text(0);
    }
    void putMeta(const std::string& key, const std::string& value) {
        Stmt s(db, "INSERT OR REPLACE INTO meta(key, value) VALUES(?, ?)", where());
        s.bind(1, key).bind(2, value).run();
    }
    bool hasTable(const std::string& name) {
        Stmt s(db, "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = ?", where());
        s.bind(1, name);
        return s.step() && s.i64(0) > 0;
    }
};

KbStore::KbStore(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
KbStore::KbStore(KbStore&&) noexcept = default;
KbStore& KbStore::operator=(KbStore&&) noexcept = default;
KbStore::~KbStore() = default;

const SoiVocabulary& KbStore::vocab() const { return impl_->vocab; }
const RayParams& KbStore::params() const { return impl_->params; }
const fs::path& KbStore::path() const { return impl_->path; }

KbStore KbStore::create(const fs::path& path, const SoiVocabulary& vocab, const RayParams& params) {
    std::error_code ec;
    if (fs::exists(path, ec)) throw Error("KB file already exists", path.string());
    auto impl = std::make_unique<Impl>();
    impl->path = path;
    impl->vocab = vocab;
    impl->params = params;
    if (sqlite3_open_v2(path.c_str(), &impl->db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) != SQLITE_OK)
        throw Error("cannot create KB file", path.string());
    sqlite3_busy_timeout(impl->db, kBusyTimeoutMs);
    impl->exec("PRAGMA foreign_keys = ON");
    impl->exec("BEGIN");
    impl->exec(kSchema);
    impl->exec(kImageIndexTable);
    impl->putMeta("application", kKbApplication);
    impl->putMeta("schema_version", std::to_string(kKbSchemaVersion));
    impl->putMeta("vocabulary", json(vocab.names).dump());
    impl->putMeta("ray_params", json{{"rays_per_axis", params.raysPerAxis}, {"step_mm", params.stepMm}, {"min_run", params.minRun}}.dump());
    impl->exec("COMMIT");
    return KbStore(std::move(impl));
}

KbStore KbStore::open(const fs::path& path, bool writable) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error("no such KB file", path.string());
    if (!fs::is_regular_file(path, ec)) throw Error("KB path is not a file", path.string());
    auto impl = std::make_unique<Impl>();
    impl->path = path;
    const int flags = writable ? SQLITE_OPEN_READWRITE : SQLITE_OPEN_READONLY;
    if (sqlite3_open_v2(path.c_str(), &impl->db, flags, nullptr) != SQLITE_OK)
        throw Error("cannot open KB file", path.string());
    sqlite3_busy_timeout(impl->db, kBusyTimeoutMs);
    {
        Stmt s(impl->db, "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'meta'", impl->where());
        s.step();
        if (s.i64(0) == 0) throw Error("not a cbrtf KB (an SQLite file without the KB's tables)", path.string());
    }
    if (impl->metaValue("application") != kKbApplication) throw Error("not a cbrtf KB (another application's database)", path.string());
    const std::string version = impl->metaValue("schema_version");
    if (version != std::to_string(kKbSchemaVersion))
        throw Error("KB schema version " + version + " is not the version this cbrtf reads (" + std::to_string(kKbSchemaVersion) +
                        "); rebuild it from its volumes with `cbrtf kb build --force`",
                    path.string());
    try {
        impl->vocab.names = json::parse(impl->metaValue("vocabulary")).get<std::vector<std::string>>();
        const json p = json::parse(impl->metaValue("ray_params"));
        impl->params = {p.at("rays_per_axis"), p.at("step_mm"), p.at("min_run")};
    } catch (const json::exception& e) {
        throw Error("the KB's meta table is damaged: " + std::string(e.what()), path.string());
    }
    impl->exec("PRAGMA foreign_keys = ON");
    return KbStore(std::move(impl));
}

std::optional<KbVolumeRecord> KbStore::findVolume(const std::string& name) const {
    Stmt s(impl_->db, "SELECT id, name, source, geometry, soi_stats FROM volumes WHERE name = ?", impl_->where());
    s.bind(1, name);
    if (!s.step()) return std::nullopt;
    return volumeRecord(s, impl_->where());
}

std::vector<KbVolumeRecord> KbStore::volumes() const {
    Stmt s(impl_->db, "SELECT id, name, source, geometry, soi_stats FROM volumes ORDER BY id", impl_->where());
    std::vector<KbVolumeRecord> out;
    while (s.step()) out.push_back(volumeRecord(s, impl_->where()));
    return out;
}

std::int64_t KbStore::addVolume(const std::string& name, const std::string& source, const Geometry& geom,
                                const std::vector<LabelIntensityStats>& stats, const VolumeRays& rays) {
    Impl& m = *impl_;
    m.exec("BEGIN IMMEDIATE");
    try {
        Stmt vol(m.db, "INSERT INTO volumes(name, source, geometry, soi_stats) VALUES(?, ?, ?, ?)", m.where());
        vol.bind(1, name).bind(2, source).bind(3, geometryJson(geom).dump()).bind(4, statsJson(stats, m.vocab).dump()).run();
        const std::int64_t volumeId = sqlite3_last_insert_rowid(m.db);

        Stmt img(m.db,
                 "INSERT INTO images(volume_id, normal_axis, slice_index, width, height, frame, pixels) VALUES(?,?,?,?,?,?,?)",
                 m.where());
        std::vector<std::int64_t> imageIds;
        for (const SliceImage& im : rays.images) {
            const json frame = {{"origin", vecJson(im.origin)}, {"u", vecJson(im.u)}, {"v", vecJson(im.v)},
                                {"u_spacing", im.uSpacing}, {"v_spacing", im.vSpacing}};
            const auto z = compressPixels(im.pixels);
            img.bind(1, volumeId).bind(2, std::int64_t(im.normalAxis)).bind(3, std::int64_t(im.sliceIndex));
            img.bind(4, std::int64_t(im.width)).bind(5, std::int64_t(im.height)).bind(6, frame.dump()).blob(7, z.data(), z.size());
            img.run();
            imageIds.push_back(sqlite3_last_insert_rowid(m.db));
        }
        Stmt ray(m.db,
                 "INSERT INTO rays(volume_id, axis, grid_u, grid_v, entry_mm, exit_mm, entry_voxel, exit_voxel, step_mm, "
                 "samples, intensity, labels, sois, image_a, image_b) VALUES(?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
                 m.where());
        for (const RayRecord& r : rays.rays) {
            const RayProfile& p = r.profile;
            ray.bind(1, volumeId).bind(2, std::int64_t(r.axis)).bind(3, std::int64_t(r.gridU)).bind(4, std::int64_t(r.gridV));
            ray.bind(5, vecJson(p.entryMm).dump()).bind(6, vecJson(p.exitMm).dump());
            ray.bind(7, vecJson(p.entryVoxel).dump()).bind(8, vecJson(p.exitVoxel).dump());
            ray.bind(9, p.stepMm).bind(10, std::int64_t(p.intensity.size()));
            ray.blob(11, p.intensity.data(), p.intensity.size() * sizeof(float));
            ray.blob(12, p.labels.data(), p.labels.size());
            ray.bind(13, soiNames(r.sois, m.vocab));
            ray.bind(14, imageIds.at(r.imageA)).bind(15, imageIds.at(r.imageB));
            ray.run();
        }
        m.exec("COMMIT");
        return volumeId;
    } catch (...) {
        sqlite3_exec(m.db, "ROLLBACK", nullptr, nullptr, nullptr);
        throw;
    }
}

std::vector<KbRay> KbStore::rays() const {
    std::vector<KbRay> out;
    forEachRay([&](KbRay& k) { out.push_back(std::move(k)); });
    return out;
}

KbRayTotals KbStore::rayTotals() const {
    Stmt s(impl_->db, "SELECT count(*), total(samples) FROM rays", impl_->where());
    s.step();
    return {s.i64(0), std::int64_t(s.real(1))};
}

void KbStore::forEachRay(const std::function<void(KbRay&)>& visit) const {
    const std::string where = impl_->where();
    Stmt s(impl_->db,
           "SELECT id, volume_id, axis, grid_u, grid_v, entry_mm, exit_mm, entry_voxel, exit_voxel, step_mm, intensity, "
           "labels, sois, image_a, image_b, samples FROM rays ORDER BY id",
           where);
    while (s.step()) {
        KbRay k;
        k.id = s.i64(0);
        k.volumeId = s.i64(1);
        RayRecord& r = k.ray;
        r.axis = int(s.i64(2));
        r.gridU = int(s.i64(3));
        r.gridV = int(s.i64(4));
        withJson(where, "rays", k.id, [&] {
            r.profile.entryMm = jsonVec(json::parse(s.text(5)));
            r.profile.exitMm = jsonVec(json::parse(s.text(6)));
            r.profile.entryVoxel = jsonVec(json::parse(s.text(7)));
            r.profile.exitVoxel = jsonVec(json::parse(s.text(8)));
            return 0;
        });
        r.profile.stepMm = s.real(9);
        const std::int64_t samples = s.i64(15);
        if (samples < 1) damaged(where, "rays", k.id, "it has no samples");
        if (s.bytes(10) != std::size_t(samples) * sizeof(float))
            damaged(where, "rays", k.id, "the intensity profile has " + std::to_string(s.bytes(10)) + " bytes, not " +
                                             std::to_string(samples) + " float32 samples");
        if (s.bytes(11) != std::size_t(samples))
            damaged(where, "rays", k.id, "the label profile has " + std::to_string(s.bytes(11)) + " bytes, not one per sample (" +
                                             std::to_string(samples) + ")");
        if (r.axis < 0 || r.axis > 2) damaged(where, "rays", k.id, "axis " + std::to_string(r.axis) + " is not 0, 1 or 2");
        if (!std::isfinite(r.profile.stepMm) || !(r.profile.stepMm > 0)) damaged(where, "rays", k.id, "the step is not positive");
        r.profile.intensity = s.vec<float>(10);
        r.profile.labels = s.vec<std::uint8_t>(11);
        for (std::uint8_t l : r.profile.labels)
            if (l >= impl_->vocab.size())
                damaged(where, "rays", k.id, "label value " + std::to_string(l) + " lies outside the vocabulary (" +
                                                 std::to_string(impl_->vocab.size()) + " labels)");
        for (float v : r.profile.intensity)
            if (!std::isfinite(v)) damaged(where, "rays", k.id, "the intensity profile holds a non-finite value");
        for (const auto& name : splitNames(s.text(12))) {
            const auto v = impl_->vocab.find(name);
            if (!v || !impl_->vocab.isSoi(*v)) damaged(where, "rays", k.id, "SOI '" + name + "' is not in the vocabulary");
            r.sois.push_back(*v);
        }
        r.imageA = int(s.i64(13));
        r.imageB = int(s.i64(14));
        visit(k);
    }
}

SliceImage KbStore::image(std::int64_t imageId) const {
    Stmt s(impl_->db, "SELECT normal_axis, slice_index, width, height, frame, pixels FROM images WHERE id = ?", impl_->where());
    s.bind(1, imageId);
    if (!s.step()) throw Error("the KB has no image " + std::to_string(imageId), impl_->where());
    SliceImage im;
    im.normalAxis = int(s.i64(0));
    im.sliceIndex = int(s.i64(1));
    im.width = int(s.i64(2));
    im.height = int(s.i64(3));
    if (im.width < 1 || im.height < 1 || im.width > kMaxImageSide || im.height > kMaxImageSide)
        damaged(impl_->where(), "images", imageId, "the image size is not 1.." + std::to_string(kMaxImageSide) + " pixels a side");
    withJson(impl_->where(), "images", imageId, [&] {
        const json f = json::parse(s.text(4));
        im.origin = jsonVec(f.at("origin"));
        im.u = jsonVec(f.at("u"));
        im.v = jsonVec(f.at("v"));
        im.uSpacing = f.at("u_spacing");
        im.vSpacing = f.at("v_spacing");
        return 0;
    });
    im.pixels = decompressPixels(s.vec<unsigned char>(5), std::size_t(im.width) * im.height, impl_->where());
    return im;
}

std::vector<std::int64_t> KbStore::imageIds() const {
    Stmt s(impl_->db, "SELECT id FROM images ORDER BY id", impl_->where());
    std::vector<std::int64_t> out;
    while (s.step()) out.push_back(s.i64(0));
    return out;
}

// Extractors that have vectors in `table` (features or ray_features).
std::vector<ExtractorInfo> extractorsWith(sqlite3* db, const std::string& table, const std::string& where) {
    const std::string sql = "SELECT id, dim, description, params FROM extractors WHERE id IN (SELECT DISTINCT extractor FROM " +
                            table + ") ORDER BY id";
    Stmt s(db, sql.c_str(), where);
    std::vector<ExtractorInfo> out;
    while (s.step()) out.push_back({s.text(0), int(s.i64(1)), s.text(2), s.text(3)});
    return out;
}

std::vector<ExtractorInfo> KbStore::extractors() const { return extractorsWith(impl_->db, "features", impl_->where()); }

std::vector<ExtractorInfo> KbStore::rayExtractors() const {
    return extractorsWith(impl_->db, "ray_features", impl_->where());
}

void KbStore::putFeatures(const ExtractorInfo& info, const std::vector<std::pair<std::int64_t, std::vector<float>>>& byImage) {
    Impl& m = *impl_;
    if (info.id.empty() || info.dim <= 0) throw Error("an extractor needs an id and a positive dimension", m.where());
    for (const auto& [id, v] : byImage)
        if (int(v.size()) != info.dim)
            throw Error("feature vector of image " + std::to_string(id) + " has " + std::to_string(v.size()) +
                            " values, the extractor " + std::to_string(info.dim),
                        m.where());
    m.exec("BEGIN IMMEDIATE");
    try {
        Stmt del(m.db, "DELETE FROM features WHERE extractor = ?", m.where());
        del.bind(1, info.id).run();
        Stmt ext(m.db, "INSERT OR REPLACE INTO extractors(id, dim, description, params) VALUES(?, ?, ?, ?)", m.where());
        ext.bind(1, info.id).bind(2, std::int64_t(info.dim)).bind(3, info.description).bind(4, info.params).run();
        Stmt put(m.db, "INSERT INTO features(extractor, image_id, vec) VALUES(?, ?, ?)", m.where());
        for (const auto& [id, v] : byImage) put.bind(1, info.id).bind(2, id).blob(3, v.data(), v.size() * sizeof(float)).run();
        m.exec("COMMIT");
    } catch (...) {
        sqlite3_exec(m.db, "ROLLBACK", nullptr, nullptr, nullptr);
        throw;
    }
}

// The stored dimension of an extractor, or 0 when it is not stored.
std::size_t KbStore::extractorDim(const std::string& extractorId) const {
    Stmt s(impl_->db, "SELECT dim FROM extractors WHERE id = ?", impl_->where());
    s.bind(1, extractorId);
    return s.step() ? std::size_t(std::max<std::int64_t>(0, s.i64(0))) : 0;
}

namespace {

// A feature vector of `dim` float32 values, finite.
std::vector<float> featureVector(const Stmt& s, int column, std::size_t dim, const std::string& where, const std::string& table,
                                 std::int64_t row) {
    if (s.bytes(column) != dim * sizeof(float))
        damaged(where, table, row, "a feature vector has " + std::to_string(s.bytes(column)) + " bytes, not the extractor's " +
                                       std::to_string(dim) + " float32 values");
    std::vector<float> v = s.vec<float>(column);
    for (float x : v)
        if (!std::isfinite(x)) damaged(where, table, row, "a feature vector holds a non-finite value");
    return v;
}

}  // namespace

std::map<std::int64_t, std::vector<float>> KbStore::features(const std::string& extractorId) const {
    std::map<std::int64_t, std::vector<float>> out;
    forEachFeature(extractorId, [&](std::int64_t image, std::vector<float>& v) { out[image] = std::move(v); });
    return out;
}

void KbStore::forEachFeature(const std::string& extractorId,
                             const std::function<void(std::int64_t, std::vector<float>&)>& visit) const {
    const std::size_t dim = extractorDim(extractorId);
    Stmt s(impl_->db, "SELECT image_id, vec FROM features WHERE extractor = ?", impl_->where());
    s.bind(1, extractorId);
    bool any = false;
    while (s.step()) {
        std::vector<float> v = featureVector(s, 1, dim, impl_->where(), "features", s.i64(0));
        visit(s.i64(0), v);
        any = true;
    }
    if (!any) {
        std::string known;
        for (const auto& e : extractors()) known += (known.empty() ? "" : ", ") + e.id;
        throw Error("the KB has no features for extractor '" + extractorId + "' (it has: " + (known.empty() ? "none" : known) +
                        "); run `cbrtf kb features`",
                    impl_->where());
    }
}

void KbStore::putRayFeatures(const ExtractorInfo& info, const std::vector<RayFeatureRow>& rows) {
    Impl& m = *impl_;
    if (info.id.empty() || info.dim <= 0) throw Error("an extractor needs an id and a positive dimension", m.where());
    for (const auto& r : rows)
        if (int(r.a.size()) != info.dim || int(r.b.size()) != info.dim)
            throw Error("band feature vectors of ray " + std::to_string(r.rayId) + " do not have the extractor's " +
                            std::to_string(info.dim) + " values",
                        m.where());
    m.exec("BEGIN IMMEDIATE");
    try {
        Stmt del(m.db, "DELETE FROM ray_features WHERE extractor = ?", m.where());
        del.bind(1, info.id).run();
        Stmt ext(m.db, "INSERT OR REPLACE INTO extractors(id, dim, description, params) VALUES(?, ?, ?, ?)", m.where());
        ext.bind(1, info.id).bind(2, std::int64_t(info.dim)).bind(3, info.description).bind(4, info.params).run();
        Stmt put(m.db, "INSERT INTO ray_features(extractor, ray_id, vec_a, vec_b) VALUES(?, ?, ?, ?)", m.where());
        for (const auto& r : rows)
            put.bind(1, info.id)
                .bind(2, r.rayId)
                .blob(3, r.a.data(), r.a.size() * sizeof(float))
                .blob(4, r.b.data(), r.b.size() * sizeof(float))
                .run();
        m.exec("COMMIT");
    } catch (...) {
        sqlite3_exec(m.db, "ROLLBACK", nullptr, nullptr, nullptr);
        throw;
    }
}

std::map<std::int64_t, std::pair<std::vector<float>, std::vector<float>>> KbStore::rayFeatures(
    const std::string& extractorId) const {
    std::map<std::int64_t, std::pair<std::vector<float>, std::vector<float>>> out;
    forEachRayFeature(extractorId, [&](std::int64_t ray, std::vector<float>& a, std::vector<float>& b) {
        out[ray] = {std::move(a), std::move(b)};
    });
    return out;
}

void KbStore::forEachRayFeature(
    const std::string& extractorId,
    const std::function<void(std::int64_t, std::vector<float>&, std::vector<float>&)>& visit) const {
    const std::size_t dim = extractorDim(extractorId);
    Stmt s(impl_->db, "SELECT ray_id, vec_a, vec_b FROM ray_features WHERE extractor = ?", impl_->where());
    s.bind(1, extractorId);
    while (s.step()) {
        std::vector<float> a = featureVector(s, 1, dim, impl_->where(), "ray_features", s.i64(0)),
                           b = featureVector(s, 2, dim, impl_->where(), "ray_features", s.i64(0));
        visit(s.i64(0), a, b);
    }
}

std::string KbStore::uid() const {
    Stmt s(impl_->db, "SELECT value FROM meta WHERE key = 'kb_uid'", impl_->where());
    return s.step() ? s.text(0) : "";
}

namespace {

// 128 random bits in hex: an identity, not a result, so it takes no seed.
std::string newUid() {
    std::random_device rd;
    std::string out;
    char b[9];
    for (int i = 0; i < 4; ++i) {
        std::snprintf(b, sizeof b, "%08x", unsigned(rd()));
        out += b;
    }
    return out;
}

}  // namespace

std::string KbStore::putImageIndex(KbImageIndex index) {
    Impl& m = *impl_;
    if (index.extractorId.empty() || index.data.empty()) throw Error("an image index needs an extractor id and bytes", m.where());
    if (index.data.size() > std::size_t(sqlite3_limit(m.db, SQLITE_LIMIT_LENGTH, -1)))
        throw Error("the image index (" + std::to_string(index.data.size()) + " bytes) is larger than SQLite stores in one row",
                    m.where());
    m.exec("BEGIN IMMEDIATE");
    try {
        index.kbUid = uid();
        if (index.kbUid.empty()) {
            index.kbUid = newUid();
            m.putMeta("kb_uid", index.kbUid);
        }
        m.exec(kImageIndexTable);
        Stmt put(m.db, "INSERT OR REPLACE INTO image_index(extractor, kb_uid, fingerprint, params, data) VALUES(?, ?, ?, ?, ?)",
                 m.where());
        put.bind(1, index.extractorId).bind(2, index.kbUid).bind(3, index.fingerprint).bind(4, index.params);
        put.blob(5, index.data.data(), index.data.size()).run();
        m.exec("COMMIT");
    } catch (...) {
        sqlite3_exec(m.db, "ROLLBACK", nullptr, nullptr, nullptr);
        throw;
    }
    return index.kbUid;
}

std::optional<KbImageIndex> KbStore::imageIndex(const std::string& extractorId) const {
    if (!impl_->hasTable("image_index")) return std::nullopt;
    Stmt s(impl_->db, "SELECT kb_uid, fingerprint, params, data FROM image_index WHERE extractor = ?", impl_->where());
    s.bind(1, extractorId);
    if (!s.step()) return std::nullopt;
    return KbImageIndex{extractorId, s.text(0), s.text(1), s.text(2), s.vec<unsigned char>(3)};
}

std::vector<std::string> KbStore::imageIndexExtractors() const {
    std::vector<std::string> out;
    if (!impl_->hasTable("image_index")) return out;
    Stmt s(impl_->db, "SELECT extractor FROM image_index ORDER BY extractor", impl_->where());
    while (s.step()) out.push_back(s.text(0));
    return out;
}

KbSummary KbStore::summary() const {
    KbSummary k;
    k.schemaVersion = kKbSchemaVersion;
    k.vocab = impl_->vocab;
    k.params = impl_->params;
    auto count = [&](const char* sql) {
        Stmt s(impl_->db, sql, impl_->where());
        s.step();
        return s.i64(0);
    };
    k.volumes = count("SELECT count(*) FROM volumes");
    k.images = count("SELECT count(*) FROM images");
    k.rays = count("SELECT count(*) FROM rays");
    for (std::size_t v = 2; v < k.vocab.size(); ++v) k.raysPerSoi[k.vocab.names[v]] = 0;
    Stmt s(impl_->db, "SELECT sois FROM rays", impl_->where());
    while (s.step())
        for (const auto& name : splitNames(s.text(0))) ++k.raysPerSoi[name];
    Stmt f(impl_->db,
           "SELECT e.id, (SELECT count(*) FROM features f WHERE f.extractor = e.id) + "
           "(SELECT count(*) FROM ray_features r WHERE r.extractor = e.id) FROM extractors e ORDER BY e.id",
           impl_->where());
    while (f.step()) k.featuresPerExtractor[f.text(0)] = f.i64(1);
    if (impl_->hasTable("image_index")) {
        Stmt x(impl_->db, "SELECT extractor, length(data) FROM image_index ORDER BY extractor", impl_->where());
        while (x.step()) k.imageIndexBytes[x.text(0)] = std::uint64_t(x.i64(1));
    }
    std::error_code ec;
    k.fileBytes = fs::file_size(impl_->path, ec);
    return k;
}

namespace {

// SQLite's check reports span lines ("*** in database main ***" then the fault).
std::string oneLine(std::string text) {
    std::replace(text.begin(), text.end(), '\n', ' ');
    return text;
}

}  // namespace

void KbStore::requireIntact() const {
    Stmt s(impl_->db, "PRAGMA quick_check(1)", impl_->where());
    if (s.step() && s.text(0) != "ok")
        throw Error("the KB file is damaged (SQLite: " + oneLine(s.text(0)) + "); `cbrtf kb check` lists the faults",
                    impl_->where());
}

std::vector<std::string> KbStore::check() const {
    std::vector<std::string> faults;
    // Each reader stops at its first damaged row (or page); the faults of the others still show.
    auto attempt = [&](auto&& read) {
        try {
            read();
        } catch (const Error& e) {
            faults.push_back(e.reason());
        }
    };
    attempt([&] {
        Stmt s(impl_->db, "PRAGMA integrity_check(100)", impl_->where());
        while (s.step())
            if (s.text(0) != "ok") faults.push_back("SQLite: " + oneLine(s.text(0)));
    });
    attempt([&] { volumes(); });
    attempt([&] { rays(); });
    attempt([&] {
        for (std::int64_t id : imageIds()) attempt([&] { image(id); });
    });
    std::vector<ExtractorInfo> imageExtractors, bandExtractors;
    attempt([&] { imageExtractors = extractors(); });
    attempt([&] { bandExtractors = rayExtractors(); });
    for (const ExtractorInfo& e : imageExtractors) attempt([&] { features(e.id); });
    for (const ExtractorInfo& e : bandExtractors) attempt([&] { rayFeatures(e.id); });
    // Rows that point at nothing, counted by one query each (`?` an extractor id, or unused).
    auto missing = [&](const char* sql, const std::string& extractor, const std::string& what) {
        attempt([&] {
            Stmt s(impl_->db, sql, impl_->where());
            s.bind(1, extractor);
            if (s.step() && s.i64(0)) faults.push_back(std::to_string(s.i64(0)) + " " + what);
        });
    };
    missing("SELECT count(*) FROM rays WHERE ? IS NOT NULL AND (image_a NOT IN (SELECT id FROM images) OR "
            "image_b NOT IN (SELECT id FROM images) OR volume_id NOT IN (SELECT id FROM volumes))",
            "", "rays name an image or volume the KB does not hold");
    for (const ExtractorInfo& e : imageExtractors)
        missing("SELECT count(*) FROM images WHERE id NOT IN (SELECT image_id FROM features WHERE extractor = ?)", e.id,
                "images have no features of " + e.id + "; run `cbrtf kb features`");
    for (const ExtractorInfo& e : bandExtractors)
        missing("SELECT count(*) FROM rays WHERE id NOT IN (SELECT ray_id FROM ray_features WHERE extractor = ?)", e.id,
                "rays have no band features of " + e.id + "; run `cbrtf kb features`");
    return faults;
}

}  // namespace cbr
