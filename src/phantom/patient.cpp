// Dealing protocols and phases over the population, and the patient's global draws
// (patient.h).
#include "phantom/patient.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "phantom/random_streams.h"

namespace cbr::phantom_detail {
namespace {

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

}  // namespace

const char* protocolName(Protocol p) {
    switch (p) {
        case Protocol::UpperAbdomen: return "upper abdomen";
        case Protocol::AbdomenPelvis: return "abdomen-pelvis";
        case Protocol::ChestAbdomen: return "lower chest-upper abdomen";
        default: return "lower abdomen-pelvis";
    }
}

namespace {

// Contrast phases in the proportions of an abdominal CT workload: portal venous is the
// routine scan, non-contrast scans (stones, haemorrhage, follow-up, renal failure) are
// common, arterial and delayed phases belong to multiphase protocols. Each block of ten
// consecutive indices deals this deck, so any population of 20 holds every phase.
constexpr std::array<ContrastPhase, 10> kPhaseDeck{
    ContrastPhase::NonContrast,  ContrastPhase::NonContrast,  ContrastPhase::NonContrast,  ContrastPhase::Arterial,
    ContrastPhase::Arterial,     ContrastPhase::PortalVenous, ContrastPhase::PortalVenous, ContrastPhase::PortalVenous,
    ContrastPhase::PortalVenous, ContrastPhase::Delayed};

ContrastPhase phaseFor(std::uint64_t populationSeed, int index) { return dealt(kPhaseDeck, populationSeed, "phase-deck", index); }

}  // namespace

const char* kernelName(Kernel k) {
    switch (k) {
        case Kernel::Smooth: return "smooth";
        case Kernel::Sharp: return "sharp";
        default: return "standard";
    }
}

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

}  // namespace cbr::phantom_detail
