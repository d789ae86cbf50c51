// The phantom population (../shared/PHANTOM.md): one deterministic CT-like abdominal patient
// per (population seed, index). The anatomy is a set of implicit shapes (a layered body wall,
// a vertebral column, ellipsoid organs, networks of tapered tubes for vessels, ribs and bowel)
// deformed by smooth noise and classified voxel by voxel; CT values follow tissue, contrast
// phase and patient, then get a small blur and Gaussian noise. No I/O here: the NIfTI and
// 3D-IRCADb layouts are phantom_writer's job.

// Fused multiply-adds round differently from a product and a sum, and compilers emit them
// wherever the target CPU has them; the phantom's bytes must not depend on the CPU.
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#endif

#include "phantom/phantom.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <functional>
#include <optional>
#include <string_view>
#include <thread>

#include "core/error.h"
#include "volume/soi.h"

namespace cbr {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kFar = 1e9;

// ---------------------------------------------------------------------------------------
// Deterministic numerics. libm's exp/log/sin/atan may differ in the last bit between
// platforms, and one flipped bit can move a voxel across an organ boundary, so the phantom
// uses only IEEE-exact operations (+ - * / sqrt floor frexp ldexp) in a fixed order.

constexpr double kLn2Hi = 6.93147180369123816490e-01;
constexpr double kLn2Lo = 1.90821492927058770002e-10;
constexpr double kPio2Hi = 1.57079632673412561417e+00;
constexpr double kPio2Lo = 6.07710050650619224932e-11;

double detExp(double x) {
    if (x < -700) return 0;
    const double k = std::floor(x * 1.4426950408889634 + 0.5);
    const double r = (x - k * kLn2Hi) - k * kLn2Lo;
    double term = 1, sum = 1;
    for (int n = 1; n <= 14; ++n) {
        term *= r / n;
        sum += term;
    }
    return std::ldexp(sum, int(k));
}

double detLog(double x) {
    int e = 0;
    double m = std::frexp(x, &e);
    if (m < 0.70710678118654752) {
        m *= 2;
        --e;
    }
    const double s = (m - 1) / (m + 1), s2 = s * s;
    double power = s, sum = 0;
    for (int n = 1; n <= 17; n += 2) {
        sum += power / n;
        power *= s2;
    }
    return 2 * sum + e * kLn2Hi + e * kLn2Lo;
}

struct SinCos {
    double s, c;
};

SinCos detSinCos(double x) {
    const double k = std::floor(x / (kPi / 2) + 0.5);
    const double r = (x - k * kPio2Hi) - k * kPio2Lo;
    const double r2 = r * r;
    double ts = r, tc = 1, s = r, c = 1;
    for (int n = 1; n <= 8; ++n) {
        ts *= -r2 / double((2 * n) * (2 * n + 1));
        tc *= -r2 / double((2 * n - 1) * (2 * n));
        s += ts;
        c += tc;
    }
    switch (int(k - 4 * std::floor(k / 4))) {
        case 0: return {s, c};
        case 1: return {c, -s};
        case 2: return {-s, -c};
        default: return {-c, s};
    }
}

double detAtan(double t) {
    const bool negative = t < 0;
    t = std::abs(t);
    const bool inverted = t > 1;
    if (inverted) t = 1 / t;
    // Two half-angle steps bring t below tan(pi/16), where the series converges fast.
    t = t / (1 + std::sqrt(1 + t * t));
    t = t / (1 + std::sqrt(1 + t * t));
    const double t2 = t * t;
    double power = t, sum = 0;
    for (int n = 0; n < 12; ++n) {
        sum += (n % 2 ? -power : power) / (2 * n + 1);
        power *= t2;
    }
    double a = 4 * sum;
    if (inverted) a = kPi / 2 - a;
    return negative ? -a : a;
}

double detAtan2(double y, double x) {
    if (x > 0) return detAtan(y / x);
    if (x < 0) return y >= 0 ? detAtan(y / x) + kPi : detAtan(y / x) - kPi;
    return y > 0 ? kPi / 2 : (y < 0 ? -kPi / 2 : 0);
}

double lerp(double a, double b, double t) { return a + (b - a) * t; }
double clamp01(double t) { return std::clamp(t, 0.0, 1.0); }
double smoothstep(double e0, double e1, double x) {
    const double t = clamp01((x - e0) / (e1 - e0));
    return t * t * (3 - 2 * t);
}
// 1 at 0, falling smoothly to 0 at |t| = 1.
double bump(double t) {
    const double u = std::max(0.0, 1 - t * t);
    return u * u;
}
double smin(double a, double b, double k) {
    const double h = std::max(k - std::abs(a - b), 0.0) / k;
    return std::min(a, b) - h * h * k * 0.25;
}
double smax(double a, double b, double k) { return -smin(-a, -b, k); }

// ---------------------------------------------------------------------------------------
// Hashing and random numbers. Every component draws from its own stream, keyed by a tag, so
// adding a draw in one organ never shifts another's anatomy.

constexpr std::uint64_t kGolden = 0x9e3779b97f4a7c15ull;

std::uint64_t fmix(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

std::uint64_t hashPair(std::uint64_t a, std::uint64_t b) {
    return fmix(fmix(a + kGolden) ^ (b + 0x632be59bd9b4e019ull));
}

std::uint64_t hashTag(std::uint64_t seed, std::string_view tag) {
    std::uint64_t h = 1469598103934665603ull;
    for (char c : tag) {
        h ^= std::uint8_t(c);
        h *= 1099511628211ull;
    }
    return hashPair(seed, h);
}

// xoshiro256**, seeded through splitmix64. Never pass two draws as arguments of one call:
// argument evaluation order is unspecified, braced initialisers are sequenced.
class Rng {
public:
    explicit Rng(std::uint64_t seed) {
        for (auto& w : s_) {
            seed += kGolden;
            w = fmix(seed);
        }
    }
    std::uint64_t next() {
        const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
        const std::uint64_t t = s_[1] << 17;
        s_[2] ^= s_[0];
        s_[3] ^= s_[1];
        s_[1] ^= s_[2];
        s_[0] ^= s_[3];
        s_[2] ^= t;
        s_[3] = rotl(s_[3], 45);
        return result;
    }
    double uniform() { return double(next() >> 11) * 0x1.0p-53; }
    double range(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    int below(int n) { return std::min(n - 1, int(uniform() * n)); }
    bool chance(double p) { return uniform() < p; }
    double normal() {
        const double u1 = double((next() >> 11) + 1) * 0x1.0p-53;
        const double u2 = double(next() >> 11) * 0x1.0p-53;
        return std::sqrt(-2 * detLog(u1)) * detSinCos(2 * kPi * u2).c;
    }
    double jitter(double sd, double limit) { return std::clamp(normal() * sd, -limit, limit); }
    Vec3 jitter3(double sd, double limit) {
        const double x = jitter(sd, limit);
        const double y = jitter(sd, limit);
        const double z = jitter(sd, limit);
        return {x, y, z};
    }

private:
    static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
    std::array<std::uint64_t, 4> s_{};
};

// ---------------------------------------------------------------------------------------
// Smooth random fields.

// One octave of value noise: random values on a periodic 64^3 lattice of `cellMm` spacing,
// interpolated with smoothstep weights. Periodic, so shifted copies need no bounds.
class ValueNoise {
public:
    ValueNoise(std::uint64_t seed, double cellMm) : inv_(1.0 / cellMm), v_(std::size_t(kN) * kN * kN) {
        for (std::size_t i = 0; i < v_.size(); ++i)
            v_[i] = float(double(fmix(seed + kGolden * (i + 1)) >> 40) * 0x1.0p-23 - 1.0);
    }
    double operator()(Vec3 p) const {
        const Axis x = axis(p.x * inv_), y = axis(p.y * inv_), z = axis(p.z * inv_);
        auto at = [&](int i, int j, int k) { return double(v_[(std::size_t(k) * kN + j) * kN + i]); };
        const double y0z0 = lerp(at(x.i0, y.i0, z.i0), at(x.i1, y.i0, z.i0), x.w);
        const double y1z0 = lerp(at(x.i0, y.i1, z.i0), at(x.i1, y.i1, z.i0), x.w);
        const double y0z1 = lerp(at(x.i0, y.i0, z.i1), at(x.i1, y.i0, z.i1), x.w);
        const double y1z1 = lerp(at(x.i0, y.i1, z.i1), at(x.i1, y.i1, z.i1), x.w);
        return lerp(lerp(y0z0, y1z0, y.w), lerp(y0z1, y1z1, y.w), z.w);
    }

private:
    static constexpr int kN = 64;
    struct Axis {
        int i0, i1;
        double w;
    };
    static Axis axis(double t) {
        const double f = std::floor(t);
        const int i0 = int(static_cast<std::int64_t>(f) & (kN - 1));
        const double u = t - f;
        return {i0, (i0 + 1) & (kN - 1), u * u * (3 - 2 * u)};
    }
    double inv_;
    std::vector<float> v_;
};

// The patient's noise octaves. Independent uses sample them at fixed, far-apart offsets.
struct NoiseBank {
    ValueNoise coarse, medium, detail, fine;
    explicit NoiseBank(std::uint64_t seed)
        : coarse(hashTag(seed, "noise-coarse"), 45), medium(hashTag(seed, "noise-medium"), 18),
          detail(hashTag(seed, "noise-detail"), 8), fine(hashTag(seed, "noise-fine"), 3.5) {}
};

Vec3 channel(int c) { return {173.3 * c, -311.7 * c, 97.1 * c}; }

// A function of z sampled every millimetre by cubic Hermite interpolation of control points.
class ZTable {
public:
    ZTable() : v_(kN, 0.0) {}
    explicit ZTable(std::vector<std::array<double, 2>> ctrl) : v_(kN) {
        const std::size_t n = ctrl.size();
        std::vector<double> m(n, 0.0);
        for (std::size_t i = 0; i < n; ++i) {
            const std::size_t a = i == 0 ? 0 : i - 1, b = i + 1 == n ? i : i + 1;
            if (b > a) m[i] = (ctrl[b][1] - ctrl[a][1]) / (ctrl[b][0] - ctrl[a][0]);
        }
        for (int s = 0; s < kN; ++s) {
            const double z = kZ0 + s;
            if (z <= ctrl.front()[0]) { v_[s] = ctrl.front()[1]; continue; }
            if (z >= ctrl.back()[0]) { v_[s] = ctrl.back()[1]; continue; }
            std::size_t i = 0;
            while (ctrl[i + 1][0] < z) ++i;
            const double h = ctrl[i + 1][0] - ctrl[i][0], t = (z - ctrl[i][0]) / h;
            const double t2 = t * t, t3 = t2 * t;
            v_[s] = (2 * t3 - 3 * t2 + 1) * ctrl[i][1] + (t3 - 2 * t2 + t) * h * m[i] +
                    (-2 * t3 + 3 * t2) * ctrl[i + 1][1] + (t3 - t2) * h * m[i + 1];
        }
    }
    double operator()(double z) const {
        const double s = std::clamp(z - kZ0, 0.0, double(kN - 1) - 1e-9);
        const int i = int(s);
        return lerp(v_[i], v_[i + 1], s - i);
    }

private:
    static constexpr double kZ0 = -420;
    static constexpr int kN = 1041;
    std::vector<double> v_;
};

// ---------------------------------------------------------------------------------------
// Shape primitives (anatomical frame, mm: +x patient left, +y posterior, +z superior).

struct Box {
    Vec3 lo{kFar, kFar, kFar}, hi{-kFar, -kFar, -kFar};
    void add(Vec3 p, double r) {
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], p[a] - r);
            hi[a] = std::max(hi[a], p[a] + r);
        }
    }
    bool contains(Vec3 p) const {
        return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z;
    }
};

struct Orient {
    Vec3 c, ex{1, 0, 0}, ey{0, 1, 0}, ez{0, 0, 1};
    Vec3 local(Vec3 p) const {
        const Vec3 d = p - c;
        return {dot(d, ex), dot(d, ey), dot(d, ez)};
    }
    Vec3 world(Vec3 l) const { return c + l.x * ex + l.y * ey + l.z * ez; }
};

// Frame with ez along `axis` and ex as close to `hint` as orthogonality allows.
Orient orientAlong(Vec3 c, Vec3 axis, Vec3 hint) {
    Orient o;
    o.c = c;
    o.ez = normalized(axis);
    o.ex = normalized(hint - dot(hint, o.ez) * o.ez);
    o.ey = cross(o.ez, o.ex);
    return o;
}

double ellipsoidSdf(Vec3 l, Vec3 r) {
    const Vec3 a{l.x / r.x, l.y / r.y, l.z / r.z};
    const Vec3 b{a.x / r.x, a.y / r.y, a.z / r.z};
    const double k0 = norm(a), k1 = norm(b);
    return k1 > 1e-12 ? k0 * (k0 - 1) / k1 : -std::min({r.x, r.y, r.z});
}

struct Ellipsoid {
    Orient o;
    Vec3 r{1, 1, 1};
    double sdf(Vec3 q) const { return ellipsoidSdf(o.local(q), r); }
    Box box(double margin) const {
        Box b;
        Vec3 half;
        for (int a = 0; a < 3; ++a) {
            const double x = o.ex[a] * r.x, y = o.ey[a] * r.y, z = o.ez[a] * r.z;
            half[a] = std::sqrt(x * x + y * y + z * z) + margin;
        }
        b.lo = o.c - half;
        b.hi = o.c + half;
        return b;
    }
};

Ellipsoid ellipsoid(Vec3 c, Vec3 r, Vec3 axis = {0, 0, 1}, Vec3 hint = {1, 0, 0}) {
    return {orientAlong(c, axis, hint), r};
}

// What a tube is made of; the meaning of the numbers depends on the tube set.
struct TubeInfo {
    std::uint8_t structure = 0;
    std::uint8_t kind = 0;
    std::uint8_t content = 0;
    float hu = 0;
    float gas = 0;   // gas level (absolute y) or gas fraction of the lumen
    float wall = 0;  // wall thickness
};

struct TubeHit {
    double sdf = kFar;
    std::uint32_t tube = 0;
    Vec3 axis;          // closest point on the centre line
    double radius = 0;  // radius there
};

// Tapered capsules grouped into tubes, with a uniform grid so that a query only visits the
// few segments near the point. Distances are exact up to `margin` outside a tube.
class TubeSet {
public:
    explicit TubeSet(double margin = 2) : margin_(margin) {}

    std::uint32_t addTube(TubeInfo info) {
        infos_.push_back(info);
        return std::uint32_t(infos_.size() - 1);
    }
    void addSegment(std::uint32_t tube, Vec3 a, Vec3 b, double ra, double rb) {
        Segment s;
        s.a = a;
        s.ba = b - a;
        const double len2 = dot(s.ba, s.ba);
        s.invLen2 = len2 > 1e-12 ? 1 / len2 : 0;
        s.ra = ra;
        s.rb = rb;
        s.tube = tube;
        const double r = std::max(ra, rb) + margin_;
        s.box.add(a, r);
        s.box.add(b, r);
        segs_.push_back(s);
    }
    void addPath(std::uint32_t tube, const std::vector<Vec3>& pts, const std::vector<double>& radii) {
        for (std::size_t i = 0; i + 1 < pts.size(); ++i) addSegment(tube, pts[i], pts[i + 1], radii[i], radii[i + 1]);
    }
    const TubeInfo& info(std::uint32_t tube) const { return infos_[tube]; }

    void index(double cellMm) {
        Box all;
        for (const Segment& s : segs_) {
            all.add(s.box.lo, 0);
            all.add(s.box.hi, 0);
        }
        cells_.clear();
        ids_.clear();
        if (segs_.empty()) return;
        lo_ = all.lo;
        inv_ = 1 / cellMm;
        for (int a = 0; a < 3; ++a) n_[a] = std::max(1, int(std::ceil((all.hi[a] - all.lo[a]) * inv_)));
        std::vector<std::vector<std::uint32_t>> lists(std::size_t(n_[0]) * n_[1] * n_[2]);
        for (std::uint32_t id = 0; id < segs_.size(); ++id) {
            std::array<int, 3> c0{}, c1{};
            for (int a = 0; a < 3; ++a) {
                c0[a] = cellOf(segs_[id].box.lo[a], a);
                c1[a] = cellOf(segs_[id].box.hi[a], a);
            }
            for (int k = c0[2]; k <= c1[2]; ++k)
                for (int j = c0[1]; j <= c1[1]; ++j)
                    for (int i = c0[0]; i <= c1[0]; ++i) lists[(std::size_t(k) * n_[1] + j) * n_[0] + i].push_back(id);
        }
        cells_.assign(lists.size() + 1, 0);
        for (std::size_t c = 0; c < lists.size(); ++c) cells_[c + 1] = cells_[c] + std::uint32_t(lists[c].size());
        ids_.reserve(cells_.back());
        for (const auto& l : lists) ids_.insert(ids_.end(), l.begin(), l.end());
    }

