// TFs in the formats users already have: 3D Slicer's volume property text (.vp) and JSON
// (.vp.json, schema volume-property-schema-v1.0.0) and ParaView's colour-map JSON (an
// array of presets with "ColorSpace", "Name", "Points", "RGBPoints"), plus dispatch by
// format for cbrtf's own JSON.
//
// Mapping. Those formats hold one opacity curve and one colour curve, not per-SOI
// components. Export writes unionCurve(): opacity and colour at the same strictly
// increasing HU, linear between (Slicer: interpolation linear; ParaView: ColorSpace "RGB",
// midpoint 0.5, sharpness 0), transparent black at both ends, so the file reproduces the
// union exactly. Import gives one component "imported" (source "import") holding a point
// at every HU of either curve, each curve evaluated there as VTK does (linear inside,
// clamped to its end values outside); its apex and colour are those of its first point of
// largest opacity. So cbrtf -> format -> import gives the same lookup table, and export
// again gives the same bytes. Approximations on import, for files made elsewhere: midpoint
// and sharpness are read but interpolated linearly; ColorSpace other than RGB is
// interpolated in RGB; outside the file's first and last points the TF is empty (VTK
// would extend the end values); shading, lighting and gradient opacity are checked for
// form but not kept (export writes Slicer's CT-preset lighting and a constant gradient
// opacity of 1). Points out of order are sorted, and an x not above the one before moves
// to the next double, as Slicer does. Values are HU as written: ParaView rescales a preset
// to the data range unless told to keep the preset's range.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "tf/transfer_function.h"

namespace cbr {

enum class TfFormat { cbrtf, slicerVp, slicerVpJson, paraview };

std::string tfFormatName(TfFormat f);             // "cbrtf", "slicer-vp", "slicer-vp-json", "paraview"
TfFormat parseTfFormat(const std::string& name);  // throws Error on an unknown name
// For writing: ".vp" or ".txt" -> slicerVp, ".vp.json" -> slicerVpJson, otherwise cbrtf
// (ParaView's files are plain ".json": ask for that format by name).
TfFormat tfFormatForPath(const std::filesystem::path& path);
// For reading: by file name as tfFormatForPath for Slicer's names; otherwise by content:
// a JSON array (or an object with "RGBPoints") is ParaView's, an object with
// "volumeProperties" Slicer's, anything else cbrtf's.
TfFormat detectTfFormat(const std::filesystem::path& path, const std::string& text);

inline constexpr const char* kSlicerVolumePropertySchema =
    "https://raw.githubusercontent.com/slicer/slicer/main/Modules/Loadable/VolumeRendering/Resources/Schema/"
    "volume-property-schema-v1.0.0.json#";

// Text in each format; the readers throw Error(reason, where) on malformed input.
std::string toSlicerVp(const TransferFunction& tf);
TransferFunction fromSlicerVp(const std::string& text, const std::string& where);
std::string toSlicerVpJson(const TransferFunction& tf);
TransferFunction fromSlicerVpJson(const std::string& text, const std::string& where);
std::string toParaViewJson(const TransferFunction& tf);  // preset "Name": tf.name, or "cbrtf"
TransferFunction fromParaViewJson(const std::string& text, const std::string& where);  // the first preset

// Atomic (refuses an existing file unless `force`).
void exportTransferFunction(const TransferFunction& tf, const std::filesystem::path& path, TfFormat format, bool force);
// The TF's name is the preset's "Name" (ParaView) or the file name without its format
// extension (Slicer); cbrtf files keep their own.
TransferFunction importTransferFunction(const std::filesystem::path& path, std::optional<TfFormat> format = {});

}  // namespace cbr
