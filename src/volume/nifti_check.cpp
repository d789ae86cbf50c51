// NIfTI-1/-2 header parsing (the facts of the format: sizeof_hdr 348 or 540, dim[],
// datatype, bitpix, vox_offset) and a streaming pass over the voxel data.
#include "volume/nifti_check.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "core/error.h"
#include "volume/volume_io.h"

namespace fs = std::filesystem;

namespace cbr {
namespace {

template <class T>
T load(const unsigned char* p, bool swap) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, p, sizeof(T));
    if (swap) std::reverse(b, b + sizeof(T));
    T v;
    std::memcpy(&v, b, sizeof(T));
    return v;
}

// 2^48 bytes: no volume file comes near it, and a float or int64 offset below it converts
// exactly. (Found by bench/fuzz.sh: a float vox_offset of 2.5e30 overflowed the conversion.)
constexpr double kMaxVoxOffset = 281474976710656.0;

struct Header {
    std::uint64_t voxels = 1, dataOffset = 0;
    std::uint64_t nx = 1, ny = 1;
    int datatype = 0, bytesPerVoxel = 0;
    bool swap = false;
    double pixdim[3] = {1, 1, 1};  // voxel spacing along i, j, k
};

Header parseHeader(const std::vector<unsigned char>& h, const std::string& where) {
    Header out;
    if (h.size() < 348) throw Error("file is too short for a NIfTI header (truncated?)", where);
    const std::int32_t size = load<std::int32_t>(h.data(), false);
    const bool v2 = size == 540 || __builtin_bswap32(std::uint32_t(size)) == 540;
    out.swap = !(size == 348 || size == 540);
    if (out.swap && load<std::int32_t>(h.data(), true) != 348 && load<std::int32_t>(h.data(), true) != 540)
        throw Error("not a NIfTI file (bad header size)", where);
    if (v2 && h.size() < 540) throw Error("file is too short for a NIfTI-2 header (truncated?)", where);
    std::int64_t ndim;
    if (v2) {
        out.datatype = load<std::int16_t>(&h[12], out.swap);
        out.bytesPerVoxel = load<std::int16_t>(&h[14], out.swap) / 8;
        ndim = load<std::int64_t>(&h[16], out.swap);
        for (int d = 1; d <= ndim && d <= 7; ++d) out.voxels *= std::uint64_t(std::max<std::int64_t>(1, load<std::int64_t>(&h[16 + 8 * d], out.swap)));
        const std::int64_t offset = load<std::int64_t>(&h[168], out.swap);
        if (offset < 544) throw Error("NIfTI-2 vox_offset " + std::to_string(offset) + " lies inside the header (at least 544)", where);
        if (offset >= std::int64_t(kMaxVoxOffset))
            throw Error("NIfTI-2 vox_offset " + std::to_string(offset) + " is past any plausible file size", where);
        out.dataOffset = std::uint64_t(offset);
        for (int d = 1; d <= 3; ++d) out.pixdim[d - 1] = load<double>(&h[104 + 8 * d], out.swap);
        out.nx = std::uint64_t(std::max<std::int64_t>(1, load<std::int64_t>(&h[24], out.swap)));
        out.ny = std::uint64_t(std::max<std::int64_t>(1, load<std::int64_t>(&h[32], out.swap)));
    } else {
        ndim = load<std::int16_t>(&h[40], out.swap);
        for (int d = 1; d <= ndim && d <= 7; ++d) out.voxels *= std::uint64_t(std::max<std::int16_t>(1, load<std::int16_t>(&h[40 + 2 * d], out.swap)));
        out.datatype = load<std::int16_t>(&h[70], out.swap);
        out.bytesPerVoxel = load<std::int16_t>(&h[72], out.swap) / 8;
        const float offset = load<float>(&h[108], out.swap);
        if (!(offset >= 352))
            throw Error("NIfTI vox_offset " + std::to_string(offset) + " lies inside the header (at least 352)", where);
        if (!(offset < kMaxVoxOffset))  // beyond any file, and past what an integer offset holds
            throw Error("NIfTI vox_offset " + std::to_string(offset) + " is past any plausible file size", where);
        out.dataOffset = std::uint64_t(offset);
        for (int d = 1; d <= 3; ++d) out.pixdim[d - 1] = load<float>(&h[76 + 4 * d], out.swap);
        out.nx = std::uint64_t(std::max<std::int16_t>(1, load<std::int16_t>(&h[42], out.swap)));
        out.ny = std::uint64_t(std::max<std::int16_t>(1, load<std::int16_t>(&h[44], out.swap)));
    }
    if (ndim < 1 || ndim > 7) throw Error("NIfTI header has an invalid number of dimensions", where);
    // ITK would read a zero, NaN or negative spacing as 1 mm (a negative one also flips the axis).
    for (int d = 0; d < std::min<std::int64_t>(ndim, 3); ++d)
        if (!std::isfinite(out.pixdim[d]) || !(out.pixdim[d] > 0))
            throw Error("NIfTI pixdim[" + std::to_string(d + 1) + "] is " + std::to_string(out.pixdim[d]) +
                            "; voxel spacing must be positive",
                        where);
    return out;
}