    TubeHit nearest(Vec3 q) const {
        TubeHit hit;
        if (cells_.empty()) return hit;
        std::array<int, 3> c{};
        for (int a = 0; a < 3; ++a) {
            const double t = (q[a] - lo_[a]) * inv_;
            if (t < 0 || t >= n_[a]) return hit;
            c[a] = int(t);
        }
        const std::size_t cell = (std::size_t(c[2]) * n_[1] + c[1]) * n_[0] + c[0];
        for (std::uint32_t k = cells_[cell]; k < cells_[cell + 1]; ++k) {
            const Segment& s = segs_[ids_[k]];
            if (!s.box.contains(q)) continue;
            const Vec3 pa = q - s.a;
            const double t = std::clamp(dot(pa, s.ba) * s.invLen2, 0.0, 1.0);
            const Vec3 v = pa - t * s.ba;
            const double r = s.ra + t * (s.rb - s.ra);
            const double d = std::sqrt(dot(v, v)) - r;
            if (d < hit.sdf) hit = {d, s.tube, s.a + t * s.ba, r};
        }
        return hit;
    }

private:
    struct Segment {
        Vec3 a, ba;
        double invLen2 = 0, ra = 0, rb = 0;
        Box box;
        std::uint32_t tube = 0;
    };
    int cellOf(double v, int a) const { return std::clamp(int((v - lo_[a]) * inv_), 0, n_[a] - 1); }

    double margin_;
    std::vector<TubeInfo> infos_;
    std::vector<Segment> segs_;
    Vec3 lo_;
    double inv_ = 1;
    std::array<int, 3> n_{0, 0, 0};
    std::vector<std::uint32_t> cells_, ids_;
};

// ---------------------------------------------------------------------------------------
// Structures: what the label volume and the 3D-IRCADb masks are made of.

enum Structure : std::uint8_t {
    kAir, kSkin, kFat, kMuscle, kPsoas, kDiaphragm, kBone, kDisc, kSpinalCanal, kCostalCartilage,
    kArtery, kVenous, kPortal, kLiver, kSpleen, kLeftKidney, kRightKidney, kLeftLung, kRightLung,
    kHeart, kEsophagus, kStomach, kDuodenum, kBowel, kColon, kPancreas, kGallbladder, kBladder,
    kStructureCount
};

struct StructureName {
    const char* name;
    const char* soi;
};

// The skin layer is written as "softtissue": in 3D-IRCADb, "skin" is the body outline mask.
constexpr std::array<StructureName, kStructureCount> kStructureNames{{
    {"air", "background"},     {"softtissue", "other"},          {"fat", "other"},
    {"muscle", "other"},       {"psoas", "other"},         {"diaphragm", "other"},
    {"bone", "bone"},          {"disc", "other"},          {"spinalcanal", "other"},
    {"costalcartilage", "other"}, {"artery", "artery"},    {"venoussystem", "other"},
    {"portalvein", "other"},   {"liver", "liver"},         {"spleen", "spleen"},
    {"leftkidney", "kidney"},  {"rightkidney", "kidney"},  {"leftlung", "lung"},
    {"rightlung", "lung"},     {"heart", "other"},         {"esophagus", "other"},
    {"stomach", "other"},      {"duodenum", "other"},      {"bowel", "other"},
    {"colon", "other"},        {"pancreas", "other"},      {"gallbladder", "other"},
    {"bladder", "other"},
}};

std::vector<PhantomStructure> structureTable() {
    const SoiVocabulary voc = SoiVocabulary::defaults();
    std::vector<PhantomStructure> table;
    for (const StructureName& s : kStructureNames) {
        const auto label = voc.find(s.soi);
        if (!label) throw Error(std::string("phantom structure maps to unknown SOI '") + s.soi + "'");
        table.push_back({s.name, *label});
    }
    return table;
}

// ---------------------------------------------------------------------------------------
// The patient: global draws (size, phase, scan range, image quality).

enum class Protocol { UpperAbdomen, AbdomenPelvis, ChestAbdomen, LowerAbdomen };

// Each block of ten consecutive indices deals this deck in a seed-dependent order, so any
// population of 20 holds scans without kidneys and scans without lungs.
constexpr std::array<Protocol, 10> kProtocolDeck{
    Protocol::UpperAbdomen,  Protocol::UpperAbdomen,  Protocol::UpperAbdomen,  Protocol::UpperAbdomen,
    Protocol::UpperAbdomen,  Protocol::UpperAbdomen,  Protocol::AbdomenPelvis, Protocol::AbdomenPelvis,
    Protocol::ChestAbdomen,  Protocol::LowerAbdomen};

