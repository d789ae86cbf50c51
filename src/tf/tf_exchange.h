// TFs in the formats users already have: 3D Slicer's volume property text (.vp) and JSON
// (.vp.json, schema volume-property-schema-v1.0.0), Slicer's presets file (presets.xml: an
// <MRML> document of <VolumeProperty> elements whose attributes hold the .vp lines; read
// only), ParaView's colour-map JSON (an array of presets with "ColorSpace", "Name",
// "Points", "RGBPoints") and ParaView's 2D TF in a state file (.pvsm; written only, see
// "ParaView 2D" below), plus dispatch by format for cbrtf's own JSON.
//
// Mapping. Those formats hold one opacity curve and one colour curve, not per-SOI
// components, and (Slicer's) one gradient opacity for the whole TF. Export writes
// unionCurve(): opacity and colour at the same strictly increasing HU, linear between
// (Slicer: interpolation linear; ParaView: ColorSpace "RGB", midpoint 0.5, sharpness 0),
// transparent black at both ends, so the file reproduces the union exactly. Slicer's
// gradient opacity is the components' own where they all have the same one (the union
// is then the 1D union times it) and constant 1 for a 1D TF. A TF whose gradient
// dimension a file cannot hold (components with different gradient opacities or owned
// regions bounded in gradient, for Slicer; any, for ParaView) is written as
// projectTo1D(tf) with gradient opacity 1, and exportWarning() says so. Import gives one
// component "imported" (source "import") holding a point at every HU of either curve,
// each curve evaluated there as VTK does (linear inside, clamped to its end values
// outside), and the file's gradient opacity as its own; its apex and colour are those of
// its first point of largest opacity. So cbrtf -> format -> import gives the same lookup
// table, and export again gives the same bytes. Approximations on import, for files made
// elsewhere: midpoint and sharpness are read but interpolated linearly; ColorSpace other
// than RGB is interpolated in RGB; outside the file's first and last points the TF is
// empty (VTK would extend the end values); in a .vp.json, shading and lighting are not
// read; from a .vp or a preset they are validated and kept beside the TF in a
// SlicerVolumeProperty, not in the TransferFunction (export writes Slicer's CT-preset
// lighting). Scalar and colour points out of order are sorted, and an x not above the
// one before moves to the next double, as Slicer does. Gradient-opacity points out of
// order are an error; an x equal to the one before moves to the next double (Slicer's
// uCT-Skull holds "0 1 0 1"). A gradient opacity that is 1 at every gradient (Slicer's
// CT presets: "4 0 1 255 1") is no gradient dimension, so such a TF stays 1D, as does a
// .vp.json component without one or with disableGradientOpacity true. VTK's
// gradient magnitudes are >= 0, so a curve's part below 0 never applies: it is cut at 0,
// where the curve is evaluated linearly (Slicer's US-Fetal, "8 -10 0 -1 1 20 1 90 1",
// keeps 1 from 0 on, so it too imports as 1D). Gradients are HU/mm as written. Values
// are HU as written: ParaView rescales a preset to the data range unless told to keep
// the preset's range.
//
// ParaView 2D (paraview-2d). ParaView 5.11 holds a 2D TF as a TransferFunction2D proxy:
// boxes (x, y, width, height, r, g, b, a) in (scalar, gradient magnitude) units, drawn into
// an image of OutputDimensions over its Range; a volume representation uses it when
// "UseTransfer2D" is on, with the gradient magnitude as Y by default
// ("UseGradientForTransfer2D"). There is no preset form of it: ParaView saves it in a state
// file. The file written is a state holding that one proxy, registered as
// "<array>.TransferFunction2D", the name under which ParaView finds the 2D TF of the array
// it colours a volume by (File > Load State, then tick "Use 2D Transfer Function"). What
// ParaView 5.11 does with it (its source, checked with pvbatch in
// bench/paraview_exchange.sh):
// - The image is looked up over the volume's own ranges, whatever its Range says: X over
//   the array's scalar range (ParaView sets the proxy's X range to it when it colours by
//   the array), Y over gradient magnitudes 0 .. 0.25 (max - min) / mean spacing HU/mm
//   (VTK's shader assumes that range and clamps above it). So the file is made for one
//   volume (ParaViewVolume), and its Range says that volume's ranges.
// - A box is not flat: its alpha is a Gaussian about its centre with a standard deviation
//   of 0.3 of its size (a quarter of the peak at the middle of a side), its colour
//   constant; colours of overlapping boxes add.
// - Alpha is per ray sample (the representation's unit distance does not apply to a 2D
//   TF), and ParaView samples at VTK's spacing-adjusted distance (paraViewSampleDistance).
// Mapping: the gradient axis is cut into bands at every owned region's gradient bound and
// every gradient-opacity point, up to the image's top. In a band the TF is taken as its
// 1D union at the band's middle gradient (where a gradient opacity, linear within the
// band, has its mean). Each linear piece of that union with some opacity becomes one box
// over the piece's HU and the band's gradients: its colour the piece's opacity-weighted
// mean colour, its alpha the piece's mean opacity made per sample and divided by the
// Gaussian's mean over the box's part inside the image, at most 1, so that the box's mean
// is the piece's. A band from 0 gets a box mirrored below 0 and a band up to the top one
// mirrored above it, so it peaks at that edge (tissue interiors, at gradient 0, draw at
// the box's full alpha); a band over every gradient gets a box reaching ten image heights
// beyond either edge, flat to 0.3% over the image. Approximated, then: within a piece the
// opacity is a Gaussian bump of the piece's mean, not linear, and not even that mean where
// it needs an alpha above 1 or where ParaView draws a box only a few pixels across (it
// samples the Gaussian at each pixel's corner; the bench measures both); at a band edge
// inside the image the opacity falls to a quarter; gradients above the top take the top
// row's values; pieces narrower than one of the image's 1024 columns are left out, as
// ParaView leaves out such boxes. A 1D TF is written the same way, as one band.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tf/transfer_function.h"

