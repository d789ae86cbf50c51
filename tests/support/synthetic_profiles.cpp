// CT-like synthetic profiles; see synthetic_profiles.h.
#include "support/synthetic_profiles.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "core/error.h"

namespace cbr {
namespace {

enum class Tissue { air, lung, fat, soft, bone };

// std distributions differ between standard libraries; these draws do not.
struct Rng {
    std::mt19937_64 engine;
    double uniform() { return double(engine() >> 11) * 0x1.0p-53; }
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    std::size_t index(std::size_t n) { return std::min(n - 1, std::size_t(uniform() * double(n))); }
    double normal() {
        const double u = 1.0 - uniform();  // (0, 1]: log stays finite
        return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * std::numbers::pi * uniform());
    }
};

struct Segment {
    Tissue tissue;
    double weight;  // relative length
};

// Skin and subcutaneous fat at both ends, as rays trimmed to the body have.
std::vector<Segment> randomAnatomy(Rng& rng) {
    static constexpr Tissue inner[] = {Tissue::soft, Tissue::soft, Tissue::soft, Tissue::fat,
                                       Tissue::bone, Tissue::lung, Tissue::air};
    std::vector<Segment> s{{Tissue::fat, rng.uniform(0.3, 1.0)}, {Tissue::soft, rng.uniform(0.3, 1.0)}};
    const int n = 2 + int(rng.index(6));
    for (int k = 0; k < n; ++k) {
        Tissue t = inner[rng.index(std::size(inner))];
        if (t == s.back().tissue) t = Tissue::soft == t ? Tissue::fat : Tissue::soft;
        const double w = t == Tissue::bone ? rng.uniform(0.2, 0.8) : rng.uniform(0.5, 3.0);
        s.push_back({t, w});
    }
    if (s.back().tissue != Tissue::soft) s.push_back({Tissue::soft, rng.uniform(0.3, 1.0)});
    s.push_back({Tissue::fat, rng.uniform(0.3, 1.0)});
    return s;
}

double tissueHu(Tissue t, Rng& rng) {
    switch (t) {
        case Tissue::air: return -1000;
        case Tissue::lung: return rng.uniform(-900, -800);
        case Tissue::fat: return -100 + 10 * rng.normal();
        case Tissue::soft: return rng.uniform(40, 100);
        case Tissue::bone: return rng.uniform(300, 1000);
    }
    return 0;
}

std::vector<float> renderProfile(const std::vector<Segment>& anatomy, std::size_t length, double noise, Rng& rng) {
    std::vector<double> weights;
    for (const Segment& s : anatomy) weights.push_back(s.weight * rng.uniform(0.6, 1.4));
    double total = 0;
    for (double w : weights) total += w;
    std::vector<double> clean(length);
    double start = 0;
    std::size_t at = 0;
    for (std::size_t k = 0; k < anatomy.size(); ++k) {
        start += weights[k] / total * double(length);
        const std::size_t end = k + 1 == anatomy.size() ? length : std::min(length, std::size_t(std::lround(start)));
        const double hu = tissueHu(anatomy[k].tissue, rng);
        for (; at < end; ++at) clean[at] = hu;
    }
    // Partial volume at tissue boundaries, as trilinear sampling gives.
    std::vector<float> p(length);
    for (std::size_t i = 0; i < length; ++i) {
        const double l = clean[i == 0 ? 0 : i - 1], r = clean[i + 1 == length ? i : i + 1];
        p[i] = float(0.25 * l + 0.5 * clean[i] + 0.25 * r + noise * rng.normal());
    }
    return p;
}

}  // namespace

std::vector<std::vector<float>> syntheticCtProfiles(std::size_t count, std::uint64_t seed,
                                                    const SyntheticProfileParams& params) {
    if (params.minLength < 2 || params.maxLength < params.minLength || params.anatomies < 1)
        throw Error("synthetic profiles need 2 <= minLength <= maxLength and at least one anatomy",
                    "syntheticCtProfiles");
    Rng rng{std::mt19937_64(seed)};
    std::vector<std::vector<Segment>> anatomies;
    for (int a = 0; a < params.anatomies; ++a) anatomies.push_back(randomAnatomy(rng));
    std::vector<std::vector<float>> profiles;
    profiles.reserve(count);
    for (std::size_t n = 0; n < count; ++n) {
        const std::size_t length = params.minLength + rng.index(params.maxLength - params.minLength + 1);
        const std::vector<Segment> own = rng.uniform() < params.randomShare ? randomAnatomy(rng) : std::vector<Segment>{};
        const std::vector<Segment>& anatomy = own.empty() ? anatomies[rng.index(anatomies.size())] : own;
        profiles.push_back(renderProfile(anatomy, length, params.noiseSigmaHu, rng));
    }
    return profiles;
}

}  // namespace cbr