// Patient `index`'s card: block index / 10 shuffles the deck with its own seed (from `tag`).
template <class T>
T dealt(const std::array<T, 10>& deck, std::uint64_t populationSeed, const char* tag, int index) {
    Rng rng(hashPair(hashTag(populationSeed, tag), std::uint64_t(index / 10)));
    std::array<int, 10> order{0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
    for (int i = 9; i > 0; --i) std::swap(order[i], order[rng.below(i + 1)]);
    return deck[order[index % 10]];
}

Protocol protocolFor(std::uint64_t populationSeed, int index) { return dealt(kProtocolDeck, populationSeed, "protocol-deck", index); }

const char* protocolName(Protocol p) {
    switch (p) {
        case Protocol::UpperAbdomen: return "upper abdomen";
        case Protocol::AbdomenPelvis: return "abdomen-pelvis";
        case Protocol::ChestAbdomen: return "lower chest-upper abdomen";
        default: return "lower abdomen-pelvis";
    }
}

// Contrast phases in the proportions of an abdominal CT workload: portal venous is the
// routine scan, non-contrast scans (stones, haemorrhage, follow-up, renal failure) are
// common, arterial and delayed phases belong to multiphase protocols. Each block of ten
// consecutive indices deals this deck, so any population of 20 holds every phase.
constexpr std::array<ContrastPhase, 10> kPhaseDeck{
    ContrastPhase::NonContrast,  ContrastPhase::NonContrast,  ContrastPhase::NonContrast,  ContrastPhase::Arterial,
    ContrastPhase::Arterial,     ContrastPhase::PortalVenous, ContrastPhase::PortalVenous, ContrastPhase::PortalVenous,
    ContrastPhase::PortalVenous, ContrastPhase::Delayed};

ContrastPhase phaseFor(std::uint64_t populationSeed, int index) { return dealt(kPhaseDeck, populationSeed, "phase-deck", index); }

// The scanner: reconstruction kernel and slice thickness. A sharp kernel keeps edges and
// doubles the noise; a thick slice averages tissues along z (the partial-volume effect).
enum class Kernel { Smooth, Standard, Sharp };

const char* kernelName(Kernel k) {
    switch (k) {
        case Kernel::Smooth: return "smooth";
        case Kernel::Sharp: return "sharp";
        default: return "standard";
    }
}

struct Patient {
    std::uint64_t seed = 0;
    Protocol protocol = Protocol::UpperAbdomen;
    double ws = 1, hs = 1;          // body frame width and height scales
    double fat = 20, belly = 0, muscularity = 1;
    ContrastPhase phase = ContrastPhase::PortalVenous;
    bool oralContrast = false;
    double contrast = 1;            // injection strength
    Kernel kernel = Kernel::Standard;
    double sliceThickness = 2.5;    // mm, reconstructed (may exceed the slice spacing)
    double noiseSigma = 12, blurXY = 0.6, blurZ = 0.5;  // HU; voxels
    double zLo = 0, zHi = 250;      // anatomical scan range, mm
    double spacingZ = 2.5;          // in-plane spacing follows the body size in chooseGeometry
    Vec3 angles;                    // small rotations (rad) about x, y, z
};

Patient drawPatient(std::uint64_t populationSeed, int index, std::uint64_t seed) {
    Patient p;
    p.seed = seed;
    p.protocol = protocolFor(populationSeed, index);
    Rng rng(hashTag(seed, "patient"));
    p.ws = 1 + rng.jitter(0.06, 0.13);
    p.hs = 1 + 0.5 * (p.ws - 1) + rng.jitter(0.04, 0.08);
    const double f = rng.uniform();
    p.fat = 6 + 38 * f * f;
    p.belly = p.fat * rng.range(0.0, 0.6);
    p.muscularity = rng.range(0.75, 1.25);
    p.phase = phaseFor(populationSeed, index);
    // Oral contrast goes with contrast-enhanced protocols, not with a native scan.
    p.oralContrast = p.phase != ContrastPhase::NonContrast && rng.chance(0.4);
    p.contrast = rng.range(0.85, 1.2);
    const double kernelDraw = rng.uniform();
    p.kernel = kernelDraw < 0.25 ? Kernel::Smooth : (kernelDraw < 0.8 ? Kernel::Standard : Kernel::Sharp);
    const double kernelNoise = p.kernel == Kernel::Smooth ? 0.75 : (p.kernel == Kernel::Sharp ? 1.6 : 1.0);
    p.noiseSigma = std::clamp((8 + 0.25 * p.fat + rng.range(0.0, 8.0)) * kernelNoise, 8.0, 25.0);
    p.blurXY = p.kernel == Kernel::Smooth ? rng.range(0.7, 0.95) : (p.kernel == Kernel::Sharp ? rng.range(0.3, 0.45) : rng.range(0.45, 0.8));
    p.angles = {rng.jitter(0.015, 0.035), rng.jitter(0.015, 0.035), rng.jitter(0.04, 0.09)};

    double lo = 0, hi = 0;
    switch (p.protocol) {
        case Protocol::UpperAbdomen: lo = rng.range(35, 95); hi = rng.range(250, 300); break;
        case Protocol::AbdomenPelvis: lo = rng.range(-175, -120); hi = rng.range(215, 260); break;
        case Protocol::ChestAbdomen: lo = rng.range(195, 210); hi = rng.range(330, 390); break;
        case Protocol::LowerAbdomen: lo = rng.range(-180, -150); hi = rng.range(95, 130); break;
    }
    p.zLo = lo * p.hs;
    p.zHi = hi * p.hs;
    const double coverage = p.zHi - p.zLo;
    const double sMin = std::max(1.5, coverage / 200), sMax = std::min(4.0, coverage / 80);
    p.spacingZ = rng.range(sMin, std::max(sMin, sMax));
    // Thickness 0.6-5 mm: thin slices are reconstructed overlapping (thickness < spacing
    // samples the slab), thick ones average over up to twice the spacing.
    p.sliceThickness = std::clamp(p.spacingZ * rng.range(0.4, 1.6), 0.6, 5.0);
    // A slab profile of full width `thickness` has the standard deviation of a box of that
    // width, thickness / sqrt(12), in voxels of the slice spacing; the 5-tap blur caps it.
    p.blurZ = std::clamp(p.sliceThickness / std::sqrt(12.0) / p.spacingZ, 0.25, 0.9);
    return p;
}

// Mean CT values of the tissues for this patient and phase.
struct TissueHu {
    double air = -1000, fat, muscle, skin, cortex, cancellous, disc, csf, cartilage;
    double aorta, portal, hepaticVein, ivcLow, ivcHigh, renalVein, lungVessel;
    double liver, spleen, spleenMottle, kidneyCortex, kidneyMedulla, urine, pancreas;
    double bowelWall, fluid, oral, bile, myocardium, heartLeft, heartRight, lung, lungGradient;
};

// Contrast-enhanced HU per phase, each scaled by the patient's injection strength c (the
// liver and spleen as base + gain * c); the values cited in drawTissueHu.
struct Enhancement {
    double aorta, portal, hepaticVein, ivcLow, ivcHigh, renalVein, lungVessel;
    std::array<double, 2> liver, spleen;
    double spleenMottle, kidneyCortex, kidneyMedulla, pancreas, bowelWall, heartLeft, heartRight;
};

const Enhancement& enhancementOf(ContrastPhase phase) {
    static const Enhancement kArterial{285, 125, 95, 95, 125, 165, 210, {50, 18}, {0, 85}, 32, 185, 75, 105, 85, 285, 165};
    static const Enhancement kPortalVenous{175, 175, 160, 130, 150, 165, 160, {55, 50}, {60, 50}, 6, 175, 148, 95, 95, 165, 165};
    static const Enhancement kDelayed{115, 115, 115, 115, 115, 115, 115, {50, 35}, {45, 40}, 4, 130, 135, 75, 75, 115, 115};
    return phase == ContrastPhase::Arterial ? kArterial : (phase == ContrastPhase::Delayed ? kDelayed : kPortalVenous);
}

TissueHu drawTissueHu(const Patient& p) {
    Rng rng(hashTag(p.seed, "tissue-hu"));
    TissueHu h;
    h.fat = rng.range(-118, -86);
    h.muscle = rng.range(42, 62);
    h.skin = rng.range(10, 40);
    const double density = rng.range(0.75, 1.15);
    h.cortex = 800 * density;
    // Trabecular bone spans 50-300 HU across adults and falls with age and osteoporosis
    // (Pickhardt et al., Ann Intern Med 2013: L1 under 110 HU osteoporotic, over 160 normal).
    h.cancellous = rng.range(90, 260);
    h.disc = rng.range(70, 95);
    h.csf = rng.range(10, 30);
    h.cartilage = rng.range(90, 170);
    h.urine = rng.range(0, 15);
    h.fluid = rng.range(0, 30);
    h.oral = rng.range(150, 330);
    h.bile = rng.range(0, 20);
    h.lung = rng.range(-900, -820);
    h.lungGradient = rng.range(40, 120);
    h.myocardium = rng.range(80, 110);
    const double c = p.contrast;
    const double steatosis = rng.range(-12, 6);
    // Organ and blood HU per phase, from published CT values:
    // - non-contrast: blood 35-50 HU, rising with the haematocrit (New & Aronow, Radiology
    //   1976); liver 50-65 HU and spleen about 8-10 HU below it (Boll & Merkle, RadioGraphics
    //   2009; Kodama et al., AJR 2007); renal parenchyma 30-45 HU; pancreas 40-50 HU.
    // - arterial (late arterial, about 35 s): aorta 250-350 HU, renal cortex 150-200 HU over a
    //   darker medulla (corticomedullary phase), liver 60-80 HU, spleen heterogeneous.
    // - portal venous (about 70 s): aorta and portal vein 150-200 HU, liver enhancing by at
    //   least 50 HU (Heiken et al., Radiology 1995), spleen 110-130 HU, kidney homogeneous.
    // - delayed (3-5 min): blood 100-130 HU, liver and spleen 80-100 HU, renal parenchyma
    //   fading, urine in the collecting system enhancing (excretory).
    switch (p.phase) {
        case ContrastPhase::NonContrast: {
            const double blood = rng.range(33, 50);
            h.aorta = blood;
            h.portal = blood;
            h.hepaticVein = blood;
            h.ivcLow = blood;
            h.ivcHigh = blood;
            h.renalVein = blood;
            h.lungVessel = blood;
            h.liver = rng.range(50, 64) + steatosis;
            h.spleen = h.liver - rng.range(4, 14);
            h.spleenMottle = 4;
            h.kidneyCortex = rng.range(30, 42);
            h.kidneyMedulla = h.kidneyCortex - rng.range(2, 8);
            h.pancreas = rng.range(38, 50);
            h.bowelWall = rng.range(35, 48);
            h.myocardium = rng.range(40, 55);
            h.heartLeft = blood;
            h.heartRight = blood;
            break;
        }
        case ContrastPhase::Arterial:
        case ContrastPhase::PortalVenous:
        case ContrastPhase::Delayed: {
            const Enhancement& e = enhancementOf(p.phase);
            h.aorta = e.aorta * c;
            h.portal = e.portal * c;
            h.hepaticVein = e.hepaticVein * c;
            h.ivcLow = e.ivcLow * c;
            h.ivcHigh = e.ivcHigh * c;
            h.renalVein = e.renalVein * c;
            h.lungVessel = e.lungVessel * c;
            h.liver = e.liver[0] + e.liver[1] * c + steatosis;
            h.spleen = e.spleen[0] + e.spleen[1] * c;
            h.spleenMottle = e.spleenMottle;
            h.kidneyCortex = e.kidneyCortex * c;
            h.kidneyMedulla = e.kidneyMedulla * c;
            if (p.phase == ContrastPhase::Delayed) h.urine = rng.range(120, 320);
            h.pancreas = e.pancreas * c;
            h.bowelWall = e.bowelWall * c;
            h.heartLeft = e.heartLeft * c;
            h.heartRight = e.heartRight * c;
            break;
        }
    }
    return h;
}

// ---------------------------------------------------------------------------------------
// Body wall: the fat/muscle interface ("frame") is an ellipse-like contour flattened at the
// back, changing along z; subcutaneous fat lies outside it, the muscle wall inside.

struct Torso {
    ZTable halfWidth, halfDepthFront, back, fatProfile;
    double fat = 20, muscularity = 1, skin = 2, groove = 6, ws = 1, hs = 1;
};

struct Layers {
    double depth = 0;    // mm inside the skin surface, measured radially
    double fatEnd = 0;   // depth where subcutaneous fat ends
    double wallEnd = 0;  // depth where the muscle wall ends and the body cavity starts
};

Torso buildTorso(const Patient& p) {
    Rng rng(hashTag(p.seed, "torso"));
    Torso t;
    const double ws = p.ws, hs = p.hs;
    auto curve = [&](std::initializer_list<std::array<double, 2>> pts, double scale, double sd) {
        std::vector<std::array<double, 2>> c;
        for (const auto& q : pts) {
            const double j = rng.jitter(sd, 2 * sd);
            c.push_back({q[0] * hs, q[1] * scale + j});
        }
        return ZTable(c);
    };
    t.halfWidth = curve({{-220, 160}, {-120, 162}, {-40, 155}, {10, 148}, {70, 140}, {130, 140},
                         {190, 146}, {250, 150}, {330, 148}, {460, 145}}, ws, 3);
    std::vector<std::array<double, 2>> front;
    for (const auto& q : std::initializer_list<std::array<double, 2>>{
             {-220, 95}, {-120, 95}, {-40, 96}, {10, 98}, {70, 100}, {130, 98}, {190, 98}, {250, 102},
             {330, 106}, {460, 108}}) {
        const double belly = p.belly * bump((q[0] - 50) / 170);
        front.push_back({q[0] * hs, q[1] * ws + belly});
    }
    t.halfDepthFront = ZTable(front);
    t.back = curve({{-220, 100}, {-120, 102}, {-40, 104}, {10, 104}, {70, 104}, {130, 104}, {190, 106},
                    {250, 108}, {330, 110}, {460, 112}}, ws, 2);
    t.fatProfile = ZTable({{-200 * hs, 1.1}, {-20 * hs, 1.1}, {120 * hs, 1.0}, {230 * hs, 0.75}, {460 * hs, 0.7}});
    t.fat = p.fat;
    t.muscularity = p.muscularity;
    t.skin = rng.range(1.5, 2.5);
    t.groove = rng.range(3, 9);
    t.ws = ws;
    t.hs = hs;
    return t;
}

double frameRadius(const Torso& t, const NoiseBank& nb, double ux, double uy, double z) {
    const double a = t.halfWidth(z), back = t.back(z);
    const double b = uy < 0 ? t.halfDepthFront(z) : back * 1.15;
    double r = 1 / std::sqrt((ux / a) * (ux / a) + (uy / b) * (uy / b));
    if (uy > 0.02) r = smin(r, back / uy, 30);
    if (uy > 0) r -= t.groove * uy * uy * uy * uy * bump(ux / 0.12);
    return r * (1 + 0.035 * nb.coarse(Vec3{ux * 120, uy * 120, z} + channel(1)));
}

double fatThickness(const Torso& t, const NoiseBank& nb, double ux, double uy, double z) {
    const double ant = std::max(0.0, -uy), post = std::max(0.0, uy);
    const double shape = 0.85 + 0.6 * ant * ant + 0.35 * ux * ux - 0.45 * post;
    const double wobble = 0.35 * nb.coarse(Vec3{ux * 160, uy * 160, z} + channel(2));
    return std::max(1.0, t.fat * t.fatProfile(z) * (shape + wobble));
}

// Ribs, intercostals and the chest wall muscles thicken the wall above the costal margin,
// which is lower at the back and sides than at the front.
double ribZone(const Torso& t, double uy, double z) {
    const double margin = lerp(115, 205, smoothstep(-0.2, -0.9, uy)) * t.hs;
    return smoothstep(margin - 10, margin + 25, z);
}

double muscleThickness(const Torso& t, double ux, double uy, double z) {
    const double ant = std::max(0.0, -uy);
    const double rectus = smoothstep(0.72, 0.9, ant) * (std::abs(ux) < 0.045 ? 0.15 : 1.0);
    const double obliques = smoothstep(0.3, 0.8, std::abs(ux)) * (1 - smoothstep(0.2, 0.6, uy));
    const double gluteal = smoothstep(25 * t.hs, -50 * t.hs, z) * smoothstep(-0.25, 0.35, uy);
    return t.ws * (t.muscularity * (11 + 6 * rectus + 9 * obliques + 30 * gluteal) + 11 * ribZone(t, uy, z));
}

Layers torsoLayers(const Torso& t, const NoiseBank& nb, Vec3 q) {
    const double rho = std::sqrt(q.x * q.x + q.y * q.y);
    const double ux = rho > 1e-9 ? q.x / rho : 0, uy = rho > 1e-9 ? q.y / rho : -1;
    const double fat = fatThickness(t, nb, ux, uy, q.z);
    Layers l;
    l.depth = frameRadius(t, nb, ux, uy, q.z) + fat + t.skin - rho;
    l.fatEnd = t.skin + fat;
    l.wallEnd = l.fatEnd + muscleThickness(t, ux, uy, q.z);
    return l;
}

// Point on the frame contour at polar angle theta from the posterior midline, on side s.
Vec3 framePoint(const Torso& t, const NoiseBank& nb, double s, double theta, double z, double inset) {
    const SinCos sc = detSinCos(theta);
    const double ux = s * sc.s, uy = sc.c;
    const double r = frameRadius(t, nb, ux, uy, z) - inset;
    return {r * ux, r * uy, z};
}

// ---------------------------------------------------------------------------------------
// Vertebral column.

struct Vertebra {
    double zLow = 0, zHigh = 0, nextLow = 0;  // body extent; the disc above ends at nextLow
    double archLow = 0, archHigh = 0;         // the neural arch hangs below the body
    bool thoracic = false;
    int number = 0;
};

struct Spine {
    std::vector<Vertebra> levels;  // L5 upwards
    ZTable x, y, rx, ry, canalRx, canalRy;
    double sacrumTop = 0, sacrumLength = 120;
    double cortex = 2.2;
    double front(double z) const { return y(z) - ry(z); }
    double canalY(double z) const { return y(z) + ry(z) + canalRy(z) - 1; }
};

Spine buildSpine(const Patient& p) {
    Rng rng(hashTag(p.seed, "spine"));
    Spine s;
    const double hs = p.hs, ws = p.ws;
    double cursor = (-33.5 + rng.jitter(4, 8)) * hs;
    s.sacrumTop = cursor - 10 * hs;
    // (thoracic, number, body height, disc above) from L5 up to T1.
    struct Spec { bool thoracic; int number; double height, disc; };
    std::vector<Spec> specs;
    for (int n = 5; n >= 1; --n) specs.push_back({false, n, n == 1 ? 26.0 : 27.0, n == 1 ? 8.5 : 10.0});
    for (int n = 12; n >= 1; --n) {
        const double h = n >= 11 ? 24.5 - (12 - n) * 1.5 : 22 - (10 - n) * 0.5;
        specs.push_back({true, n, h, n >= 11 ? 7.0 : 5.5});
    }
    for (const Spec& spec : specs) {
        Vertebra v;
        v.thoracic = spec.thoracic;
        v.number = spec.number;
        const double hj = rng.jitter(0.03, 0.06);
        const double dj = rng.jitter(0.1, 0.2);
        const double h = spec.height * hs * (1 + hj);
        const double d = spec.disc * hs * (1 + dj);
        const double discBelow = s.levels.empty() ? 10 * hs : s.levels.back().nextLow - s.levels.back().zHigh;
        v.zLow = cursor;
        v.zHigh = cursor + h;
        v.nextLow = v.zHigh + d;
        v.archLow = v.zLow - 0.5 * discBelow;
        v.archHigh = v.zHigh - 0.3 * h;
        s.levels.push_back(v);
        cursor = v.nextLow;
    }
    const double lordosis = rng.range(4, 14), kyphosis = rng.range(5, 16), scoliosis = rng.jitter(3, 6);
    std::vector<std::array<double, 2>> xs, ys;
    for (double z = -400; z <= 600; z += 20) {
        const double zs = z / hs;
        double y = 27 * ws - lordosis * std::max(0.0, 1 - ((zs - 40) / 140) * ((zs - 40) / 140));
        if (zs > 180) y += kyphosis * ((zs - 180) / 100) * ((zs - 180) / 100);
        if (z < s.sacrumTop) {
            const double dz = s.sacrumTop - z;
            y = 27 * ws - lordosis * 0.6 + 0.3 * dz + 0.0012 * dz * dz;
        }
        const double t = std::clamp((zs - 120) / 300, -1.0, 1.0);
        xs.push_back({z, scoliosis * 2.6 * t * (1 - t * t)});
        ys.push_back({z, y});
    }
    s.x = ZTable(xs);
    s.y = ZTable(ys);
    s.rx = ZTable({{-40 * hs, 26 * ws}, {90 * hs, 24 * ws}, {160 * hs, 21 * ws}, {250 * hs, 17.5 * ws},
                   {330 * hs, 15.5 * ws}, {450 * hs, 14 * ws}});
    s.ry = ZTable({{-40 * hs, 18 * ws}, {90 * hs, 17.5 * ws}, {160 * hs, 15.5 * ws}, {250 * hs, 14.5 * ws},
                   {330 * hs, 13.5 * ws}, {450 * hs, 12.5 * ws}});
    s.canalRx = ZTable({{-60 * hs, 13}, {90 * hs, 11.5}, {160 * hs, 9.5}, {450 * hs, 8}});
    s.canalRy = ZTable({{-60 * hs, 6}, {90 * hs, 8.5}, {160 * hs, 8}, {450 * hs, 7.5}});
    s.sacrumLength = rng.range(105, 130) * hs;
    s.cortex = rng.range(1.8, 2.8);
    return s;
}

// ---------------------------------------------------------------------------------------
// Diaphragm: two domes (right higher) and a lower central tendon; the thorax is above it.

struct Dome {
    double x, y, z, ax, ayFront, ayBack, drop;
    double height(double qx, double qy) const {
        const double dx = (qx - x) / ax, dy = (qy - y) / (qy < y ? ayFront : ayBack);
        const double r2 = dx * dx + dy * dy;
        return z - drop * (r2 + 0.8 * r2 * r2);
    }
};

struct Diaphragm {
    Dome right, left, central;
    double floor = 150, thickness = 4.5;
    double height(double x, double y) const {
        const double d = smax(smax(right.height(x, y), left.height(x, y), 25), central.height(x, y), 20);
        return smax(d, floor, 18);
    }
};

Diaphragm buildDiaphragm(const Patient& p) {
    Rng rng(hashTag(p.seed, "diaphragm"));
    const double ws = p.ws, hs = p.hs;
    const double zr = 245 * hs + rng.jitter(10, 20);
    const double leftDrop = rng.range(5, 25);
    Diaphragm d;
    d.right = {-65 * ws, 0, zr, 82 * ws, 150 * ws, 62 * ws, 75};
    d.left = {75 * ws, 18 * ws, zr - leftDrop, 80 * ws, 150 * ws, 72 * ws, 75};
    d.central = {5, -30 * ws, zr - 22, 60 * ws, 140 * ws, 80 * ws, 40};
    d.floor = (150 + rng.jitter(6, 12)) * hs;
    d.thickness = rng.range(3.5, 5.5);
    return d;
}

// ---------------------------------------------------------------------------------------
// Pelvis: iliac wings as curved plates, sacrum, acetabula and femoral heads.

struct IliacWing {
    double side = 1;
    ZTable cx, cy, ra, rb, psi0, psi1;
    double crestTop = 0, thin = 2.5, hs = 1;
};

struct Ball {
    Vec3 c;
    double r = 1;
};

struct Pelvis {
    std::array<IliacWing, 2> wings;
    std::array<Ball, 2> femoralHeads;
    double iliacusDepth = 16;
};

Pelvis buildPelvis(const Patient& p) {
    Rng rng(hashTag(p.seed, "pelvis"));
    const double ws = p.ws, hs = p.hs;
    Pelvis pel;
    const double top = (12 + rng.jitter(6, 12)) * hs;
    for (int i = 0; i < 2; ++i) {
        IliacWing& w = pel.wings[i];
        w.side = i == 0 ? -1 : 1;
        const double flare = 1 + rng.jitter(0.05, 0.1);
        w.crestTop = top + rng.jitter(2, 4);
        w.cx = ZTable({{-150 * hs, 72 * ws}, {-100 * hs, 66 * ws}, {top, 60 * ws}});
        w.cy = ZTable({{-150 * hs, 0}, {-100 * hs, -2}, {top, -5 * ws}});
        w.ra = ZTable({{-150 * hs, 24 * ws}, {-100 * hs, 36 * ws}, {-40 * hs, 50 * ws * flare}, {top, 53 * ws * flare}});
        w.rb = ZTable({{-150 * hs, 24 * ws}, {-100 * hs, 36 * ws}, {-40 * hs, 47 * ws}, {top, 48 * ws}});
        w.psi0 = ZTable({{-150 * hs, 1.0}, {-110 * hs, 0.5}, {-90 * hs, -0.2}, {top, -0.26}});
        w.psi1 = ZTable({{-150 * hs, 2.0}, {-60 * hs, 1.9}, {-30 * hs, 2.05}, {top, 2.05}});
        w.thin = rng.range(2.0, 3.2);
        w.hs = hs;
    }
    for (int i = 0; i < 2; ++i) {
        const double s = i == 0 ? -1 : 1;
        pel.femoralHeads[i] = {{s * 88 * ws, -5 * ws, -168 * hs}, 23 * ws};
    }
    pel.iliacusDepth = rng.range(12, 20) * p.muscularity;
    return pel;
}

// ---------------------------------------------------------------------------------------
// Solid organs.

struct Kidney {
    Orient o;        // ex towards the hilum, ez towards the upper pole
    Vec3 r;          // semi-axes: transverse, antero-posterior, long
    double cortex = 6;
    Box box;
    std::uint8_t structure = kLeftKidney;
    Vec3 hilum() const { return o.world({r.x * 0.85, 0, -0.05 * r.z}); }
};

struct Spleen {
    Ellipsoid body, notch;
    Box box;
};

struct Lesion {
    Vec3 c;
    double r = 10, hu = 40, rimHu = 0;
};

struct Liver {
    std::vector<Ellipsoid> lobes;
    Box box;
    double coarseAmp = 12;
    std::vector<Lesion> lesions;
};

struct Heart {
    Ellipsoid body;
    Vec3 septumNormal;
    Box box;
};

struct Organ {
    Ellipsoid shape;
    Box box;
    bool present = true;
};

// Kinds of tubes, per tube set.
enum BoneKind : std::uint8_t { kBoneTube, kCartilageTube };
enum VesselKind : std::uint8_t { kVesselPlain, kVesselInLiver };
enum ViscusKind : std::uint8_t { kViscusStomach, kViscusLoop };
enum Content : std::uint8_t { kContentFluid, kContentStool };
enum MuscleKind : std::uint8_t { kMuscleBack, kMuscleTrunk };

// ---------------------------------------------------------------------------------------
// The whole patient.

struct Anatomy {
    Patient patient;
    NoiseBank noise;
    TissueHu hu;
    Torso torso;
    Spine spine;
    Diaphragm diaphragm;
    Pelvis pelvis;
    TubeSet bones{2}, muscles{2}, vessels{6}, viscera{2}, solids{4}, lungVessels{2};
    TubeSet mesentery{1};                   // small vessels drawn only where there is fat
    std::vector<Vec3> smaPath, smvPath;     // roots of the mesenteric vessels
    Vec3 hepaticArteryEnd;                  // where the hepatic artery enters the liver
    std::array<Kidney, 2> kidneys;  // right, left
    Spleen spleen;
    Liver liver;
    Heart heart;
    Organ gallbladder, bladder;

    explicit Anatomy(const Patient& p) : patient(p), noise(p.seed) {}
};

struct Voxel {
    std::uint8_t structure;
    double hu;
};

// Everything the organ tests share about one point.
struct Probe {
    Vec3 q;
    Layers layers;
    double dome = 0;  // diaphragm height above (x, y)
    TubeHit vessel, muscle;
};

double texture(const Anatomy& a, Vec3 q, int c) { return a.noise.fine(q + channel(c)); }
double shade(const Anatomy& a, Vec3 q, double mean, double amp, int c) { return mean + amp * texture(a, q, c); }
Voxel fatVoxel(const Anatomy& a, Vec3 q) {
    return {kFat, a.hu.fat + 14 * texture(a, q, 3)};
}
Voxel muscleVoxel(const Anatomy& a, Vec3 q, std::uint8_t s = kMuscle) { return {s, shade(a, q, a.hu.muscle, 9, 4)}; }

// Cortical shell and cancellous core of a bone, from the depth below its surface.
Voxel boneByDepth(const Anatomy& a, Vec3 q, double depth, double cortex) {
    if (depth < cortex) return {kBone, a.hu.cortex * (0.85 + 0.15 * texture(a, q, 5))};
    return {kBone, a.hu.cancellous + 45 * texture(a, q, 6) + 20 * a.noise.detail(q + channel(6))};
}

// --- skeleton ---------------------------------------------------------------------------

std::optional<Voxel> vertebraAt(const Anatomy& a, Vec3 q) {
    const Spine& s = a.spine;
    if (q.z < s.levels.front().archLow || q.z > s.levels.back().nextLow) return std::nullopt;
    const double bx = q.x - s.x(q.z), by = q.y - s.y(q.z);
    const double rx = s.rx(q.z), ry = s.ry(q.z);
    if (std::abs(bx) > rx + 16 || by < -ry - 4 || by > ry + 2 * s.canalRy(q.z) + 12) return std::nullopt;
    auto it = std::upper_bound(s.levels.begin(), s.levels.end(), q.z,
                               [](double z, const Vertebra& v) { return z < v.zLow; });
    const Vertebra* body = it == s.levels.begin() ? nullptr : &*(it - 1);
    if (body && q.z < body->nextLow) {
        const double h = body->zHigh - body->zLow;
        const bool inBody = q.z <= body->zHigh;
        const double mid = inBody ? (q.z - body->zLow) / h : 0;
        const double waist = inBody ? 1 - 0.06 * bump(2 * mid - 1) : 1.03;
        const double ex = bx / (rx * waist), ey = by / (ry * waist);
        const double e = std::sqrt(ex * ex + ey * ey);
        if (e < 1) {
            if (!inBody) return Voxel{kDisc, shade(a, q, a.hu.disc, 6, 7)};
            const double rim = (1 - e) * std::min(rx, ry);
            const double plate = std::min(q.z - body->zLow, body->zHigh - q.z);
            return boneByDepth(a, q, std::min(rim, plate), s.cortex);
        }
    }
    const double cy = q.y - s.canalY(q.z);
    const double crx = s.canalRx(q.z), cry = s.canalRy(q.z);
    const double ce = std::sqrt((bx / crx) * (bx / crx) + (cy / cry) * (cy / cry));
    if (ce < 1) return Voxel{kSpinalCanal, shade(a, q, a.hu.csf, 5, 8)};
    for (const Vertebra& v : s.levels) {
        if (q.z < v.archLow || q.z > v.archHigh) continue;
        const double ox = bx / (crx + 6), oy = cy / (cry + 6);
        const double oe = std::sqrt(ox * ox + oy * oy);
        if (oe < 1) return boneByDepth(a, q, (1 - oe) * 6, 1.6);
    }
    return std::nullopt;
}

std::optional<Voxel> sacrumAt(const Anatomy& a, Vec3 q) {
    const Spine& s = a.spine;
    const double dz = s.sacrumTop - q.z;
    if (dz < 0 || dz > s.sacrumLength) return std::nullopt;
    const double t = dz / s.sacrumLength;
    const double hw = lerp(52, 14, t) * a.patient.ws, hd = lerp(19, 7, t) * a.patient.ws;
    const double bx = q.x - s.x(q.z), by = q.y - s.y(q.z);
    // Alae: the upper sacrum is a wide, thin bean; wings taper backwards.
    const double thick = hd * (1 - 0.45 * smoothstep(0.3, 1.0, std::abs(bx) / hw));
    const double e = std::sqrt((bx / hw) * (bx / hw) + (by / thick) * (by / thick));
    if (e >= 1) return std::nullopt;
    const double canal = std::sqrt((bx / 11) * (bx / 11) + ((by - 0.35 * hd) / 5) * ((by - 0.35 * hd) / 5));
    if (canal < 1 && t < 0.8) return Voxel{kSpinalCanal, shade(a, q, a.hu.csf, 5, 8)};
    const double plate = dz < 2.5 ? dz : 99;
    return boneByDepth(a, q, std::min((1 - e) * thick, plate), 1.8);
}

struct WingPoint {
    double dist;   // signed distance to the mid-surface (negative: fossa side)
    double half;   // half thickness there
    double crest;  // z of the crest at this angle
    bool inArc;
};

WingPoint wingPoint(const IliacWing& w, Vec3 q) {
    const double lx = w.side * q.x - w.cx(q.z), ly = q.y - w.cy(q.z);
    const double ra = w.ra(q.z), rb = w.rb(q.z);
    const double rho = std::sqrt(lx * lx + ly * ly);
    const double e = std::sqrt((lx / ra) * (lx / ra) + (ly / rb) * (ly / rb));
    const double psi = detAtan2(lx, ly);
    const double p0 = w.psi0(q.z), p1 = w.psi1(q.z);
    WingPoint wp;
    wp.dist = e > 1e-9 ? rho * (1 - 1 / e) : -rho;
    wp.inArc = psi >= p0 && psi <= p1;
    const double along = (psi - 0.9) / 1.15;
    wp.crest = w.crestTop - 22 * along * along;
    const double nearSi = smoothstep(0.35, -0.15, psi - p0);
    const double nearCrest = smoothstep(-14, -2, q.z - wp.crest);
    const double low = smoothstep(-60, -130, q.z / w.hs);
    wp.half = w.thin + 5 * nearCrest + 9 * nearSi + 9 * low;
    return wp;
}

std::optional<Voxel> iliumAt(const Anatomy& a, Vec3 q) {
    for (const IliacWing& w : a.pelvis.wings) {
        if (w.side * q.x < 0 || q.z > w.crestTop + 6) continue;
        const WingPoint wp = wingPoint(w, q);
        if (!wp.inArc || q.z > wp.crest) continue;
        const double depth = wp.half - std::abs(wp.dist);
        if (depth > 0) return boneByDepth(a, q, std::min(depth, wp.crest - q.z), 1.6);
    }
    return std::nullopt;
}

std::optional<Voxel> hipAt(const Anatomy& a, Vec3 q) {
    for (const Ball& head : a.pelvis.femoralHeads) {
        const double d = norm(q - head.c) - head.r;
        if (d < 0) return boneByDepth(a, q, -d, 1.5);
        // Acetabular roof: a cup over the upper half of the head, past the joint space.
        if (d > 1.5 && d < 10 && q.z > head.c.z - 6) return boneByDepth(a, q, std::min(d - 1.5, 10 - d), 1.5);
    }
    return std::nullopt;
}

std::optional<Voxel> skeletonAt(const Anatomy& a, Vec3 q) {
    if (auto v = vertebraAt(a, q)) return v;
    if (q.z < a.spine.sacrumTop + 1) {
        if (auto v = sacrumAt(a, q)) return v;
        if (auto v = iliumAt(a, q)) return v;
        if (auto v = hipAt(a, q)) return v;
    } else if (q.z < a.pelvis.wings[0].crestTop + 8 || q.z < a.pelvis.wings[1].crestTop + 8) {
        if (auto v = iliumAt(a, q)) return v;
    }
    const TubeHit hit = a.bones.nearest(q);
    if (hit.sdf >= 0) return std::nullopt;
    if (a.bones.info(hit.tube).kind == kCartilageTube) {
        const double calc = texture(a, q, 9);
        return Voxel{kCostalCartilage, a.hu.cartilage + (calc > 0.45 ? 250 * (calc - 0.45) : 0) + 10 * calc};
    }
    return boneByDepth(a, q, -hit.sdf, 1.7);
}

// --- organs -----------------------------------------------------------------------------

double kidneySdf(const Kidney& k, Vec3 q) {
    if (!k.box.contains(q)) return kFar;
    const Vec3 l = k.o.local(q);
    const double outer = ellipsoidSdf(l, k.r);
    const Vec3 h{l.x - k.r.x * 1.25, l.y, l.z + 0.05 * k.r.z};
    return smax(outer, -(norm(h) - k.r.x * 0.55), 5);
}

Voxel kidneyVoxel(const Anatomy& a, const Kidney& k, Vec3 q, double sdf) {
    const TissueHu& hu = a.hu;
    const Vec3 l = k.o.local(q);
    const Vec3 sinusC{k.r.x * 0.55, 0, -0.05 * k.r.z};
    const double sinus = ellipsoidSdf(l - sinusC, Vec3{k.r.x * 0.45, k.r.y * 0.36, k.r.z * 0.48});
    if (sinus < 0) {
        // Renal pelvis: a funnel from the centre widening towards the hilum.
        const double t = clamp01((l.x - sinusC.x + k.r.x * 0.4) / (k.r.x * 0.9));
        const double radial = std::sqrt(l.y * l.y + (l.z - sinusC.z) * (l.z - sinusC.z));
        if (radial < lerp(3, 8, t) + 2 * texture(a, q, 10)) return {k.structure, shade(a, q, hu.urine, 4, 10)};
        return {kFat, shade(a, q, hu.fat + 20, 12, 10)};
    }
    if (-sdf < k.cortex) return {k.structure, shade(a, q, hu.kidneyCortex, 10, 11)};
    // Pyramids separated by columns of cortex, arranged around the sinus.
    const double phi = detAtan2(l.y, l.x - sinusC.x);
    const double column = detSinCos(5 * phi + 2.2 * l.z / k.r.z).c;
    if (column > 0.7) return {k.structure, shade(a, q, hu.kidneyCortex, 10, 11)};
    return {k.structure, shade(a, q, hu.kidneyMedulla, 8, 12)};
}

double spleenSdf(const Anatomy& a, const Probe& pr) {
    const Spleen& s = a.spleen;
    if (!s.box.contains(pr.q)) return kFar;
    double d = smax(s.body.sdf(pr.q), -s.notch.sdf(pr.q), 8);
    d += 5 * a.noise.medium(pr.q + channel(12));
    d = std::max(d, pr.q.z - (pr.dome - a.diaphragm.thickness - 1));
    d = std::max(d, (pr.layers.wallEnd + 1) - pr.layers.depth);
    return std::max(d, -(kidneySdf(a.kidneys[1], pr.q) - 4));
}

double liverSdf(const Anatomy& a, const Probe& pr) {
    const Liver& lv = a.liver;
    if (!lv.box.contains(pr.q)) return kFar;
    double d = kFar;
    for (const Ellipsoid& e : lv.lobes) d = smin(d, e.sdf(pr.q), 28);
    d += lv.coarseAmp * a.noise.coarse(pr.q + channel(13)) + 5 * a.noise.medium(pr.q + channel(14));
    d = std::max(d, pr.q.z - (pr.dome - a.diaphragm.thickness - 1));
    d = std::max(d, (pr.layers.wallEnd + 1.5) - pr.layers.depth);
    return std::max(d, -(kidneySdf(a.kidneys[0], pr.q) - 5));
}

Voxel liverVoxel(const Anatomy& a, Vec3 q) {
    for (const Lesion& les : a.liver.lesions) {
        const double d = norm(q - les.c) - les.r + 2.5 * a.noise.detail(q + channel(15));
        if (d < 0) {
            const double rim = les.rimHu * smoothstep(-3, -0.5, d);
            return {kLiver, shade(a, q, les.hu + rim, 5, 16)};
        }
    }
    return {kLiver, a.hu.liver + 5 * texture(a, q, 17) + 4 * a.noise.detail(q + channel(17))};
}

Voxel spleenVoxel(const Anatomy& a, Vec3 q) {
    const double mottle = 0.6 * a.noise.detail(q + channel(18)) + 0.4 * texture(a, q, 18);
    return {kSpleen, a.hu.spleen + a.hu.spleenMottle * 2.2 * mottle + 4 * texture(a, q, 19)};
}

// The heart rests on the central tendon of the diaphragm.
double heartSdf(const Anatomy& a, const Probe& pr) {
    const Heart& h = a.heart;
    if (!h.box.contains(pr.q)) return kFar;
    return std::max(h.body.sdf(pr.q), (pr.dome + 2) - pr.q.z);
}

Voxel heartVoxel(const Anatomy& a, const Probe& pr, double sdf) {
    const Heart& h = a.heart;
    const double septum = dot(pr.q - h.body.o.c, h.septumNormal);
    if (-sdf < 9 || std::abs(septum) < 5) return {kHeart, shade(a, pr.q, a.hu.myocardium, 8, 20)};
    return {kHeart, shade(a, pr.q, septum > 0 ? a.hu.heartLeft : a.hu.heartRight, 8, 20)};
}

// --- hollow organs ----------------------------------------------------------------------

Voxel lumenVoxel(const Anatomy& a, const TubeHit& hit, const TubeInfo& info, Vec3 q) {
    const double depth = -hit.sdf;
    if (depth < info.wall) return {info.structure, shade(a, q, a.hu.bowelWall, 10, 21)};
    const bool gas = info.kind == kViscusStomach ? q.y < info.gas
                                                 : q.y - hit.axis.y < hit.radius * (2 * info.gas - 1);
    if (gas) return {info.structure, -1000 + 15 * texture(a, q, 22)};
    const double t = a.noise.detail(q + channel(23));
    if (info.content == kContentStool) {
        if (t > 0.3) return {info.structure, -900 + 1500 * (t - 0.3) * (t - 0.3)};
        return {info.structure, 20 + 50 * t + 20 * texture(a, q, 24)};
    }
    return {info.structure, info.hu + (info.hu > 100 ? 35 : 6) * t + 5 * texture(a, q, 24)};
}

// --- lungs ------------------------------------------------------------------------------

std::optional<std::uint8_t> lungSide(const Anatomy& a, const Probe& pr, double heartSdf) {
    const Vec3 q = pr.q;
    if (q.z <= pr.dome + 0.5) return std::nullopt;
    if (pr.layers.depth < pr.layers.wallEnd + 2) return std::nullopt;
    if (heartSdf < 7 || pr.vessel.sdf < 4 || pr.muscle.sdf < 1) return std::nullopt;
    const double midX = a.spine.x(q.z) + 4, front = a.spine.front(q.z);
    if (std::abs(q.x - midX) < 17 && q.y > front - 28) return std::nullopt;
    if (std::abs(q.x - midX) < 3) return std::nullopt;
    return q.x > midX ? kLeftLung : kRightLung;
}

Voxel lungVoxel(const Anatomy& a, const Probe& pr, std::uint8_t side) {
    const Vec3 q = pr.q;
    const TubeHit v = a.lungVessels.nearest(q);
    if (v.sdf < 0) return {side, shade(a, q, a.hu.lungVessel, 15, 25)};
    const double dependent = clamp01((q.y + 60) / 160);
    const double edge = v.sdf < 1.5 ? 120 * (1.5 - v.sdf) : 0;  // partial volume of tiny vessels
    return {side, a.hu.lung + a.hu.lungGradient * dependent * dependent + 22 * texture(a, q, 26) +
                      12 * a.noise.detail(q + channel(26)) + edge};
}

// --- the classifier -----------------------------------------------------------------------

Probe makeProbe(const Anatomy& a, Vec3 q, const Layers& layers) {
    Probe pr;
    pr.q = q;
    pr.layers = layers;
    pr.dome = a.diaphragm.height(q.x, q.y);
    pr.muscle = a.muscles.nearest(q);
    pr.vessel = a.vessels.nearest(q);
    return pr;
}

std::optional<Voxel> vesselAt(const Anatomy& a, const Probe& pr) {
    if (pr.vessel.sdf >= 0) return std::nullopt;
    const TubeInfo& info = a.vessels.info(pr.vessel.tube);
    if (info.kind == kVesselInLiver && liverSdf(a, pr) > -0.5) return std::nullopt;
    return Voxel{info.structure, shade(a, pr.q, info.hu, 6, 27)};
}

// Above the abdomen only the oesophagus of the gut continues.
std::optional<Voxel> esophagusAt(const Anatomy& a, Vec3 q) {
    const TubeHit gut = a.viscera.nearest(q);
    if (gut.sdf >= 0 || a.viscera.info(gut.tube).structure != kEsophagus) return std::nullopt;
    return lumenVoxel(a, gut, a.viscera.info(gut.tube), q);
}

Voxel thoraxAt(const Anatomy& a, const Probe& pr) {
    const double heart = heartSdf(a, pr);
    if (heart < 0) return heartVoxel(a, pr, heart);
    if (auto v = esophagusAt(a, pr.q)) return *v;
    if (auto side = lungSide(a, pr, heart)) return lungVoxel(a, pr, *side);
    return fatVoxel(a, pr.q);
}

std::optional<Voxel> iliacusAt(const Anatomy& a, Vec3 q) {
    for (const IliacWing& w : a.pelvis.wings) {
        if (w.side * q.x < 0 || q.z > w.crestTop || q.z < -150 * a.patient.hs) continue;
        const WingPoint wp = wingPoint(w, q);
        if (wp.inArc && q.z < wp.crest - 4 && wp.dist < 0 && wp.dist > -(wp.half + a.pelvis.iliacusDepth))
            return muscleVoxel(a, q);
    }
    return std::nullopt;
}

Voxel abdomenAt(const Anatomy& a, const Probe& pr) {
    const Vec3 q = pr.q;
    for (const Kidney& k : a.kidneys) {
        const double d = kidneySdf(k, q);
        if (d < 0) return kidneyVoxel(a, k, q, d);
    }
    if (spleenSdf(a, pr) < 0) return spleenVoxel(a, q);
    if (a.gallbladder.present && a.gallbladder.box.contains(q)) {
        const double d = a.gallbladder.shape.sdf(q);
        if (d < 0) return {kGallbladder, -d < 1.8 ? shade(a, q, a.hu.bowelWall - 20, 8, 28) : shade(a, q, a.hu.bile, 4, 28)};
    }
    const TubeHit panc = a.solids.nearest(q);
    if (panc.sdf + 3 * a.noise.detail(q + channel(29)) < 0) {
        const double lobule = texture(a, q, 30);
        return {kPancreas, a.hu.pancreas + 12 * lobule - (lobule > 0.5 ? 60 * (lobule - 0.5) : 0)};
    }
    const TubeHit gut = a.viscera.nearest(q);
    const bool gutHere = gut.sdf < 0;
    const TubeInfo* gutInfo = gutHere ? &a.viscera.info(gut.tube) : nullptr;
    const bool upperGi = gutHere && (gutInfo->structure != kBowel && gutInfo->structure != kColon);
    if (upperGi) return lumenVoxel(a, gut, *gutInfo, q);
    if (liverSdf(a, pr) < 0) return liverVoxel(a, q);
    if (pr.muscle.sdf < 0) return muscleVoxel(a, q, a.muscles.info(pr.muscle.tube).structure);
    if (auto v = iliacusAt(a, q)) return *v;
    if (a.bladder.present && a.bladder.box.contains(q)) {
        const double d = a.bladder.shape.sdf(q);
        if (d < 0) return {kBladder, -d < 3 ? shade(a, q, a.hu.muscle, 8, 31) : shade(a, q, a.hu.urine, 4, 31)};
    }
    if (gutHere) return lumenVoxel(a, gut, *gutInfo, q);
    const TubeHit mes = a.mesentery.nearest(q);
    if (mes.sdf < 0) return {a.mesentery.info(mes.tube).structure, shade(a, q, a.mesentery.info(mes.tube).hu, 6, 27)};
    return fatVoxel(a, q);
}

Voxel classify(const Anatomy& a, Vec3 q) {
    const Layers layers = torsoLayers(a.torso, a.noise, q);
    if (layers.depth <= 0) return {kAir, a.hu.air};
    if (layers.depth < a.torso.skin) return {kSkin, shade(a, q, a.hu.skin, 8, 1)};
    if (auto v = skeletonAt(a, q)) return *v;
    if (layers.depth < layers.fatEnd) return fatVoxel(a, q);
    const Probe pr = makeProbe(a, q, layers);
    if (pr.muscle.sdf < 0 && a.muscles.info(pr.muscle.tube).kind == kMuscleBack) return muscleVoxel(a, q);
    if (layers.depth < layers.wallEnd) return muscleVoxel(a, q);
    if (auto v = vesselAt(a, pr)) return *v;
    if (q.z > pr.dome) return thoraxAt(a, pr);
    if (q.z > pr.dome - a.diaphragm.thickness) {
        if (auto v = esophagusAt(a, q)) return *v;
        return muscleVoxel(a, q, kDiaphragm);
    }
    return abdomenAt(a, pr);
}

std::uint8_t structureAt(const Anatomy& a, Vec3 q) { return classify(a, q).structure; }

// ---------------------------------------------------------------------------------------
// Builders. Positions are given for a standard adult and scaled by the patient's width (x, y)
// and height (z) scales, then jittered.

struct Scale {
    double ws, hs;
    Vec3 operator()(double x, double y, double z) const { return {x * ws, y * ws, z * hs}; }
};

// Aorta-like centre: pushed out of the vertebral body along a direction `phi` from anterior
// towards the patient's left, so it clears the bone by `gap`.
Vec3 besideSpine(const Spine& s, double z, double phi, double radius, double gap) {
    const SinCos sc = detSinCos(phi);
    const double dx = sc.s, dy = -sc.c;
    const double rx = s.rx(z), ry = s.ry(z);
    const double er = 1 / std::sqrt((dx / rx) * (dx / rx) + (dy / ry) * (dy / ry));
    const double r = er + radius + gap;
    return {s.x(z) + r * dx, s.y(z) + r * dy, z};
}

void addVertebralProcesses(Anatomy& a) {
    const Spine& s = a.spine;
    const std::uint32_t tube = a.bones.addTube(TubeInfo{kBone, kBoneTube});
    Rng rng(hashTag(a.patient.seed, "processes"));
    for (const Vertebra& v : s.levels) {
        const double zc = 0.5 * (v.zLow + v.zHigh), h = v.zHigh - v.zLow;
        const double x = s.x(zc), cy = s.canalY(zc), cry = s.canalRy(zc), crx = s.canalRx(zc);
        const double length = (v.thoracic ? 36 : 30) * a.patient.ws + rng.jitter(2, 4);
        const double drop = v.thoracic ? 22 * a.patient.hs : 5;
        const double zs = zc - 0.15 * h;
        for (double dz : {-h * 0.18, h * 0.18}) {
            a.bones.addSegment(tube, {x, cy + cry + 3, zs + dz}, {x, cy + cry + length, zs + dz - drop}, 4.2, 3.5);
            if (v.thoracic) break;
        }
        const double span = v.thoracic ? s.rx(zc) + 16 : s.rx(zc) + (v.number == 3 ? 22 : 17);
        for (double side : {-1.0, 1.0}) {
            const Vec3 root{x + side * (crx + 3), cy - 2, zc};
            const Vec3 tip = v.thoracic ? Vec3{x + side * span, cy + 9, zc + 3} : Vec3{x + side * span, cy - 7, zc + 2};
            for (double dz : {-3.0, 3.0}) {
                a.bones.addSegment(tube, root + Vec3{0, 0, dz}, tip + Vec3{0, 0, dz}, 4.5, v.thoracic ? 4.5 : 3.2);
                if (v.thoracic) break;
            }
        }
    }
}

// Rib centre line: from the head beside the vertebral body past the transverse process,
// then round the inside of the wall, falling by `fall` towards its front end.
struct RibPath {
    std::vector<Vec3> pts;
    std::vector<double> radii;
};

RibPath ribPath(const Anatomy& a, const Vertebra& v, double side, double thetaEnd, double fall, double radius) {
    const Spine& s = a.spine;
    const double zc = 0.5 * (v.zLow + v.zHigh);
    const bool floating = v.number >= 11;
    RibPath rib{{{s.x(zc) + side * s.rx(zc) * 0.8, s.y(zc) + s.ry(zc) * 0.3, zc + 3},
                 {s.x(zc) + side * (s.rx(zc) + 15), s.canalY(zc) + 5, zc - 1}},
                {radius * 0.8, radius}};
    constexpr double kAngle = 0.8;  // the rib angle, measured from the posterior midline
    constexpr int kSteps = 12;
    for (int i = 0; i <= kSteps; ++i) {
        const double f = double(i) / kSteps;
        const double theta = lerp(kAngle, thetaEnd, f);
        const double z = zc - 4 - fall * (f > 0 ? detExp(1.4 * detLog(f)) : 0.0);
        const SinCos sc = detSinCos(theta);
        const double inset = std::min(13.0, 0.45 * muscleThickness(a.torso, side * sc.s, sc.c, z) + 2);
        rib.pts.push_back(framePoint(a.torso, a.noise, side, theta, z, inset));
        rib.radii.push_back(floating ? lerp(radius, 2.5, f * f) : radius);
    }
    return rib;
}

// Costal cartilage continues a rib towards the front and rises to the sternum (ribs 5-7)
// or to the costal arch (ribs 8-10).
void addCostalCartilage(Anatomy& a, std::uint32_t tube, int n, double side, double thetaEnd, Vec3 ribEnd, double radius) {
    const double rise = (n <= 7 ? 30 : 26) * a.patient.hs;
    const double thetaCart = n <= 7 ? 3.05 : std::min(3.0, thetaEnd + 0.5);
    std::vector<Vec3> pts{ribEnd};
    std::vector<double> radii{radius};
    for (int i = 1; i <= 5; ++i) {
        const double f = i / 5.0;
        pts.push_back(framePoint(a.torso, a.noise, side, lerp(thetaEnd, thetaCart, f), ribEnd.z + rise * f, 10));
        radii.push_back(lerp(radius, 4.2, f));
    }
    a.bones.addPath(tube, pts, radii);
}

// Xiphoid and sternum body, just inside the anterior wall: a plate of three tubes.
void addSternum(Anatomy& a, std::uint32_t tube) {
    const double zx = a.diaphragm.right.z - 12;
    std::vector<Vec3> mid;
    for (double z = zx; z <= zx + 200; z += 20) mid.push_back(framePoint(a.torso, a.noise, 1, kPi, z, 12));
    for (double dx : {-10.0, 0.0, 10.0}) {
        std::vector<Vec3> pts;
        std::vector<double> radii;
        for (std::size_t i = 0; i < mid.size(); ++i) {
            const bool xiphoid = i == 0;
            pts.push_back(mid[i] + Vec3{dx * (xiphoid ? 0.1 : 1.0), 0, 0});
            radii.push_back(xiphoid ? 4 : 6);
        }
        a.bones.addPath(tube, pts, radii);
    }
}

void addRibs(Anatomy& a) {
    Rng rng(hashTag(a.patient.seed, "ribs"));
    const std::uint32_t rib = a.bones.addTube(TubeInfo{kBone, kBoneTube});
    const std::uint32_t cart = a.bones.addTube(TubeInfo{kCostalCartilage, kCartilageTube});
    // Per rib number: where its bony part ends (angle from the posterior midline) and how far
    // it falls from head to front end.
    const std::array<double, 13> endAngle{0, 0, 0, 0, 0, 2.8, 2.75, 2.65, 2.45, 2.25, 2.05, 1.65, 1.15};
    const std::array<double, 13> drop{0, 0, 0, 0, 0, 90, 92, 88, 85, 80, 72, 55, 35};
    for (const Vertebra& v : a.spine.levels) {
        if (!v.thoracic || v.number < 5) continue;
        const int n = v.number;
        for (double side : {-1.0, 1.0}) {
            const double thetaEnd = endAngle[n] + rng.jitter(0.05, 0.1);
            const double fall = drop[n] * a.patient.hs * (1 + rng.jitter(0.06, 0.12));
            const double radius = n >= 11 ? 4.0 : 4.6;
            const RibPath path = ribPath(a, v, side, thetaEnd, fall, radius);
            // Ribs are flat bars, taller than thick: two stacked tubes.
            for (double dz : {-2.5, 2.5}) {
                std::vector<Vec3> shifted = path.pts;
                for (Vec3& p : shifted) p.z += dz;
                a.bones.addPath(rib, shifted, path.radii);
            }
            if (n <= 10) addCostalCartilage(a, cart, n, side, thetaEnd, path.pts.back(), radius);
        }
    }
    addSternum(a, rib);
}

void addPelvicRami(Anatomy& a) {
    const Scale S{a.patient.ws, a.patient.hs};
    const std::uint32_t tube = a.bones.addTube(TubeInfo{kBone, kBoneTube});
    for (double s : {-1.0, 1.0}) {
        a.bones.addPath(tube, {S(s * 72, -18, -158), S(s * 40, -50, -178), S(s * 8, -62, -186)}, {13, 9, 8});
        a.bones.addPath(tube, {S(s * 80, 10, -170), S(s * 62, 30, -200), S(s * 50, 25, -225)}, {15, 14, 12});
        a.bones.addPath(tube, {S(s * 88, -5, -168), S(s * 112, 4, -188), S(s * 122, 8, -200)}, {15, 16, 18});
    }
}

void addMuscles(Anatomy& a) {
    const Spine& s = a.spine;
    const Patient& p = a.patient;
    const Scale S{p.ws, p.hs};
    Rng rng(hashTag(p.seed, "muscles"));
    const double m = p.muscularity;
    const std::uint32_t back = a.muscles.addTube(TubeInfo{kMuscle, kMuscleBack});
    for (double side : {-1.0, 1.0}) {
        std::vector<Vec3> medial, lateral;
        std::vector<double> rm, rl;
        for (double z = s.sacrumTop - 50 * p.hs; z <= 480 * p.hs; z += 25) {
            const double thoracic = smoothstep(150 * p.hs, 220 * p.hs, z);
            const double sacral = smoothstep(s.sacrumTop, s.sacrumTop - 50 * p.hs, z);
            const double cy = z < s.sacrumTop ? s.y(z) + 22 : s.canalY(z);
            const double rMedial = m * lerp(17, 13, thoracic) * (1 - 0.4 * sacral);
            const double rLateral = m * lerp(23, 17, thoracic) * (1 - 0.7 * sacral);
            medial.push_back({s.x(z) + side * (6 + rMedial * 0.7), cy + s.canalRy(z) + rMedial + 2, z});
            rm.push_back(rMedial);
            lateral.push_back({s.x(z) + side * (18 + rLateral), cy + rLateral * 0.6, z});
            rl.push_back(rLateral);
        }
        a.muscles.addPath(back, medial, rm);
        a.muscles.addPath(back, lateral, rl);
    }
    const std::uint32_t psoas = a.muscles.addTube(TubeInfo{kPsoas, kMuscleTrunk});
    const std::uint32_t ql = a.muscles.addTube(TubeInfo{kMuscle, kMuscleTrunk});
    for (double side : {-1.0, 1.0}) {
        std::vector<Vec3> pts;
        std::vector<double> radii;
        const double jx = rng.jitter(2, 4);
        for (const auto& c : std::initializer_list<std::array<double, 4>>{
                 {150, 4, 3, 6}, {110, 9, 0, 13}, {60, 14, -3, 19}, {10, 18, -6, 24}}) {
            const double z = c[0] * p.hs, r = c[3] * m;
            pts.push_back({s.x(z) + side * (s.rx(z) + r * 0.75 + jx), s.y(z) + c[2], z});
            radii.push_back(r);
        }
        for (const auto& c : std::initializer_list<std::array<double, 4>>{
                 {-40, 52, 12, 25}, {-90, 58, -4, 23}, {-140, 66, -22, 20}, {-190, 72, -40, 17}}) {
            pts.push_back(S(side * c[1] + jx, c[2], c[0]));
            radii.push_back(c[3] * m);
        }
        a.muscles.addPath(psoas, pts, radii);
        std::vector<Vec3> q;
        for (const auto& c : std::initializer_list<std::array<double, 3>>{{150, 40, 8}, {100, 50, 13}, {40, 54, 15}, {5, 56, 11}}) {
            const double z = c[0] * p.hs;
            q.push_back({s.x(z) + side * (s.rx(z) + c[1]), s.y(z) + 32, z});
        }
        a.muscles.addPath(ql, q, {9 * m, 14 * m, 16 * m, 12 * m});
    }
}

void buildKidneys(Anatomy& a) {
    const Patient& p = a.patient;
    const Scale S{p.ws, p.hs};
    Rng rng(hashTag(p.seed, "kidneys"));
    for (int i = 0; i < 2; ++i) {
        Kidney& k = a.kidneys[i];
        const double s = i == 0 ? -1 : 1;  // right kidney first, lower
        k.structure = i == 0 ? kRightKidney : kLeftKidney;
        const double size = 1 + rng.jitter(0.08, 0.18);
        const Vec3 c = S(s * 78, 36, i == 0 ? 96 : 110) + rng.jitter3(5, 10);
        const Vec3 axis{-s * 0.22, 0.18, 1};
        const Vec3 toHilum{-s * 0.78, -0.62, 0};
        k.o = orientAlong(c, axis, toHilum);
        k.r = Vec3{29, 22, 54} * (size * p.ws);
        k.cortex = rng.range(5, 7.5);
        k.box = Ellipsoid{k.o, k.r}.box(2);
    }
}

void buildSpleen(Anatomy& a) {
    const Patient& p = a.patient;
    const Scale S{p.ws, p.hs};
    Rng rng(hashTag(p.seed, "spleen"));
    const double size = detExp(rng.range(-0.55, 0.55) * kLn2Hi);
    const Vec3 c = S(86, 40, 185) + Vec3{0, -12 * (size - 1), -22 * (size - 1)} + rng.jitter3(5, 10);
    const Vec3 outward = normalized(Vec3{0.8, 0.6, 0});
    const Vec3 along{0, -0.35, 1};
    Spleen& sp = a.spleen;
    sp.body = ellipsoid(c, Vec3{22, 44, 55} * (size * p.ws), along, outward);
    // The hilum: a shallow concavity on the medial (visceral) surface.
    const double thick = 22 * size * p.ws;
    sp.notch = ellipsoid(c - outward * (2.0 * thick), Vec3{1.45 * thick, 30 * size * p.ws, 36 * size * p.ws}, along, outward);
    sp.box = sp.body.box(8);
}

void buildLiver(Anatomy& a) {
    const Patient& p = a.patient;
    const Scale S{p.ws, p.hs};
    Rng rng(hashTag(p.seed, "liver"));
    const double size = 1 + rng.jitter(0.1, 0.2);
    const Vec3 shift = rng.jitter3(5, 10);
    const Vec3 anchor = S(-40, 0, 185);
    auto lobe = [&](Vec3 c, Vec3 r, Vec3 axis, Vec3 hint) {
        const Vec3 cj = anchor + (c - anchor) * size + shift;
        a.liver.lobes.push_back(ellipsoid(cj, r * (size * p.ws), axis, hint));
    };
    const double tilt = rng.jitter(0.1, 0.2);
    lobe(S(-72, 8, 172), {70, 88, 90}, {0, 0, 1}, {1, tilt, 0});
    lobe(S(-15, -48, 190), {48, 46, 46}, {0, 0, 1}, {1, 0, 0});
    lobe(S(42, -48, 200), {58, 30, 32}, {0.25, 0, 1}, {1, 0, 0});
    lobe(S(-18, 22, 175), {20, 20, 32}, {0, 0, 1}, {1, 0, 0});
    Box box;
    for (const Ellipsoid& e : a.liver.lobes) {
        const Box b = e.box(20);
        box.add(b.lo, 0);
        box.add(b.hi, 0);
    }
    a.liver.box = box;
    a.liver.coarseAmp = rng.range(9, 16);
}

void buildSmallOrgans(Anatomy& a) {
    const Patient& p = a.patient;
    const Scale S{p.ws, p.hs};
    Rng rng(hashTag(p.seed, "small-organs"));
    Organ& gb = a.gallbladder;
    gb.present = rng.chance(0.9);
    const double gbSize = rng.range(0.6, 1.3);
    gb.shape = ellipsoid(S(-52, -56, 128) + rng.jitter3(5, 10), Vec3{15, 15, 38} * (gbSize * p.ws), {0.15, -0.6, -0.8});
    gb.box = gb.shape.box(1);
    Organ& bl = a.bladder;
    const double blSize = rng.range(0.5, 1.3);
    bl.shape = ellipsoid(S(0, -42, -165) + Vec3{0, 0, 20 * (blSize - 1)}, Vec3{45, 34, 34} * (blSize * p.ws), {0, 0, 1});
    bl.box = bl.shape.box(1);
    Heart& h = a.heart;
    const double hsz = rng.range(0.9, 1.15) * p.ws;
    const double zc = a.diaphragm.central.z + 42 * hsz;
    h.body = ellipsoid(Vec3{a.spine.x(zc) + 35 * p.ws, -32 * p.ws, zc}, Vec3{44, 38, 64} * hsz, {0.7, -0.45, -0.55}, {1, 1, 0});
    h.septumNormal = normalized(Vec3{0.6, 0.75, -0.1});
    h.box = h.body.box(10);
}

void buildPancreas(Anatomy& a) {
    const Patient& p = a.patient;
    const Scale S{p.ws, p.hs};
    Rng rng(hashTag(p.seed, "pancreas"));
    const double size = 1 + rng.jitter(0.1, 0.2);
    const Vec3 shift = rng.jitter3(4, 8);
    const std::uint32_t tube = a.solids.addTube(TubeInfo{kPancreas, 0});
    std::vector<Vec3> pts;
    for (const Vec3& c : {S(-38, -12, 98), S(-24, -28, 110), S(-5, -38, 116), S(25, -32, 123), S(55, -8, 133),
                          S(80, 18, 145)})
        pts.push_back(c + shift);
    std::vector<double> radii{17, 13, 11, 11, 10, 8.5};
    for (double& r : radii) r *= size;
    a.solids.addPath(tube, pts, radii);
}

TubeInfo vesselInfo(std::uint8_t structure, VesselKind kind, double hu) {
    return {structure, kind, kContentFluid, float(hu), 0, 0};
}

TubeInfo gutInfo(std::uint8_t structure, ViscusKind kind, Content content, double hu, double gas, double wall) {
    return {structure, kind, content, float(hu), float(gas), float(wall)};
}

// The stomach as a J-shaped tube: fundus under the left dome, body, antrum, pylorus. Gas
// floats to the front (the patient is supine) above a horizontal level.
struct Stomach {
    std::vector<Vec3> centre;
    double fundusRadius = 38;
    double fill = 20;  // HU of the content, shared with the duodenum
};

Stomach addStomach(Anatomy& a, Rng& rng) {
    const Patient& p = a.patient;
    const double size = rng.range(0.65, 1.25);
    Stomach st;
    st.fill = p.oralContrast && rng.chance(0.8) ? a.hu.oral : (rng.chance(0.3) ? 45 : a.hu.fluid);
    const double domeL = a.diaphragm.height(55 * p.ws, 20 * p.ws);
    st.fundusRadius = 38 * size * p.ws;
    const double zF = domeL - st.fundusRadius * 0.7;
    const Vec3 shift = rng.jitter3(4, 8);
    st.centre = {Vec3{55 * p.ws, 22 * p.ws, zF}, Vec3{62 * p.ws, -12 * p.ws, zF - 35 * p.hs},
                 Vec3{45 * p.ws, -45 * p.ws, zF - 62 * p.hs}, Vec3{10 * p.ws, -60 * p.ws, zF - 78 * p.hs},
                 Vec3{-22 * p.ws, -50 * p.ws, zF - 76 * p.hs}};
    for (Vec3& v : st.centre) v = v + shift;
    const std::vector<double> radii{st.fundusRadius, 36 * size * p.ws, 30 * size * p.ws, 24 * size * p.ws, 11};
    double yMin = kFar, yMax = -kFar;
    for (std::size_t i = 0; i < st.centre.size(); ++i) {
        yMin = std::min(yMin, st.centre[i].y - radii[i]);
        yMax = std::max(yMax, st.centre[i].y + radii[i]);
    }
    const double gasLevel = yMin + rng.range(0.0, 0.4) * (yMax - yMin);
    const double wall = lerp(7, 4, clamp01((size - 0.65) / 0.6));  // a collapsed stomach has a thick wall
    const std::uint32_t tube = a.viscera.addTube(gutInfo(kStomach, kViscusStomach, kContentFluid, st.fill, gasLevel, wall));
    a.viscera.addPath(tube, st.centre, radii);
    return st;
}

// Duodenal C-loop round the pancreatic head; its third part crosses between the aorta and
// the superior mesenteric artery.
void addDuodenum(Anatomy& a, const Stomach& st, Rng& rng) {
    const Patient& p = a.patient;
    const Scale S{p.ws, p.hs};
    const Vec3 pylorus = st.centre.back();
    const double sfLow = a.spine.front(65 * p.hs);
    const std::vector<Vec3> pts{pylorus, Vec3{-42 * p.ws, -35 * p.ws, pylorus.z + 3}, Vec3{-55 * p.ws, -8 * p.ws, pylorus.z - 15},
                                S(-55, 0, 72), Vec3{-25 * p.ws, sfLow - 30, 62 * p.hs}, Vec3{15 * p.ws, sfLow - 30, 65 * p.hs},
                                Vec3{32 * p.ws, a.spine.front(90 * p.hs) - 30, 92 * p.hs}};
    const std::uint32_t tube = a.viscera.addTube(gutInfo(kDuodenum, kViscusLoop, kContentFluid, st.fill, rng.range(0.0, 0.3), 2.5));
    a.viscera.addPath(tube, pts, {11, 14, 13, 13, 12, 12, 11});
}

// Oesophagus in front of the spine, right of the descending aorta, down to the cardia.
void addEsophagus(Anatomy& a, const Stomach& st) {
    const Patient& p = a.patient;
    const Spine& s = a.spine;
    std::vector<Vec3> pts;
    for (double z : {480.0, 380.0, 300.0}) {
        const double zz = z * p.hs;
        pts.push_back({s.x(zz) + 3, s.front(zz) - 14 - 0.04 * (z - 300), zz});
    }
    const double zHiatus = st.centre.front().z + 20;
    pts.push_back({s.x(zHiatus) + 18, s.front(zHiatus) - 32, zHiatus});
    pts.push_back(st.centre.front() + Vec3{-st.fundusRadius * 0.6, 0, st.fundusRadius * 0.3});
    const std::uint32_t tube = a.viscera.addTube(gutInfo(kEsophagus, kViscusLoop, kContentFluid, 40, 0.1, 5));
    a.viscera.addPath(tube, pts, {8, 8, 8, 8, 9});
}

void buildUpperGi(Anatomy& a) {
    Rng rng(hashTag(a.patient.seed, "stomach"));
    const Stomach st = addStomach(a, rng);
    addDuodenum(a, st, rng);
    addEsophagus(a, st);
}

void buildColon(Anatomy& a) {
    const Patient& p = a.patient;
    const Scale S{p.ws, p.hs};
    Rng rng(hashTag(p.seed, "colon"));
    const bool contrast = p.oralContrast && rng.chance(0.5);
    const Content content = contrast ? kContentFluid : kContentStool;
    // Caecum, ascending, transverse (sagging), descending, sigmoid colon and rectum; parts
    // share their end points so the flexures join.
    const std::vector<std::array<double, 4>> ctrl{
        {-85, -25, -50, 28}, {-95, 5, 0, 25},    {-98, 12, 60, 24},   {-85, -20, 105, 23}, {-50, -68, 95, 22},
        {0, -76, 75, 21},    {50, -65, 100, 22}, {85, -15, 145, 22},  {100, -2, 110, 19},  {102, 25, 40, 18},
        {95, 15, -20, 18},   {70, -20, -70, 18}, {30, -30, -90, 17},  {0, 20, -115, 16},   {0, 55, -150, 20},
        {0, 62, -200, 18}};
    std::vector<Vec3> centre;
    std::vector<double> radius;
    for (const auto& c : ctrl) {
        const Vec3 j = rng.jitter3(4, 9);
        centre.push_back(S(c[0], c[1], c[2]) + j);
        radius.push_back(c[3] * p.ws * (1 + rng.jitter(0.1, 0.2)));
    }
    struct Part { std::size_t first, last; double gas; };
    for (const Part& part : {Part{0, 3, 0.25}, Part{3, 7, 0.5}, Part{7, 10, 0.3}, Part{10, 15, 0.2}}) {
        const double gas = clamp01(part.gas + rng.jitter(0.1, 0.2));
        const std::uint32_t tube = a.viscera.addTube(gutInfo(kColon, kViscusLoop, content, a.hu.oral * 0.8, gas, 2.5));
        std::vector<Vec3> pts{centre[part.first]};
        std::vector<double> radii{radius[part.first]};
        for (std::size_t i = part.first + 1; i <= part.last; ++i) {
            // Haustra: the radius alternates every ~18 mm.
            const Vec3 from = centre[i - 1], to = centre[i];
            const int n = std::max(1, int(norm(to - from) / 18));
            for (int k = 1; k < n; ++k) {
                pts.push_back(from + (to - from) * (double(k) / n));
                radii.push_back(radius[i] * (k % 2 ? 0.82 : 1.05));
            }
            pts.push_back(to);
            radii.push_back(radius[i]);
        }
        a.viscera.addPath(tube, pts, radii);
    }
}

// The aorta's centre line: descending thoracic aorta left of the spine, abdominal aorta
// left-anterior of it, ending at the bifurcation.
struct Aorta {
    std::vector<Vec3> centre;
    std::vector<double> radius;
    // Centre and radius at height z (clamped to the ends).
    std::pair<Vec3, double> at(double z) const {
        for (std::size_t i = 0; i + 1 < centre.size(); ++i)
            if (z <= centre[i].z && z >= centre[i + 1].z) {
                const double t = (centre[i].z - z) / (centre[i].z - centre[i + 1].z);
                return {centre[i] + (centre[i + 1] - centre[i]) * t, lerp(radius[i], radius[i + 1], t)};
            }
        return {centre.back(), radius.back()};
    }
};

Aorta buildAorta(const Anatomy& a, Rng& rng) {
    const Patient& p = a.patient;
    const double scale = (1 + rng.jitter(0.05, 0.08)) * std::sqrt(p.ws);
    struct Ctrl { double z, phi, r, gap; };
    const std::vector<Ctrl> ctrl{{480, 1.1, 13.5, 3}, {380, 1.05, 13.2, 3}, {290, 0.95, 12.8, 3}, {210, 0.65, 12.2, 3},
                                 {160, 0.45, 11.8, 2}, {120, 0.4, 11.5, 2}, {70, 0.4, 11, 2}, {30, 0.3, 10.8, 2}};
    Aorta ao;
    for (const Ctrl& c : ctrl) {
        const Vec3 wobble = rng.jitter3(1.5, 3);
        ao.centre.push_back(besideSpine(a.spine, c.z * p.hs, c.phi, c.r * scale, c.gap) + Vec3{wobble.x, wobble.y, 0});
        ao.radius.push_back(c.r * scale);
    }
    return ao;
}

// Iliac, coeliac, mesenteric, renal and lumbar arteries.
void addArterialBranches(Anatomy& a, const Aorta& ao, std::uint32_t artery, Rng& rng) {
    const Patient& p = a.patient;
    const Spine& s = a.spine;
    const Scale S{p.ws, p.hs};
    const Vec3 end = ao.centre.back();
    const double rEnd = ao.radius.back();
    const Vec3 bif = end + Vec3{-4, 0, -12 * p.hs};
    a.vessels.addSegment(artery, end, bif, rEnd, rEnd * 0.95);
    for (double side : {-1.0, 1.0}) {
        const Vec3 ci = Vec3{side * 28 * p.ws, s.front(-40 * p.hs) - 8, -40 * p.hs};
        a.vessels.addSegment(artery, bif, ci, rEnd * 0.7, 6.5);
        a.vessels.addPath(artery, {ci, S(side * 40, -12, -85), S(side * 52, -32, -130), S(side * 64, -48, -178)},
                          {6.5, 5.5, 5.2, 5});
        a.vessels.addPath(artery, {ci, S(side * 42, 30, -85), S(side * 48, 45, -120)}, {5, 4, 3.2});
    }
    const auto [celiacRoot, celiacR] = ao.at(142 * p.hs);
    const Vec3 celiac = celiacRoot + Vec3{-2, -celiacR - 12, 4};
    a.vessels.addSegment(artery, celiacRoot, celiac, 4, 3.8);
    const Vec3 hepaticMid = S(-25, -40, 148);
    a.hepaticArteryEnd = S(-55, -15, 160);
    a.vessels.addPath(artery, {celiac, hepaticMid, S(-45, -28, 152), a.hepaticArteryEnd}, {3.5, 3.2, 3, 2.6});
    a.vessels.addPath(artery, {hepaticMid, S(-32, -38, 125), S(-36, -34, 100)}, {2.4, 2.2, 2});  // gastroduodenal
    a.vessels.addPath(artery, {celiac, S(10, -36, 165), S(25, -30, 182)}, {2.4, 2.2, 2});        // left gastric
    std::vector<Vec3> splenic{celiac};
    for (int i = 1; i <= 5; ++i) {
        const double t = i / 5.0;
        const Vec3 w = rng.jitter3(4, 7);
        splenic.push_back(Vec3{lerp(celiac.x, 82 * p.ws, t), lerp(celiac.y, 30 * p.ws, t), lerp(celiac.z, 160 * p.hs, t)} + w);
    }
    a.vessels.addPath(artery, splenic, {3.5, 3.3, 3.2, 3.1, 3, 2.8});
    const auto [smaRoot, smaR] = ao.at(125 * p.hs);
    const Vec3 sma1 = smaRoot + Vec3{-3, -smaR - 14, -10 * p.hs};
    a.smaPath = {smaRoot, sma1, Vec3{sma1.x - 4, s.front(70 * p.hs) - 58, 65 * p.hs},
                 Vec3{sma1.x - 14, s.front(10 * p.hs) - 55, 5 * p.hs}};
    a.vessels.addPath(artery, a.smaPath, {4.5, 4.2, 3.6, 3});
    const auto [imaRoot, imaR] = ao.at(55 * p.hs);
    a.vessels.addPath(artery, {imaRoot + Vec3{imaR * 0.5, -imaR * 0.8, 0}, S(24, -18, 20), S(30, -10, -30), S(15, 0, -80)},
                      {2.6, 2.4, 2.2, 2});
    for (const Kidney& k : a.kidneys) {
        const auto [root, r] = ao.at(k.hilum().z + 6);
        const double side = k.structure == kLeftKidney ? 1 : -1;
        const Vec3 start = root + Vec3{side * r * 0.8, 0, 0};
        // The right renal artery passes behind the vena cava.
        const Vec3 mid = side < 0 ? Vec3{s.x(start.z) - 28 * p.ws, s.front(start.z) + 2, start.z} : (start + k.hilum()) * 0.5;
        a.vessels.addPath(artery, {start, mid, k.hilum()}, {3.6, 3.3, 3});
    }
    // Lumbar arteries wind round the vertebral bodies into the back muscles.
    for (const Vertebra& v : s.levels) {
        if (v.thoracic || v.number == 5) continue;
        const double z = 0.5 * (v.zLow + v.zHigh);
        for (double side : {-1.0, 1.0})
            a.vessels.addPath(artery, {ao.at(z).first, besideSpine(s, z, side * 1.6, 1.6, 1), besideSpine(s, z, side * 2.4, 1.6, 2)},
                              {1.8, 1.6, 1.5});
    }
}

// Inferior vena cava right of the aorta, with the iliac and renal veins; the left renal vein
// crosses between the aorta and the superior mesenteric artery.
void addVenaCava(Anatomy& a, const Aorta& ao, Rng& rng) {
    const Patient& p = a.patient;
    const Spine& s = a.spine;
    const Scale S{p.ws, p.hs};
    const std::uint32_t ivcLow = a.vessels.addTube(vesselInfo(kVenous, kVesselPlain, a.hu.ivcLow));
    const std::uint32_t ivcHigh = a.vessels.addTube(vesselInfo(kVenous, kVesselPlain, a.hu.ivcHigh));
    const std::uint32_t renal = a.vessels.addTube(vesselInfo(kVenous, kVesselPlain, a.hu.renalVein));
    const double vr = (1 + rng.jitter(0.08, 0.15)) * p.ws;
    const double zRenal = a.kidneys[0].hilum().z + 4;
    std::vector<Vec3> low, high;
    for (double z : {-5.0, 40.0, 80.0}) low.push_back(besideSpine(s, z * p.hs, -0.55, 11 * vr, 3));
    low.push_back(besideSpine(s, zRenal, -0.6, 11.5 * vr, 3));
    for (double z : {150.0, 200.0}) high.push_back(besideSpine(s, z * p.hs, -0.5, 12 * vr, 9 + 0.1 * (z - 150)));
    const double zTop = a.diaphragm.right.z + 10;
    high.insert(high.begin(), low.back());
    high.push_back(besideSpine(s, zTop, -0.35, 12 * vr, 16));
    high.push_back(Vec3{high.back().x + 8, high.back().y - 25, zTop + 25});
    a.vessels.addPath(ivcLow, low, std::vector<double>(low.size(), 11 * vr));
    a.vessels.addPath(ivcHigh, high, std::vector<double>(high.size(), 12 * vr));
    for (double side : {-1.0, 1.0}) {
        const Vec3 ci = Vec3{side * 30 * p.ws, s.front(-45 * p.hs) - 2, -45 * p.hs};
        a.vessels.addPath(ivcLow, {low.front(), ci, S(side * 45, -2, -85), S(side * 55, -22, -130), S(side * 66, -40, -178)},
                          {10 * vr, 8.5, 7.5, 7, 6.5});
    }
    for (const Kidney& k : a.kidneys) {
        const bool left = k.structure == kLeftKidney;
        const Vec3 join = low.back() + Vec3{0, 0, left ? 2.0 : -4.0};
        std::vector<Vec3> path{k.hilum()};
        if (left) {
            const auto [c, r] = ao.at(join.z);
            path.push_back(Vec3{c.x + r + 6, c.y - r - 2, join.z});
            path.push_back(Vec3{c.x, c.y - r - 6, join.z});
        }
        path.push_back(join);
        a.vessels.addPath(renal, path, std::vector<double>(path.size(), 5));
    }
}

void buildMajorVessels(Anatomy& a) {
    Rng rng(hashTag(a.patient.seed, "vessels"));
    const Aorta ao = buildAorta(a, rng);
    const std::uint32_t artery = a.vessels.addTube(vesselInfo(kArtery, kVesselPlain, a.hu.aorta));
    a.vessels.addPath(artery, ao.centre, ao.radius);
    addArterialBranches(a, ao, artery, rng);
    addVenaCava(a, ao, rng);
}

struct TreeShape {
    double narrowing = 0.79;  // child / parent radius; 0.79 is Murray's law for two equal children
    double reach = 0.5;       // how far towards its group's centroid a branch runs before splitting
    double minRadius = 1.4;
};

// Grows a vessel tree from `root` into `targets` by recursive median splits: each branch runs
// part of the way to its group's centroid, then splits in two and narrows.
void growTree(TubeSet& set, std::uint32_t tube, Vec3 root, double radius, std::vector<Vec3> targets,
              const TreeShape& shape, Rng& rng) {
    if (targets.empty()) return;
    if (targets.size() == 1 || radius < shape.minRadius) {
        for (const Vec3& t : targets) set.addSegment(tube, root, t, radius, std::max(0.8, radius * 0.7));
        return;
    }
    Vec3 c;
    for (const Vec3& t : targets) c = c + t;
    c = c * (1.0 / double(targets.size()));
    const Vec3 w = rng.jitter3(2, 4);
    const Vec3 branch = root + (c - root) * shape.reach + w;
    set.addSegment(tube, root, branch, radius, radius * 0.95);
    Vec3 lo{kFar, kFar, kFar}, hi{-kFar, -kFar, -kFar};
    for (const Vec3& t : targets)
        for (int ax = 0; ax < 3; ++ax) {
            lo[ax] = std::min(lo[ax], t[ax]);
            hi[ax] = std::max(hi[ax], t[ax]);
        }
    int axis = 0;
    for (int ax = 1; ax < 3; ++ax)
        if (hi[ax] - lo[ax] > hi[axis] - lo[axis]) axis = ax;
    // A total order, so every standard library sorts the same way.
    std::sort(targets.begin(), targets.end(), [axis](const Vec3& u, const Vec3& v) {
        return std::array<double, 4>{u[axis], u.x, u.y, u.z} < std::array<double, 4>{v[axis], v.x, v.y, v.z};
    });
    const std::size_t half = targets.size() / 2;
    const double child = radius * shape.narrowing;
    growTree(set, tube, branch, child, std::vector<Vec3>(targets.begin(), targets.begin() + half), shape, rng);
    growTree(set, tube, branch, child, std::vector<Vec3>(targets.begin() + half, targets.end()), shape, rng);
}

Probe probeAt(const Anatomy& a, Vec3 q) { return makeProbe(a, q, torsoLayers(a.torso, a.noise, q)); }

// Random points where `accept` holds, drawn from a box.
std::vector<Vec3> samplePoints(Rng& rng, const Box& box, int count, int tries, const std::function<bool(Vec3)>& accept) {
    std::vector<Vec3> pts;
    for (int i = 0; i < tries && int(pts.size()) < count; ++i) {
        const double x = rng.range(box.lo.x, box.hi.x);
        const double y = rng.range(box.lo.y, box.hi.y);
        const double z = rng.range(box.lo.z, box.hi.z);
        if (accept({x, y, z})) pts.push_back({x, y, z});
    }
    return pts;
}

void buildLiverVessels(Anatomy& a) {
    const Patient& p = a.patient;
    const Scale S{p.ws, p.hs};
    Rng rng(hashTag(p.seed, "liver-vessels"));
    auto deepInLiver = [&](double depth) {
        return [&a, depth](Vec3 q) { return liverSdf(a, probeAt(a, q)) < -depth; };
    };
    // Extrahepatic portal system: splenic vein and SMV join behind the pancreatic neck.
    const std::uint32_t portal = a.vessels.addTube(vesselInfo(kPortal, kVesselPlain, a.hu.portal));
    const Vec3 confluence = S(-12, -22, 112);
    const Vec3 porta = S(-50, -18, 150) + rng.jitter3(3, 6);
    a.vessels.addPath(portal, {confluence, S(-30, -22, 130), porta}, {7.5, 7.5, 7.5});
    a.vessels.addPath(portal, {confluence, S(20, -18, 120), S(55, 5, 132), S(78, 25, 150)}, {5.5, 5.2, 5, 4.8});
    a.smvPath = {confluence, S(-8, -40, 90), S(-12, -48, 40), S(-20, -45, 0)};
    a.vessels.addPath(portal, a.smvPath, {6, 5.5, 4.5, 3.5});

    const std::uint32_t inPortal = a.vessels.addTube(vesselInfo(kPortal, kVesselInLiver, a.hu.portal));
    const std::uint32_t inHepatic = a.vessels.addTube(vesselInfo(kVenous, kVesselInLiver, a.hu.hepaticVein));
    const std::vector<Vec3> portalTargets = samplePoints(rng, a.liver.box, 48, 6000, deepInLiver(12));
    std::vector<Vec3> right, left;
    for (const Vec3& t : portalTargets) (t.x < porta.x + 25 ? right : left).push_back(t);
    const TreeShape liverTree;
    growTree(a.vessels, inPortal, porta, 6.5, right, liverTree, rng);
    growTree(a.vessels, inPortal, porta, 5.5, left, liverTree, rng);
    // The hepatic artery branches run with the portal branches, much thinner.
    const std::uint32_t inArtery = a.vessels.addTube(vesselInfo(kArtery, kVesselInLiver, a.hu.aorta * 0.9));
    const std::vector<Vec3> arteryTargets = samplePoints(rng, a.liver.box, 16, 3000, deepInLiver(12));
    growTree(a.vessels, inArtery, a.hepaticArteryEnd, 2.4, arteryTargets, TreeShape{0.85, 0.5, 1.2}, rng);

    // Hepatic veins converge on the IVC just below the diaphragm.
    const Vec3 ivcTop = besideSpine(a.spine, a.diaphragm.right.z - 15, -0.4, 12 * p.ws, 14);
    const std::vector<Vec3> hepaticTargets = samplePoints(rng, a.liver.box, 36, 6000, deepInLiver(10));
    std::array<std::vector<Vec3>, 3> groups;
    for (const Vec3& t : hepaticTargets) groups[t.x < -60 * p.ws ? 0 : (t.x < -10 * p.ws ? 1 : 2)].push_back(t);
    for (const auto& g : groups) growTree(a.vessels, inHepatic, ivcTop, 6, g, liverTree, rng);
}

void buildLesions(Anatomy& a) {
    const Patient& p = a.patient;
    Rng rng(hashTag(p.seed, "lesions"));
    if (rng.chance(0.45)) return;
    const int count = 1 + rng.below(6);
    for (int i = 0; i < count; ++i) {
        Lesion les;
        les.r = rng.range(4, 22);
        const double r = les.r;
        const auto c = samplePoints(rng, a.liver.box, 1, 400, [&a, r](Vec3 q) { return liverSdf(a, probeAt(a, q)) < -0.6 * r; });
        if (c.empty()) continue;
        les.c = c.front();
        if (rng.chance(0.35)) {
            les.hu = rng.range(3, 15);
        } else {
            les.hu = std::max(10.0, a.hu.liver - rng.range(30, 65));
            les.rimHu = rng.range(0, 25);
        }
        a.liver.lesions.push_back(les);
    }
}

void buildLungVessels(Anatomy& a) {
    const Patient& p = a.patient;
    Rng rng(hashTag(p.seed, "lung-vessels"));
    const std::uint32_t tube = a.lungVessels.addTube(TubeInfo{kLeftLung, 0});
    const double zMin = a.diaphragm.floor, zMax = std::max(p.zHi, zMin + 40);
    if (p.zHi < zMin) return;
    for (double side : {-1.0, 1.0}) {
        Box box;
        box.lo = {side < 0 ? -170 * p.ws : 0, -120 * p.ws, zMin};
        box.hi = {side < 0 ? 0 : 170 * p.ws, 120 * p.ws, zMax};
        const auto targets = samplePoints(rng, box, 420, 16000, [&a, side](Vec3 q) {
            const Probe pr = probeAt(a, q);
            const auto s = lungSide(a, pr, heartSdf(a, pr));
            return s && ((*s == kLeftLung) == (side > 0));
        });
        const double zh = std::max(zMax + 40, 330 * p.hs);
        const Vec3 hilum{side * 45 * p.ws, a.spine.front(zh) - 5, zh};
        growTree(a.lungVessels, tube, hilum, 8, targets, TreeShape{0.87, 0.6, 1.2}, rng);
    }
}

// Small bowel: self-avoiding walks through the free cells of a coarse grid laid over the fat
// that the other organs leave, drawn as smooth tubes; each run of a walk has its own content.
struct BowelGrid {
    Vec3 lo;
    double cell = 18;
    std::array<int, 3> n{0, 0, 0};
    std::vector<char> free;
    std::vector<std::array<int, 3>> freeCells;
    std::size_t id(const std::array<int, 3>& c) const { return (std::size_t(c[2]) * n[1] + c[1]) * n[0] + c[0]; }
    Vec3 centre(const std::array<int, 3>& c) const { return lo + Vec3{c[0] * cell, c[1] * cell, c[2] * cell}; }
    bool inside(const std::array<int, 3>& c) const {
        for (int a = 0; a < 3; ++a)
            if (c[a] < 0 || c[a] >= n[a]) return false;
        return true;
    }
};

BowelGrid freeBowelCells(const Anatomy& a) {
    const Patient& p = a.patient;
    BowelGrid g;
    g.cell = 18 * p.ws;
    g.lo = {-135 * p.ws, -105 * p.ws, -150 * p.hs};
    g.n = {int(270 * p.ws / g.cell) + 1, int(150 * p.ws / g.cell) + 1, int(270 * p.hs / g.cell) + 1};
    g.free.assign(std::size_t(g.n[0]) * g.n[1] * g.n[2], 0);
    for (int k = 0; k < g.n[2]; ++k)
        for (int j = 0; j < g.n[1]; ++j)
            for (int i = 0; i < g.n[0]; ++i) {
                const Vec3 c = g.centre({i, j, k});
                bool ok = true;
                for (const Vec3& d : {Vec3{0, 0, 0}, Vec3{5, 0, 0}, Vec3{-5, 0, 0}, Vec3{0, 5, 0}, Vec3{0, -5, 0},
                                      Vec3{0, 0, 5}, Vec3{0, 0, -5}})
                    if (structureAt(a, c + d) != kFat) {
                        ok = false;
                        break;
                    }
                if (ok) {
                    g.free[g.id({i, j, k})] = 1;
                    g.freeCells.push_back({i, j, k});
                }
            }
    return g;
}

// One walk: cells visited in order until it is stuck or the bowel has its length.
std::vector<std::array<int, 3>> bowelWalk(const BowelGrid& g, std::vector<char>& used, std::array<int, 3> cur,
                                          int budget, Rng& rng) {
    static constexpr std::array<std::array<int, 3>, 6> kSteps{{{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}}};
    std::vector<std::array<int, 3>> walk{cur};
    used[g.id(cur)] = 1;
    int dir = rng.below(6);
    while (int(walk.size()) < budget) {
        std::array<int, 6> options{};
        int count = 0;
        for (int d = 0; d < 6; ++d) {
            const std::array<int, 3> c{cur[0] + kSteps[d][0], cur[1] + kSteps[d][1], cur[2] + kSteps[d][2]};
            if (g.inside(c) && g.free[g.id(c)] && !used[g.id(c)]) options[count++] = d;
        }
        if (count == 0) break;
        bool straight = false;
        for (int c = 0; c < count; ++c) straight = straight || options[c] == dir;
        if (!(straight && rng.chance(0.4))) dir = options[rng.below(count)];
        cur = {cur[0] + kSteps[dir][0], cur[1] + kSteps[dir][1], cur[2] + kSteps[dir][2]};
        used[g.id(cur)] = 1;
        walk.push_back(cur);
    }
    return walk;
}

TubeInfo bowelContent(const Anatomy& a, Rng& rng, bool& collapsed) {
    collapsed = rng.chance(0.2);
    const double hu = a.patient.oralContrast && rng.chance(0.7) ? a.hu.oral * rng.range(0.5, 1.1) : a.hu.fluid;
    const double gas = rng.chance(0.15) ? rng.range(0.2, 0.6) : 0;
    return gutInfo(kBowel, kViscusLoop, kContentFluid, hu, gas, collapsed ? 6 : 2.2);
}

// Rounds the corners of a walk with quadratic Bezier arcs between the midpoints of its steps.
void addBowelWalk(Anatomy& a, const std::vector<Vec3>& pts, const std::vector<std::uint32_t>& tubes,
                  const std::vector<double>& radii) {
    const std::size_t n = pts.size();
    if (n < 2) return;
    auto mid = [&](std::size_t i) { return (pts[i] + pts[i + 1]) * 0.5; };
    a.viscera.addSegment(tubes[0], pts[0], mid(0), radii[0], radii[0]);
    for (std::size_t i = 1; i + 1 < n; ++i) {
        const Vec3 from = mid(i - 1), to = mid(i);
        const Vec3 apex = from * 0.25 + pts[i] * 0.5 + to * 0.25;
        a.viscera.addSegment(tubes[i], from, apex, radii[i], radii[i]);
        a.viscera.addSegment(tubes[i], apex, to, radii[i], radii[i]);
    }
    a.viscera.addSegment(tubes[n - 1], mid(n - 2), pts[n - 1], radii[n - 1], radii[n - 1]);
}

void buildSmallBowel(Anatomy& a) {
    const Patient& p = a.patient;
    Rng rng(hashTag(p.seed, "small-bowel"));
    const BowelGrid g = freeBowelCells(a);
    if (g.freeCells.empty()) return;
    const int target = int(rng.range(0.65, 0.92) * double(g.freeCells.size()));
    std::vector<char> used(g.free.size(), 0);
    int visited = 0;
    for (int attempt = 0; attempt < 4 * int(g.freeCells.size()) && visited < target; ++attempt) {
        const std::array<int, 3> start = g.freeCells[rng.below(int(g.freeCells.size()))];
        if (used[g.id(start)]) continue;
        const auto walk = bowelWalk(g, used, start, target - visited, rng);
        visited += int(walk.size());
        std::vector<Vec3> pts;
        std::vector<std::uint32_t> tubes;
        std::vector<double> radii;
        std::uint32_t tube = 0;
        double radius = 0;
        int runLeft = 0;
        for (const auto& c : walk) {
            const Vec3 centre = g.centre(c);
            if (runLeft-- <= 0) {
                bool collapsed = false;
                tube = a.viscera.addTube(bowelContent(a, rng, collapsed));
                const bool jejunum = centre.x > -20 * p.ws && centre.z > 40 * p.hs;
                radius = collapsed ? 6.5 * p.ws : (jejunum ? 11.5 : 10) * p.ws * rng.range(0.9, 1.15);
                runLeft = 3 + rng.below(6);
            }
            const Vec3 j = rng.jitter3(2.5, 5);
            pts.push_back(centre + j);
            tubes.push_back(tube);
            radii.push_back(radius);
        }
        addBowelWalk(a, pts, tubes, radii);
    }
}

// Jejunal and ileal arteries and veins fan out from the superior mesenteric vessels through
// the mesenteric fat towards the bowel loops.
void buildMesentery(Anatomy& a) {
    const Patient& p = a.patient;
    Rng rng(hashTag(p.seed, "mesentery"));
    const std::uint32_t artery = a.mesentery.addTube(vesselInfo(kArtery, kVesselPlain, a.hu.aorta * 0.85));
    const std::uint32_t vein = a.mesentery.addTube(vesselInfo(kPortal, kVesselPlain, a.hu.portal * 0.9));
    auto inFat = [&a](Vec3 q) { return structureAt(a, q) == kFat || structureAt(a, q) == kBowel; };
    for (const auto& [path, tube] : {std::pair{a.smaPath, artery}, std::pair{a.smvPath, vein}}) {
        for (int b = 0; b < 9; ++b) {
            const double t = 1.0 + 2.0 * (b + 0.5) / 9;  // along the last two segments of the path
            const std::size_t i = std::min<std::size_t>(path.size() - 2, std::size_t(t));
            const Vec3 root = path[i] + (path[i + 1] - path[i]) * (t - double(i));
            Box box;
            box.lo = {-110 * p.ws, -95 * p.ws, root.z - 70 * p.hs};
            box.hi = {110 * p.ws, 15 * p.ws, root.z + 15 * p.hs};
            const auto targets = samplePoints(rng, box, 6, 300, inFat);
            growTree(a.mesentery, tube, root, 2.3, targets, TreeShape{0.82, 0.55, 1.0}, rng);
        }
    }
}

Anatomy buildAnatomy(const Patient& p) {
    Anatomy a(p);
    a.hu = drawTissueHu(p);
    a.torso = buildTorso(p);
    a.spine = buildSpine(p);
    a.diaphragm = buildDiaphragm(p);
    a.pelvis = buildPelvis(p);
    addVertebralProcesses(a);
    addRibs(a);
    addPelvicRami(a);
    a.bones.index(14);
    addMuscles(a);
    a.muscles.index(16);
    buildKidneys(a);
    buildSpleen(a);
    buildLiver(a);
    buildSmallOrgans(a);
    buildPancreas(a);
    a.solids.index(16);
    buildUpperGi(a);
    buildColon(a);
    a.viscera.index(16);
    buildMajorVessels(a);
    a.vessels.index(14);
    buildLiverVessels(a);
    a.vessels.index(14);
    buildLesions(a);
    buildLungVessels(a);
    a.lungVessels.index(12);
    buildSmallBowel(a);
    a.viscera.index(16);
    buildMesentery(a);
    a.mesentery.index(14);
    return a;
}

// ---------------------------------------------------------------------------------------
// Scanner placement, voxel grid, rendering.

// anatomy = rot * (scanner - shift)
struct Placement {
    std::array<double, 9> rot{1, 0, 0, 0, 1, 0, 0, 0, 1};
    Vec3 shift;
    Vec3 toAnatomy(Vec3 p) const {
        const Vec3 d = p - shift;
        return {rot[0] * d.x + rot[1] * d.y + rot[2] * d.z, rot[3] * d.x + rot[4] * d.y + rot[5] * d.z,
                rot[6] * d.x + rot[7] * d.y + rot[8] * d.z};
    }
    Vec3 toScanner(Vec3 q) const {
        return Vec3{rot[0] * q.x + rot[3] * q.y + rot[6] * q.z, rot[1] * q.x + rot[4] * q.y + rot[7] * q.z,
                    rot[2] * q.x + rot[5] * q.y + rot[8] * q.z} + shift;
    }
};

std::array<double, 9> rotation(Vec3 angles) {
    const SinCos x = detSinCos(angles.x), y = detSinCos(angles.y), z = detSinCos(angles.z);
    const std::array<double, 9> rx{1, 0, 0, 0, x.c, -x.s, 0, x.s, x.c};
    const std::array<double, 9> ry{y.c, 0, y.s, 0, 1, 0, -y.s, 0, y.c};
    const std::array<double, 9> rz{z.c, -z.s, 0, z.s, z.c, 0, 0, 0, 1};
    auto mul = [](const std::array<double, 9>& a, const std::array<double, 9>& b) {
        std::array<double, 9> m{};
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) m[i * 3 + j] = a[i * 3] * b[j] + a[i * 3 + 1] * b[3 + j] + a[i * 3 + 2] * b[6 + j];
        return m;
    };
    return mul(rz, mul(rx, ry));
}