namespace cbr {

enum class TfFormat { cbrtf, slicerVp, slicerVpJson, slicerPresets, paraview, paraview2d };

// "cbrtf", "slicer-vp", "slicer-vp-json", "slicer-presets", "paraview", "paraview-2d"
std::string tfFormatName(TfFormat f);
TfFormat parseTfFormat(const std::string& name);  // throws Error on an unknown name
// For writing: ".vp" or ".txt" -> slicerVp, ".vp.json" -> slicerVpJson, ".pvsm" ->
// paraview2d, otherwise cbrtf (ParaView's colour maps are plain ".json": ask for that
// format by name).
TfFormat tfFormatForPath(const std::filesystem::path& path);
// For reading: by file name as tfFormatForPath for Slicer's and ParaView's state names,
// ".xml" -> slicerPresets; otherwise by content: XML holding ParaView's
// <GenericParaViewApplication> or <ServerManagerState> is a state, other XML (first
// non-blank character '<') a presets file, a JSON array (or an object with "RGBPoints")
// is ParaView's colour map, an object with "volumeProperties" Slicer's, anything else
// cbrtf's. A state is not read: importing one is an error.
TfFormat detectTfFormat(const std::filesystem::path& path, const std::string& text);

// What a Slicer volume property holds beside its two curves: vtkVolumeProperty's lighting.
// VTK does not clamp it; cbrtf requires each coefficient in [0,1] and the power in [0,128]
// (vtkProperty's ranges). cbrtf's renderer does not take it yet.
struct SlicerShading {
    bool shade = false;
    double ambient = 0, diffuse = 0, specular = 0, specularPower = 0;
    friend bool operator==(const SlicerShading&, const SlicerShading&) = default;
};

// A whole .vp or presets entry. Its gradient opacity is the TF's (its component's); the
// lighting, interpolation and range are kept apart from TransferFunction so that the TF's
// ==, its JSON and the round trips stay what they are.
struct SlicerVolumeProperty {
    TransferFunction tf;  // named after the preset (presets file) or the file's stem (.vp)
    SlicerShading shading;
    bool linearInterpolation = true;  // interpolation 1; 0 is nearest
    // Slicer's TF editor range; absent from .vp files, and unset where Slicer leaves it
    // unset (min > max, its default "0 -1") or where it is not two numbers (Slicer's own
    // CT-X-ray ships "-250.0.0 1550.0"): it plays no part in rendering.
    std::optional<std::array<double, 2>> effectiveRange;
};

inline constexpr const char* kSlicerVolumePropertySchema =
    "https://raw.githubusercontent.com/slicer/slicer/main/Modules/Loadable/VolumeRendering/Resources/Schema/"
    "volume-property-schema-v1.0.0.json#";

// Text in each format; the readers throw Error(reason, where) on malformed input.
std::string toSlicerVp(const TransferFunction& tf);
TransferFunction fromSlicerVp(const std::string& text, const std::string& where);  // slicerVolumePropertyFromVp().tf
SlicerVolumeProperty slicerVolumePropertyFromVp(const std::string& text, const std::string& where);
// Every <VolumeProperty> of an MRML document, in file order, each validated (parsed with
// expat). Throws for: not XML, a root other than <MRML>, no VolumeProperty, a missing
// name or curve or lighting attribute, numbers that do not parse, a count that does not
// match its values, values out of range.
std::vector<SlicerVolumeProperty> slicerPresetsFromXml(const std::string& text, const std::string& where);
// The one named `name`; an unknown name is an error listing names that do exist.
SlicerVolumeProperty slicerPresetFromXml(const std::string& text, const std::string& name, const std::string& where);
std::string toSlicerVpJson(const TransferFunction& tf);
TransferFunction fromSlicerVpJson(const std::string& text, const std::string& where);
std::string toParaViewJson(const TransferFunction& tf);  // preset "Name": tf.name, or "cbrtf"
TransferFunction fromParaViewJson(const std::string& text, const std::string& where);  // the first preset

// The volume a ParaView 2D TF is made for (see "ParaView 2D" above): the name ParaView gives
// its array (its MetaImage reader's is "MetaImage"), its range of values (HU), its mean
// voxel spacing and ParaView's sample distance along a ray. Each needs to be finite,
// huMax > huMin, distances > 0, the name not empty.
struct ParaViewVolume {
    std::string array = "MetaImage";
    double huMin = 0, huMax = 0;
    double meanSpacingMm = 1, sampleDistanceMm = 1;
};
// The ray step ParaView 5.11's volume mapper takes (vtkVolumeMapper::
// SpacingAdjustedSampleDistance, which it locks to the input's spacing): half the mean
// spacing, times 0.01 + 0.99 c / 100 where c = (cells)^0.333 < 100, the cells counted as
// (dims - 1) along each axis. Measured with pvbatch on uniform slabs (0.214 mm for 64 x 64
// x 20 voxels of 1 mm, 0.269 mm for 64 x 64 x 40).
double paraViewSampleDistance(const std::array<double, 3>& spacingMm, const std::array<int, 3>& dims);
// The size of the image ParaView draws the boxes into (X columns, Y rows).
inline constexpr std::array<int, 2> kParaView2dImage{1024, 256};
// The top of the image's gradient axis (HU/mm): 0.25 (huMax - huMin) / meanSpacingMm.
double paraViewGradientTop(const ParaViewVolume& v);
// One TransferFunction2D box: corner (hu, gradient), size, colour and peak alpha, each as
// ParaView holds it.
struct ParaViewBox {
    double hu = 0, gradient = 0, width = 0, height = 0;
    Rgb colour{0, 0, 0};
    double alpha = 0;
    friend bool operator==(const ParaViewBox&, const ParaViewBox&) = default;
};
// The boxes for tf on volume v, bands in increasing gradient and, within one, pieces in
// increasing HU. Validates both (Error naming `where`).
std::vector<ParaViewBox> paraView2dBoxes(const TransferFunction& tf, const ParaViewVolume& v,
                                         const std::string& where = {});
// The state file's text: the proxy (Boxes, Range = [huMin, huMax, 0, top], OutputDimensions
// = kParaView2dImage, automatic rescaling off) and its registration.
std::string toParaView2dState(const TransferFunction& tf, const ParaViewVolume& v, const std::string& where = {});
// Atomic, as exportTransferFunction.
void exportParaView2d(const TransferFunction& tf, const ParaViewVolume& v, const std::filesystem::path& path,
                      bool force);

// A one-line warning when `format` cannot hold tf's gradient dimension, so the file holds
// projectTo1D(tf) (see Mapping above); nothing otherwise. Validates `tf` first.
std::optional<std::string> exportWarning(const TransferFunction& tf, TfFormat format);
// Atomic (refuses an existing file unless `force`); slicerPresets is read-only, and
// paraview2d needs its volume (exportParaView2d). Returns exportWarning(tf, format), for the
// caller to print.
std::optional<std::string> exportTransferFunction(const TransferFunction& tf, const std::filesystem::path& path,
                                                  TfFormat format, bool force);
// The TF's name is the preset's "Name" (ParaView), the preset's name (presets file) or the
// file name without its format extension (Slicer); cbrtf files keep their own. A presets
// file's entry is chosen as "presets.xml#CT-AAA" (a file whose own name holds '#' is taken
// whole); a file holding one preset needs no name.
TransferFunction importTransferFunction(const std::filesystem::path& path, std::optional<TfFormat> format = {});
// importTransferFunction for a file's text already in memory (an upload): the format from
// `fileName` (its last part only; "presets.xml#NAME" picks a preset) and the text, as for
// a file. Reads nothing from disk.
TransferFunction importTransferFunctionText(const std::string& text, const std::string& fileName);
// importTransferFunction, with the lighting where the file holds it (a .vp or a presets
// entry, whatever its name), read once.
struct ImportedTf {
    TransferFunction tf;
    std::optional<SlicerShading> shading;
};
ImportedTf importTransferFunctionAndLighting(const std::filesystem::path& path, std::optional<TfFormat> format = {});
// The same for the Slicer files that hold lighting: a .vp, or "presets.xml#NAME". Other
// formats are an error.
SlicerVolumeProperty importSlicerVolumeProperty(const std::filesystem::path& path);
// Every preset of a presets file (`cbrtf tf presets`).
std::vector<SlicerVolumeProperty> readSlicerPresets(const std::filesystem::path& path);

}  // namespace cbr
