// Window, isotropic resampling and letterboxing of slice images (OpenCV imgproc).
#include "features/preprocess.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace cbr {

namespace {

cv::Mat windowed(const SliceImage& slice, const HuWindow& window) {
    cv::Mat out(slice.height, slice.width, CV_8U);
    for (int r = 0; r < slice.height; ++r) {
        const float* src = slice.pixels.data() + static_cast<std::size_t>(r) * slice.width;
        std::uint8_t* dst = out.ptr<std::uint8_t>(r);
        for (int c = 0; c < slice.width; ++c) dst[c] = windowHu(src[c], window);
    }
    return out;
}

// Separable resize, one axis at a time, so a side that shrinks is area-averaged (no
// aliasing of thin structures) even while the other side grows (thick-slice axes).
cv::Mat resizeAxis(const cv::Mat& in, int width, int height) {
    const bool shrinks = width < in.cols || height < in.rows;
    cv::Mat out;
    cv::resize(in, out, cv::Size(width, height), 0, 0, shrinks ? cv::INTER_AREA : cv::INTER_LINEAR);
    return out;
}

}  // namespace

std::uint8_t windowHu(float hu, const HuWindow& window) {
    const float t = (hu - (window.level - 0.5f * window.width)) / window.width;
    return static_cast<std::uint8_t>(std::lround(std::clamp(t, 0.0f, 1.0f) * 255.0f));
}

void checkSlice(const SliceImage& slice, const std::string& where) {
    if (slice.width <= 0 || slice.height <= 0 || slice.pixels.empty())
        throw Error("empty slice image (" + std::to_string(slice.width) + " x " + std::to_string(slice.height) +
                        " pixels)",
                    where);
    if (slice.pixels.size() != static_cast<std::size_t>(slice.width) * slice.height)
        throw Error("slice image holds " + std::to_string(slice.pixels.size()) + " pixels, expected " +
                        std::to_string(slice.width) + " x " + std::to_string(slice.height),
                    where);
    const bool good = std::isfinite(slice.uSpacing) && std::isfinite(slice.vSpacing) && slice.uSpacing > 0 &&
                      slice.vSpacing > 0;
    if (!good) throw Error("slice image pixel spacing must be positive", where);
}

void checkBatch(const std::vector<const SliceImage*>& batch) {
    if (batch.empty()) throw Error("empty batch: no images to extract features from");
    for (std::size_t k = 0; k < batch.size(); ++k) {
        const std::string where = "image " + std::to_string(k) + " of the batch";
        if (!batch[k]) throw Error("null slice image", where);
        checkSlice(*batch[k], where);
    }
}

GreyImage fitSlice(const SliceImage& slice, const HuWindow& window, int size) {
    checkSlice(slice, "slice image");
    const double widthMm = slice.width * slice.uSpacing, heightMm = slice.height * slice.vSpacing;
    const double pixelsPerMm = size / std::max(widthMm, heightMm);
    const int w = std::clamp(static_cast<int>(std::lround(widthMm * pixelsPerMm)), 1, size);
    const int h = std::clamp(static_cast<int>(std::lround(heightMm * pixelsPerMm)), 1, size);
    const cv::Mat fitted = resizeAxis(resizeAxis(windowed(slice, window), w, slice.height), w, h);

    const std::size_t pixels = static_cast<std::size_t>(size) * size;
    GreyImage out{size, size, std::vector<std::uint8_t>(pixels, windowHu(kAirHu, window))};
    cv::Mat canvas(size, size, CV_8U, out.pixels.data());
    fitted.copyTo(canvas(cv::Rect((size - w) / 2, (size - h) / 2, w, h)));
    return out;
}

void l2Normalize(std::vector<float>& v) {
    double sum = 0;
    for (float x : v) sum += static_cast<double>(x) * x;
    if (sum <= 0) return;
    const float inv = static_cast<float>(1.0 / std::sqrt(sum));
    for (float& x : v) x *= inv;
}

}  // namespace cbr