// Field of view from the body outline: like a scanner's reconstruction FOV, the in-plane
// spacing follows the body size within 1.2-1.8 mm, and the grid grows when that is not enough.
Geometry chooseGeometry(const Anatomy& a, Placement& place) {
    const Patient& p = a.patient;
    Rng rng(hashTag(p.seed, "geometry"));
    place.rot = rotation(p.angles);
    Box body;
    for (double z = p.zLo; z <= p.zHi + 1e-9; z += 10)
        for (int i = 0; i < 72; ++i) {
            const SinCos sc = detSinCos(2 * kPi * i / 72);
            const double r = frameRadius(a.torso, a.noise, sc.s, sc.c, z) + fatThickness(a.torso, a.noise, sc.s, sc.c, z) + 3;
            body.add(place.toScanner({r * sc.s, r * sc.c, z}), 0);
        }
    const double extent = std::max(body.hi.x - body.lo.x, body.hi.y - body.lo.y) + 24;
    const double spacing = std::clamp(extent / 256 + rng.jitter(0.05, 0.1), 1.2, 1.8);
    const int n = std::max(256, int(std::ceil(extent / spacing / 2)) * 2);
    const double dx = rng.jitter(4, 8), dy = rng.jitter(4, 8);
    Geometry g;
    g.dims = {n, n, int(std::round((p.zHi - p.zLo) / p.spacingZ)) + 1};
    g.dims[2] = std::clamp(g.dims[2], 80, 200);
    g.spacing = {spacing, spacing, p.spacingZ};
    const double tableZ = std::round(rng.range(-400, 100));
    g.origin = {0.5 * (body.lo.x + body.hi.x) + dx - 0.5 * (n - 1) * spacing,
                0.5 * (body.lo.y + body.hi.y) + dy - 0.5 * (n - 1) * spacing, tableZ};
    // The first slice sits at the bottom of the scan range.
    place.shift.z = tableZ - place.toScanner({0, 0, p.zLo}).z;
    return g;
}

