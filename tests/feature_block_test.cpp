// The mapped feature block (retrieval/feature_block.h): values where they were written,
// read back in pieces in order, pages resident only where the values are read, and an
// unusable temporary directory refused in one clear error.
#include "retrieval/feature_block.h"

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "test_support.h"

using namespace cbr;
using namespace cbr::test;

namespace {

std::vector<float> piecesOf(const FeatureBlock& b, std::vector<std::size_t>& sizes) {
    std::vector<float> all;
    b.forEachPiece([&](const float* v, std::size_t n) {
        all.insert(all.end(), v, v + n);
        sizes.push_back(n);
    });
    return all;
}

// Sets TMPDIR for the scope, as it was after.
class TmpDir {
public:
    explicit TmpDir(const std::string& dir) {
        if (const char* was = std::getenv("TMPDIR")) was_ = was;
        setenv("TMPDIR", dir.c_str(), 1);
    }
    ~TmpDir() { was_ ? setenv("TMPDIR", was_->c_str(), 1) : unsetenv("TMPDIR"); }

private:
    std::optional<std::string> was_;
};

}  // namespace

TEST(FeatureBlock, RowsWrittenAnywhereAreReadBackInPieces) {
    constexpr std::size_t n = 3 * FeatureBlock::kPiece + 123, row = 100;
    std::vector<float> want(n, 0);
    FeatureBlockWriter w;
    // Rows written back to front, every third one left out (it reads as 0), the last one short.
    for (std::size_t r = (n + row - 1) / row; r-- > 0;) {
        if (r % 3 == 1) continue;
        const std::size_t at = r * row, count = std::min(row, n - at);
        for (std::size_t i = 0; i < count; ++i) want[at + i] = float(at + i) * 0.5f + 1;
        w.write(at, want.data() + at, count);
    }
    const FeatureBlock mapped = w.finish(n);
    ASSERT_EQ(mapped.size(), n);
    EXPECT_TRUE(std::equal(want.begin(), want.end(), mapped.data()));
    const std::vector<std::size_t> pieces{FeatureBlock::kPiece, FeatureBlock::kPiece, FeatureBlock::kPiece, 123};
    std::vector<std::size_t> sizes;
    EXPECT_EQ(piecesOf(mapped, sizes), want);
    EXPECT_EQ(sizes, pieces);
    // On the heap, the same values in the same pieces; a move takes them along.
    FeatureBlock heap(want);
    FeatureBlock moved = std::move(heap);
    EXPECT_TRUE(heap.empty());
    sizes.clear();
    EXPECT_EQ(piecesOf(moved, sizes), want);
    EXPECT_EQ(sizes, pieces);
    EXPECT_TRUE(FeatureBlockWriter().finish(0).empty());
}

TEST(FeatureBlock, OnlyThePagesReadAreResident) {
    constexpr std::size_t n = std::size_t(4) << 20;  // 16 MiB of values
    FeatureBlockWriter w;
    const std::vector<float> row(std::size_t(1) << 16, 1.5f);
    for (std::size_t at = 0; at < n; at += row.size()) w.write(at, row.data(), row.size());
    const FeatureBlock b = w.finish(n);
    ASSERT_EQ(residentKb(b.data()), 0) << "written through the file, not through the mapping";
    double sum = 0;
    b.forEachPiece([&](const float* v, std::size_t k) {
        for (std::size_t i = 0; i < k; ++i) sum += v[i];
    });
    EXPECT_EQ(sum, 1.5 * double(n));
    EXPECT_EQ(residentKb(b.data()), 0) << "a pass over the pieces reads the file, not the mapping";
    EXPECT_EQ(b.data()[n / 2], 1.5f);
    const long one = residentKb(b.data());
    EXPECT_GT(one, 0);
    EXPECT_LE(one, 256) << "one value read makes its page resident, not the block";
    float every = 0;
    for (std::size_t i = 0; i < n; i += 1024) every += b.data()[i];
    EXPECT_EQ(every, 1.5f * float(n / 1024));
    EXPECT_GE(residentKb(b.data()), long(n * sizeof(float) / 1024) - 4) << "every page read";
}

TEST(FeatureBlock, AnUnusableTemporaryDirectoryIsOneClearError) {
    const TmpDir missing("/nonexistent/cbrtf-tmp");
    const std::string e = errorOf([] { FeatureBlockWriter w; });
    EXPECT_NE(e.find("temporary"), std::string::npos) << e;
    EXPECT_NE(e.find("/nonexistent/cbrtf-tmp"), std::string::npos) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
}
