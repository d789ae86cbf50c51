// DICOM series through ITK/GDCM: reading a folder as one volume, and writing a volume as
// one file per slice (CT in HU, or a binary 0/255 mask as 3D-IRCADb ships them).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "volume/volume.h"

namespace cbr {

// Whether `dir` looks like a DICOM series folder: at least two files, and the first (by
// name) carries the DICOM Part 10 mark ("DICM" at byte 128). Reads 132 bytes, not ITK.
bool looksLikeDicomSeries(const std::filesystem::path& dir);

// Reads the largest series in `dir`; ITK sorts the slices by position.
Volume<float> readDicomSeries(const std::filesystem::path& dir);

// ITK's and GDCM's warnings are multi-line notes on stderr (even on cbrtf's own DICOM output,
// whose positions are rounded to 6 digits); what matters reaches the user as cbrtf's one
// error line. Process-wide, called by every reader.
void silenceToolkitWarnings();

struct DicomSeriesInfo {
    std::string patientName;
    std::string patientId;
    std::uint64_t uidSeed = 0;  // the UIDs are derived from it, so output is reproducible
    std::string seriesDescription;
};

// Writes into `dir` (which must exist and be empty) as `image_0`, `image_1`, ...
// like 3D-IRCADb. `mask` writes uint8 0/255; otherwise int16 HU.
void writeDicomSeries(const CtVolume& ct, const std::filesystem::path& dir, const DicomSeriesInfo& info);
void writeDicomMask(const Volume<std::uint8_t>& mask, const std::filesystem::path& dir, const DicomSeriesInfo& info);

}  // namespace cbr
