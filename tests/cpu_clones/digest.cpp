// Prints, to full precision, what the DTW kernels compute for fixed CT-like profile pairs:
// exact distances, staircase bounds, abandoning decisions either side of the distance,
// capped distances, and a pruned search's neighbours. run.sh compares the output of the
// x86-64-v3 clones (this CPU) with that of the baseline ones (an emulated CPU without AVX).
#include <cstdio>
#include <random>
#include <vector>

#include "profile/bounds.h"
#include "profile/distances.h"
#include "profile/search.h"

using namespace cbr;

int main() {
    std::mt19937 rng(7);
    std::vector<std::vector<float>> profiles;
    // Runs of tissue levels with noise, 20-259 samples; not whole numbers, as interpolated
    // samples are not, so that the kernels' sums and squares round.
    for (int k = 0; k < 120; ++k) {
        std::vector<float> v(20 + rng() % 240);
        float level = -1000.0f + float(rng() % 2000) * 1.013f;
        for (float& x : v) {
            if (rng() % 17 == 0) level = -1000.0f + float(rng() % 2000) * 1.013f;
            x = level + float(int(rng() % 4001) - 2000) * 0.0107f;
        }
        profiles.push_back(v);
    }
    for (std::size_t k = 0; k < profiles.size(); ++k) {
        const auto& q = profiles[k];
        const auto& c = profiles[(k * 7 + 3) % profiles.size()];
        const double d = dtwDistance(q, c);
        const StaircasePath s = dtwStaircase(q, c);
        CellFloors floors;
        cellFloors(sortProfile(q), sortProfile(c), floors);
        std::printf("%zu %.17g %.17g %d %d %.17g\n", k, d, s.distance, int(dtwExceeds(q, c, floors, d * 0.999, {})),
                    int(dtwExceeds(q, c, floors, d * 1.001, {})), dtwDistance(q, c, {}, floors, s, d * 1.0000001));
    }
    ProfileStore store;
    for (const auto& v : profiles) store.add(v);
    const PrunedDtwSearch search(store, {}, 1);
    for (int k = 0; k < 10; ++k)
        for (const Neighbour& n : search.searchKnn(profiles[std::size_t(k)], 5))
            std::printf("query %d: %zu %.17g\n", k, n.id, n.distance);
}
