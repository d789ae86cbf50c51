// CT-like intensity profiles for the profile module's tests and benchmarks: piecewise
// constant tissue segments (air, lung, fat, soft tissue, bone) with partial-volume
// smoothing and noise, drawn from a few shared "anatomies" so that a collection has near
// neighbours the way a KB of similar patients does. Not the phantom population: these are
// rays without volumes, for exercising distances and searches quickly.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace cbr {

struct SyntheticProfileParams {
    std::size_t minLength = 100, maxLength = 400;  // samples, uniform
    int anatomies = 12;          // shared segment sequences the rays are perturbed from
    double randomShare = 0.2;    // rays with a sequence of their own instead
    double noiseSigmaHu = 12;
};

// `count` profiles, deterministic in `seed` (own draws rather than std distributions,
// whose algorithms differ between standard libraries).
std::vector<std::vector<float>> syntheticCtProfiles(std::size_t count, std::uint64_t seed,
                                                    const SyntheticProfileParams& params = {});

}  // namespace cbr