void parallelFor(int n, const std::function<void(int)>& fn) {
    const int threads = std::clamp(int(std::thread::hardware_concurrency()), 1, 16);
    std::atomic<int> next{0};
    auto work = [&] {
        for (int i = next++; i < n; i = next++) fn(i);
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < std::min(threads, n); ++t) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
}

// The grid's direction is the identity by construction; computing the position here keeps the
// phantom's arithmetic in this file, under its floating-point contract.
Vec3 voxelCentre(const Geometry& g, double i, double j, double k) {
    return {g.origin.x + i * g.spacing.x, g.origin.y + j * g.spacing.y, g.origin.z + k * g.spacing.z};
}

// Per row of slice k, the voxel range that may hold the body (outline plus a margin that
// covers the tilt of the slice), so the air around the patient needs no classification.
std::vector<std::array<int, 2>> bodySpans(const Anatomy& a, const Placement& place, const Geometry& g, int k) {
    const int nx = g.dims[0], ny = g.dims[1];
    const double z = place.toAnatomy(voxelCentre(g, 0.5 * (nx - 1), 0.5 * (ny - 1), k)).z;
    constexpr int kAngles = 180;
    std::vector<Vec3> outline;
    for (int i = 0; i < kAngles; ++i) {
        const SinCos sc = detSinCos(2 * kPi * i / kAngles);
        const double r = frameRadius(a.torso, a.noise, sc.s, sc.c, z) + fatThickness(a.torso, a.noise, sc.s, sc.c, z) +
                         a.torso.skin + 8;
        outline.push_back(place.toScanner({r * sc.s, r * sc.c, z}));
    }
    std::vector<std::array<int, 2>> spans(ny, {0, -1});
    for (int j = 0; j < ny; ++j) {
        const double y = g.origin.y + j * g.spacing.y;
        double lo = kFar, hi = -kFar;
        for (int i = 0; i < kAngles; ++i) {
            const Vec3 p0 = outline[i], p1 = outline[(i + 1) % kAngles];
            if ((p0.y - y) * (p1.y - y) > 0 || p0.y == p1.y) continue;
            const double x = p0.x + (p1.x - p0.x) * (y - p0.y) / (p1.y - p0.y);
            lo = std::min(lo, x);
            hi = std::max(hi, x);
        }
        if (lo > hi) continue;
        spans[j] = {std::max(0, int(std::floor((lo - g.origin.x) / g.spacing.x)) - 1),
                    std::min(nx - 1, int(std::ceil((hi - g.origin.x) / g.spacing.x)) + 1)};
    }
    return spans;
}

