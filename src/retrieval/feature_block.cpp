// The mapped feature block: a temporary file, pwrite() while loading, mmap() for queries.
#include "retrieval/feature_block.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "core/error.h"

namespace cbr {
namespace {

[[noreturn]] void fail(const std::string& what, const std::string& dir) {
    throw Error("cannot keep the KB's features in a temporary file: " + what + ": " + std::strerror(errno), dir);
}

}  // namespace

FeatureBlock::FeatureBlock(std::vector<float> values)
    : owned_(std::move(values)), data_(owned_.data()), size_(owned_.size()) {}

FeatureBlock::FeatureBlock(FeatureBlock&& other) noexcept { *this = std::move(other); }

FeatureBlock& FeatureBlock::operator=(FeatureBlock&& other) noexcept {
    if (this == &other) return *this;
    release();
    owned_ = std::move(other.owned_);
    map_ = other.map_;
    mapBytes_ = other.mapBytes_;
    fd_ = other.fd_;
    size_ = other.size_;
    data_ = map_ ? static_cast<const float*>(map_) : owned_.data();
    other.map_ = nullptr;
    other.mapBytes_ = 0;
    other.fd_ = -1;
    other.owned_.clear();
    other.data_ = nullptr;
    other.size_ = 0;
    return *this;
}

FeatureBlock::~FeatureBlock() { release(); }

void FeatureBlock::release() {
    if (map_) munmap(map_, mapBytes_);
    if (fd_ >= 0) close(fd_);
    map_ = nullptr;
    fd_ = -1;
}

void FeatureBlock::forEachPiece(const std::function<void(const float*, std::size_t)>& visit) const {
    if (fd_ < 0) {
        for (std::size_t at = 0; at < size_; at += kPiece) visit(data_ + at, std::min(kPiece, size_ - at));
        return;
    }
    std::vector<float> piece(kPiece);
    for (std::size_t at = 0; at < size_; at += kPiece) {
        const std::size_t n = std::min(kPiece, size_ - at), bytes = n * sizeof(float);
        std::size_t done = 0;
        while (done < bytes) {
            const ssize_t got = pread(fd_, reinterpret_cast<char*>(piece.data()) + done, bytes - done,
                                      off_t(at * sizeof(float) + done));
            if (got <= 0) {
                if (got < 0 && errno == EINTR) continue;
                throw Error("cannot read the KB's features back from their temporary file");
            }
            done += std::size_t(got);
        }
        visit(piece.data(), n);
    }
}

FeatureBlockWriter::FeatureBlockWriter() {
    std::error_code ec;
    dir_ = std::filesystem::temp_directory_path(ec).string();
    if (ec) {
        const char* tmpdir = std::getenv("TMPDIR");
        throw Error("cannot keep the KB's features in a temporary file: the temporary directory is not usable (" +
                        ec.message() + ")",
                    tmpdir ? tmpdir : "/tmp");
    }
    std::string name = (std::filesystem::path(dir_) / "cbrtf-features-XXXXXX").string();
    fd_ = mkstemp(name.data());
    if (fd_ < 0) fail("cannot create one", dir_);
    unlink(name.c_str());  // nothing to clean up, however the process ends
}

FeatureBlockWriter::~FeatureBlockWriter() {
    if (fd_ >= 0) close(fd_);
}

void FeatureBlockWriter::write(std::size_t at, const float* values, std::size_t count) {
    const char* p = reinterpret_cast<const char*>(values);
    std::size_t done = 0, bytes = count * sizeof(float);
    while (done < bytes) {
        const ssize_t put = pwrite(fd_, p + done, bytes - done, off_t(at * sizeof(float) + done));
        if (put < 0 && errno == EINTR) continue;
        if (put <= 0) fail("cannot write it", dir_);
        done += std::size_t(put);
    }
}

FeatureBlock FeatureBlockWriter::finish(std::size_t size) {
    FeatureBlock b;
    if (size == 0) return b;
    const std::size_t bytes = size * sizeof(float);
    if (ftruncate(fd_, off_t(bytes)) != 0) fail("cannot size it", dir_);
    void* map = mmap(nullptr, bytes, PROT_READ, MAP_SHARED, fd_, 0);
    if (map == MAP_FAILED) fail("cannot map it", dir_);
    // Rows are read where the index's search leads, not in sequence: read ahead of a page
    // would make pages resident that no query asked for.
    madvise(map, bytes, MADV_RANDOM);
    b.map_ = map;
    b.mapBytes_ = bytes;
    b.fd_ = fd_;
    b.data_ = static_cast<const float*>(map);
    b.size_ = size;
    fd_ = -1;
    return b;
}

}  // namespace cbr
