// Shared data of the renderer benchmarks (render_bench and render_frame): a CT-like volume
// made by resampling a phantom patient onto a requested grid, the abdominal tent TF they
// render with, and the view. Bench-only code; the product never links it.
#pragma once

#include <array>
#include <vector>

#include "render/camera.h"
#include "tf/transfer_function.h"
#include "volume/volume.h"

namespace cbr::bench {

struct BenchTent {
    float lo, mean, hi, apex;
    std::array<float, 3> rgb;
};

// Patient 0 of phantom population seed 1 (an abdominal CT with bone, organs, fat, lungs,
// noise and air around the body), resampled trilinearly onto `dims` voxels over the
// phantom's own physical extent.
CtVolume benchVolume(std::array<int, 3> dims);

// Lung, liver, contrast-enhanced vessels/kidney and bone tents, as the method would build them.
std::vector<BenchTent> benchTents(float apexScale = 1);
// The tents as a TF of the model (src/tf), and its lookup table: 1 HU bins over
// -1024..3071, each bin owned by the tent with the larger opacity there.
TransferFunction tentTf(const std::vector<BenchTent>& tents);
TransferLut tentLut(const std::vector<BenchTent>& tents);
// A 1D LUT repeated in every one of the 16 gradient rows of a 2D LUT: the 1D frame's image,
// at the cost of finding each sample's row.
TransferLut sameInEveryRow(const TransferLut& flat);

// Anterior orthographic view zoomed so the volume's width fills the image.
CameraSpec benchCameraSpec(int size);

}  // namespace cbr::bench