class Stream {
public:
    explicit Stream(const fs::path& p) : gz_(gzopen(p.c_str(), "rb")) {}
    ~Stream() {
        if (gz_) gzclose(gz_);
    }
    bool ok() const { return gz_ != nullptr; }
    // Reads up to n bytes; throws on a damaged stream (a cut .gz reports an error here).
    std::size_t read(void* buf, std::size_t n, const std::string& where) {
        const int got = gzread(gz_, buf, unsigned(n));
        int err = Z_OK;
        const char* msg = gzerror(gz_, &err);
        if (got < 0 || (err != Z_OK && err != Z_STREAM_END))
            throw Error(std::string("compressed data is damaged or cut short (") + msg + ")", where);
        return std::size_t(got);
    }

private:
    gzFile gz_;
};

}  // namespace

bool isNiftiPath(const fs::path& path) {
    const std::string s = path.string();
    auto ends = [&](const std::string& e) { return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0; };
    return ends(".nii") || ends(".nii.gz");
}

void checkNiftiFile(const fs::path& path) {
    const std::string where = path.string();
    Stream in(path);
    if (!in.ok()) throw Error("file is not readable", where);
    std::vector<unsigned char> head(540);
    head.resize(in.read(head.data(), head.size(), where));
    const Header h = parseHeader(head, where);
    if (h.bytesPerVoxel <= 0) throw Error("NIfTI header has an invalid bitpix", where);
    checkVoxelCount(h.voxels, path);
    const bool isFloat = h.datatype == 16 || h.datatype == 64;
    std::uint64_t pos = head.size(), index = 0, bad = 0, firstBad = 0;
    const std::uint64_t end = h.dataOffset + h.voxels * std::uint64_t(h.bytesPerVoxel);
    std::vector<unsigned char> buf(1 << 20);
    std::vector<unsigned char> carry(head.begin() + std::min<std::uint64_t>(h.dataOffset, head.size()), head.end());
    auto scan = [&](const unsigned char* p, std::size_t n) {
        for (std::size_t off = 0; off + h.bytesPerVoxel <= n; off += h.bytesPerVoxel, ++index) {
            const double x = h.datatype == 16 ? double(load<float>(p + off, h.swap)) : load<double>(p + off, h.swap);
            if (!std::isfinite(x) && bad++ == 0) firstBad = index;
        }
    };
    while (pos < end) {
        const std::size_t got = in.read(buf.data(), std::size_t(std::min<std::uint64_t>(buf.size(), end - pos)), where);
        if (got == 0) break;
        if (isFloat) {
            if (pos < h.dataOffset) {
                const std::size_t skip = std::size_t(std::min<std::uint64_t>(h.dataOffset - pos, got));
                carry.insert(carry.end(), buf.begin() + skip, buf.begin() + got);
            } else {
                carry.insert(carry.end(), buf.begin(), buf.begin() + got);
            }
            const std::size_t whole = carry.size() / h.bytesPerVoxel * h.bytesPerVoxel;
            scan(carry.data(), whole);
            carry.erase(carry.begin(), carry.begin() + whole);
        }
        pos += got;
    }
    if (pos < end)
        throw Error("file is truncated: " + std::to_string(end - std::min(pos, end)) + " bytes of voxel data are missing", where);
    if (bad)
        throw Error(std::to_string(bad) + " voxels are NaN or Inf (first at voxel " + std::to_string(firstBad % h.nx) + "," +
                        std::to_string(firstBad / h.nx % h.ny) + "," + std::to_string(firstBad / (h.nx * h.ny)) + ")",
                    where);
}

}  // namespace cbr
