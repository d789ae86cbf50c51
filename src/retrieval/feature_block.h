// A block of floats (the KB's image and band feature rows) kept in a file mapped into
// memory rather than on the heap. A query through the image index reads a few thousand
// rows of a million-ray KB, so only their pages become resident: the process's memory does
// not grow with the KB's features, which the kernel can drop and read back as it needs.
// The file is an unlinked temporary in the temporary directory (TMPDIR, else /tmp), written
// while the KB streams its rows and gone with the process; a tmpfs there would hold it in
// memory after all.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace cbr {

class FeatureBlock {
public:
    FeatureBlock() = default;  // empty
    // The values held on the heap (small KBs built by hand, as tests do).
    explicit FeatureBlock(std::vector<float> values);
    FeatureBlock(FeatureBlock&& other) noexcept;
    FeatureBlock& operator=(FeatureBlock&& other) noexcept;
    FeatureBlock(const FeatureBlock&) = delete;
    FeatureBlock& operator=(const FeatureBlock&) = delete;
    ~FeatureBlock();

    const float* data() const { return data_; }
    std::size_t size() const { return size_; }
    bool empty() const { return size_ == 0; }
    // The values in order, a piece at a time (each but the last kPiece values long), read
    // from the file where the block is mapped: a pass over all of them (the image index's
    // fingerprint) leaves none of the mapping resident.
    static constexpr std::size_t kPiece = 8192;
    void forEachPiece(const std::function<void(const float*, std::size_t)>& visit) const;

private:
    friend class FeatureBlockWriter;
    void release();

    std::vector<float> owned_;
    void* map_ = nullptr;  // the mapping, when mapped
    std::size_t mapBytes_ = 0;
    int fd_ = -1;          // the file, kept open for forEachPiece
    const float* data_ = nullptr;
    std::size_t size_ = 0;
};

// Writes a FeatureBlock's values to its file at any position, then maps it. Throws Error
// naming the temporary directory when the file cannot be made or written (a full disk).
class FeatureBlockWriter {
public:
    FeatureBlockWriter();
    FeatureBlockWriter(const FeatureBlockWriter&) = delete;
    FeatureBlockWriter& operator=(const FeatureBlockWriter&) = delete;
    ~FeatureBlockWriter();

    // values[0 .. count) at positions at .. at + count of the block.
    void write(std::size_t at, const float* values, std::size_t count);
    // The block of the first `size` values (those never written are 0), mapped read-only.
    FeatureBlock finish(std::size_t size);

private:
    int fd_ = -1;
    std::string dir_;
};

}  // namespace cbr