void rasterize(const Anatomy& a, const Placement& place, const Geometry& g, LabelVolume& structures,
               std::vector<float>& hu) {
    parallelFor(g.dims[2], [&](int k) {
        const auto spans = bodySpans(a, place, g, k);
        for (int j = 0; j < g.dims[1]; ++j)
            for (int i = 0; i < g.dims[0]; ++i) {
                const std::size_t idx = structures.index(i, j, k);
                if (i < spans[j][0] || i > spans[j][1]) {
                    hu[idx] = float(a.hu.air);
                    continue;
                }
                const Voxel v = classify(a, place.toAnatomy(voxelCentre(g, i, j, k)));
                structures.voxels[idx] = v.structure;
                hu[idx] = float(v.hu);
            }
    });
}

std::vector<double> gaussianKernel(double sigma) {
    std::vector<double> w(5);
    double sum = 0;
    for (int t = -2; t <= 2; ++t) sum += (w[t + 2] = detExp(-0.5 * t * t / (sigma * sigma)));
    for (double& v : w) v /= sum;
    return w;
}

// Separable 5-tap Gaussian (partial volume and the reconstruction kernel); edges replicate.
void blur(std::vector<float>& v, const std::array<int, 3>& dims, double sigmaXY, double sigmaZ) {
    const int nx = dims[0], ny = dims[1], nz = dims[2];
    const std::vector<double> wxy = gaussianKernel(sigmaXY), wz = gaussianKernel(sigmaZ);
    const std::size_t slice = std::size_t(nx) * ny;
    std::vector<float> tmp(v.size());
    parallelFor(nz, [&](int k) {
        for (int j = 0; j < ny; ++j) {
            const float* row = &v[k * slice + std::size_t(j) * nx];
            float* out = &tmp[k * slice + std::size_t(j) * nx];
            for (int i = 0; i < nx; ++i) {
                double s = 0;
                if (i >= 2 && i + 2 < nx) {
                    for (int t = -2; t <= 2; ++t) s += wxy[t + 2] * row[i + t];
                } else {
                    for (int t = -2; t <= 2; ++t) s += wxy[t + 2] * row[std::clamp(i + t, 0, nx - 1)];
                }
                out[i] = float(s);
            }
        }
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                double s = 0;
                for (int t = -2; t <= 2; ++t) s += wxy[t + 2] * tmp[k * slice + std::size_t(std::clamp(j + t, 0, ny - 1)) * nx + i];
                v[k * slice + std::size_t(j) * nx + i] = float(s);
            }
    });
    parallelFor(ny, [&](int j) {
        for (int k = 0; k < nz; ++k)
            for (int i = 0; i < nx; ++i) {
                double s = 0;
                for (int t = -2; t <= 2; ++t) s += wz[t + 2] * v[std::clamp(k + t, 0, nz - 1) * slice + std::size_t(j) * nx + i];
                tmp[k * slice + std::size_t(j) * nx + i] = float(s);
            }
    });
    v.swap(tmp);
}

