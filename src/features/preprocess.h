// Slice preprocessing shared by every extractor: HU window to 8 bit, resampling to square
// pixels from the physical spacings, and an aspect-preserving fit into S x S padded with
// windowed air. Plain pixels in and out; OpenCV stays inside preprocess.cpp.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rays/ray_types.h"

namespace cbr {

// HU -> grey: [level - width/2, level + width/2] maps linearly onto 0..255.
//
// Default level 100 / width 800 (-300..500 HU), wider than the abdominal soft-tissue
// window 40/400 (-160..240) on purpose: the six SOIs span lung to cortical bone. In 40/400
// every contrast vessel, kidney cortex in the arterial phase and cancellous bone clips to
// white together; here artery (~300 HU), cancellous bone (~250) and cortical bone (>500)
// stay apart, fat (-100) is still clearly darker than organs, and liver/spleen/kidney keep
// ~0.3 grey levels per HU. Lung and outside air both go black in either window; lungs
// still show as dark regions inside the body outline. A one-off check on 14 phantoms
// (image stage alone, leave-one-volume-out, default CNN) gave All recall 0.722 for 40/400,
// 0.733 here, 0.731 for 0/2000: within noise overall, the wider windows ahead on lung and bone.
struct HuWindow {
    float level = 100.0f;
    float width = 800.0f;
};

inline constexpr float kAirHu = -1000.0f;  // the padding value, before windowing

struct GreyImage {
    int width = 0, height = 0;
    std::vector<std::uint8_t> pixels;  // row-major
};

std::uint8_t windowHu(float hu, const HuWindow& window);

// Throws Error (`where` names the image) for no pixels, a pixel count other than
// width x height, or a spacing that is not positive and finite.
void checkSlice(const SliceImage& slice, const std::string& where);
// checkSlice for every image; also refuses an empty batch and null entries.
void checkBatch(const std::vector<const SliceImage*>& batch);

// The slice as S x S grey: windowed, resampled so one output pixel covers the same length
// along u and v, scaled so the longer physical side spans S pixels, centred, and padded
// with windowHu(kAirHu). Area averaging where a side shrinks, bilinear where it grows.
// Throws as checkSlice does.
GreyImage fitSlice(const SliceImage& slice, const HuWindow& window, int size);

// Scales `v` to unit Euclidean length; an all-zero vector stays zero.
void l2Normalize(std::vector<float>& v);

}  // namespace cbr
