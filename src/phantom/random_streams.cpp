// The phantom's hashes (random_streams.h).
#include "phantom/random_streams.h"

namespace cbr::phantom_detail {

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

Vec3 channel(int c) { return {173.3 * c, -311.7 * c, 97.1 * c}; }

}  // namespace cbr::phantom_detail
