// PNG writing through libpng.
#include "render/png_image.h"

#include <png.h>

#include <algorithm>
#include <cstdio>
#include <memory>

#include "core/error.h"
#include "core/paths.h"

namespace fs = std::filesystem;

namespace cbr {

RgbImage::RgbImage(int w, int h, std::array<std::uint8_t, 3> fill) : width(w), height(h), rgb(std::size_t(w) * h * 3) {
    for (std::size_t i = 0; i < rgb.size(); i += 3) std::copy(fill.begin(), fill.end(), rgb.begin() + i);
}

void RgbImage::paste(const RgbImage& src, int x, int y) {
    for (int r = 0; r < src.height; ++r)
        for (int c = 0; c < src.width; ++c) {
            const int tx = x + c, ty = y + r;
            if (tx < 0 || ty < 0 || tx >= width || ty >= height) continue;
            std::copy_n(src.pixel(c, r), 3, pixel(tx, ty));
        }
}

void writePng(const RgbImage& image, const fs::path& path) {
    const fs::path tmp = temporarySibling(path);
    std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(tmp.c_str(), "wb"), &std::fclose);
    if (!f) throw Error("cannot write image", path.string());
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!png || !info || setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        f.reset();
        fs::remove(tmp);
        throw Error("cannot encode PNG", path.string());
    }
    png_init_io(png, f.get());
    png_set_IHDR(png, info, image.width, image.height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < image.height; ++y) png_write_row(png, image.pixel(0, y));
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    if (std::fflush(f.get()) != 0) throw Error("cannot write image", path.string());
    f.reset();
    commitTemporary(tmp, path);
}

std::string encodePng(const RgbImage& image) {
    png_image p{};
    p.version = PNG_IMAGE_VERSION;
    p.width = png_uint_32(image.width);
    p.height = png_uint_32(image.height);
    p.format = PNG_FORMAT_RGB;
    png_alloc_size_t size = 0;
    if (!png_image_write_to_memory(&p, nullptr, &size, 0, image.rgb.data(), 0, nullptr))
        throw Error(std::string("PNG encoding failed: ") + p.message);
    std::string out(size, '\0');
    if (!png_image_write_to_memory(&p, out.data(), &size, 0, image.rgb.data(), 0, nullptr))
        throw Error(std::string("PNG encoding failed: ") + p.message);
    out.resize(size);
    return out;
}

std::string pngDataUrl(const RgbImage& image) {
    static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    const std::string bytes = encodePng(image);
    std::string out = "data:image/png;base64,";
    out.reserve(out.size() + (bytes.size() + 2) / 3 * 4);
    for (std::size_t i = 0; i < bytes.size(); i += 3) {
        const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
        std::uint32_t v = 0;
        for (std::size_t k = 0; k < 3; ++k) v = v << 8 | (k < n ? std::uint8_t(bytes[i + k]) : 0u);
        for (std::size_t k = 0; k < 4; ++k) out += k <= n ? kAlphabet[(v >> (18 - 6 * k)) & 63] : '=';
    }
    return out;
}

}  // namespace cbr
