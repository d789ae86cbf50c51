// A check of NIfTI files below ITK: ITK reads a truncated .nii.gz without complaint and
// turns NaN voxels into 0, so cbrtf reads the header and data stream itself to refuse
// truncated files and non-finite intensities with a clear reason.
#pragma once

#include <filesystem>

namespace cbr {

bool isNiftiPath(const std::filesystem::path& path);
// Throws Error naming the file when the data is shorter than the header says, the gzip
// stream is cut or damaged, or a floating-point voxel is NaN or Inf.
void checkNiftiFile(const std::filesystem::path& path);

}  // namespace cbr
