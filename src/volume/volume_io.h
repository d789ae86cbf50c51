// Reading and writing volumes through ITK: NIfTI (.nii, .nii.gz), NRRD, MetaImage and
// DICOM series (a folder). ITK headers stay in the .cpp files so the rest builds fast.
// Every failure is an Error naming the file and the reason; writes are atomic.
#pragma once

#include <cstdint>
#include <filesystem>

#include "volume/volume.h"

namespace cbr {

// Every reader refuses a volume with more voxels than this before allocating any: 2^28, a
// 1 GiB float volume (512 x 512 x 1024), by default. A process-wide setting because the
// readers sit under every command and the server; the CLI sets it once (`--max-voxels`).
inline constexpr std::uint64_t kDefaultMaxVoxels = std::uint64_t(1) << 28;
void setMaxVoxels(std::uint64_t voxels);
std::uint64_t maxVoxels();
// Throws Error naming `path` when `voxels` exceeds maxVoxels().
void checkVoxelCount(std::uint64_t voxels, const std::filesystem::path& path);

// A file in any ITK format, or a folder holding one DICOM series. Intensities as float.
// Both readers return the volume re-stored in the patient frame (patient_frame.h), and
// reject a degenerate or non-orthonormal direction matrix.
// Rejects 2-D or 4-D images, volumes under 2 voxels along an axis, NaN/Inf values, volumes
// over maxVoxels(), and raw data (MetaImage, NRRD) shorter than the header says or kept
// anywhere but beside its header.
CtVolume readCtVolume(const std::filesystem::path& path);

// An integer label image (values 0..255); rejects fractional or out-of-range values.
LabelVolume readLabelVolume(const std::filesystem::path& path);

enum class CtPixel { Int16, Float32 };
// The format follows the extension (.nii.gz recommended). Written to a temporary file
// beside `path` and renamed, so a failed write leaves nothing behind.
void writeVolume(const CtVolume& v, const std::filesystem::path& path, CtPixel pixel = CtPixel::Int16);
void writeVolume(const LabelVolume& v, const std::filesystem::path& path);

// Checks shared by every reader (also used on volumes made in memory).
void checkVolumeShape(const Geometry& g, const std::filesystem::path& path);
void checkFinite(const CtVolume& v, const std::filesystem::path& path);

}  // namespace cbr