// Two standard normal values for counter `i`: Marsaglia's polar form of Box-Muller, with
// each rejection retried on the next hash of the same counter.
std::array<double, 2> gaussianPair(std::uint64_t key, std::uint64_t i) {
    for (std::uint64_t attempt = 0;; ++attempt) {
        const std::uint64_t h = hashPair(key + attempt * kGolden, i);
        const double u = double(h >> 32) * 0x1.0p-31 - 1, v = double(h & 0xffffffffu) * 0x1.0p-31 - 1;
        const double s = u * u + v * v;
        if (s > 0 && s < 1) {
            const double f = std::sqrt(-2 * detLog(s) / s);
            return {u * f, v * f};
        }
    }
}

// Gaussian noise from a counter-based hash of the voxel index, so the result does not depend
// on how slices are split between threads.
void addNoise(std::vector<float>& v, const std::array<int, 3>& dims, std::uint64_t seed, double sigma) {
    const std::size_t slice = std::size_t(dims[0]) * dims[1];
    const std::uint64_t key = hashTag(seed, "image-noise");
    parallelFor(dims[2], [&](int k) {
        const std::size_t end = (k + 1) * slice;
        for (std::size_t i = k * slice; i < end; i += 2) {
            const auto g = gaussianPair(key, i);
            v[i] = float(std::clamp(v[i] + sigma * g[0], -1024.0, 3071.0));
            if (i + 1 < end) v[i + 1] = float(std::clamp(v[i + 1] + sigma * g[1], -1024.0, 3071.0));
        }
    });
}

std::string describe(const Anatomy& a, const Geometry& g) {
    const Patient& p = a.patient;
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "%s, z %.0f..%.0f mm, %s phase%s, body scale %.2f, fat %.0f mm, liver with %d lesion(s), "
                  "%dx%dx%d voxels of %.2fx%.2fx%.2f mm, %.1f mm slices, %s kernel, noise %.1f HU",
                  protocolName(p.protocol), p.zLo, p.zHi, contrastPhaseName(p.phase), p.oralContrast ? ", oral contrast" : "",
                  p.ws, p.fat, int(a.liver.lesions.size()), g.dims[0], g.dims[1], g.dims[2], g.spacing.x, g.spacing.y,
                  g.spacing.z, p.sliceThickness, kernelName(p.kernel), p.noiseSigma);
    return buf;
}

}  // namespace

PhantomCase generatePhantom(std::uint64_t populationSeed, int index) {
    if (index < 0) throw Error("phantom index must be >= 0, got " + std::to_string(index));
    const std::uint64_t seed = hashPair(populationSeed, std::uint64_t(index));
    const Patient patient = drawPatient(populationSeed, index, seed);
    const Anatomy anatomy = buildAnatomy(patient);
    Placement place;
    const Geometry geom = chooseGeometry(anatomy, place);

    PhantomCase out;
    char id[32];
    std::snprintf(id, sizeof id, "phantom_%03d", index);
    out.id = id;
    out.structures = LabelVolume(geom);
    out.structureTable = structureTable();
    std::vector<float> hu(geom.voxelCount());
    rasterize(anatomy, place, geom, out.structures, hu);
    blur(hu, geom.dims, patient.blurXY, patient.blurZ);
    addNoise(hu, geom.dims, seed, patient.noiseSigma);
    out.ct.geom = geom;
    out.ct.voxels = std::move(hu);

    out.labels.geom = geom;
    out.labels.voxels.resize(geom.voxelCount());
    for (std::size_t i = 0; i < out.labels.voxels.size(); ++i)
        out.labels.voxels[i] = out.structureTable[out.structures.voxels[i]].soiLabel;
    out.info.seed = seed;
    out.info.phase = patient.phase;
    out.info.noiseSigmaHu = patient.noiseSigma;
    out.info.description = describe(anatomy, geom);
    return out;
}

}  // namespace cbr
