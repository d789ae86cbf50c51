// The transfer-function model (METHOD.md, "TF generation"): an intensity TF in HU as a
// list of components, one per SOI, each a piecewise-linear run of control points (a tent
// by default), optionally with a gradient dimension (issue 16): a gradient-opacity factor
// over gradient magnitude, and owned regions bounded in gradient as well as in HU. It owns
// the union rule, validation, the lookup table the renderer and the optimiser read, and
// the union as one curve for the exchange formats. No file I/O here.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "tf/transfer_lut.h"

namespace cbr {

using Rgb = std::array<double, 3>;  // each channel in [0,1]

inline constexpr double kInitialApexOpacity = 0.3;  // sigma_m before optimisation
// One component per SOI; no vocabulary comes near this, and the lookup table keys components
// in 16 bits.
inline constexpr std::size_t kMaxTfComponents = 256;

// A control point carries its own colour, so imported TFs with any colour curve fit; a
// tent's feet are black and its apex has the component colour.
struct TfPoint {
    double hu = 0, opacity = 0;
    Rgb colour{0, 0, 0};
    friend bool operator==(const TfPoint&, const TfPoint&) = default;
};

// Where a component draws: a closed HU interval, over gradient magnitudes (HU/mm) from
// gradientLo (included) to gradientHi (excluded); by default every gradient, as in 1D.
struct OwnedRegion {
    double lo = 0, hi = 0;
    double gradientLo = 0, gradientHi = INFINITY;
    bool allGradients() const { return gradientLo == 0 && gradientHi == INFINITY; }
    friend bool operator==(const OwnedRegion&, const OwnedRegion&) = default;
};

// A factor on a component's opacity over gradient magnitude (HU/mm), as VTK's and Slicer's
// gradient opacity: linear between points, the end values held beyond them.
struct GradientOpacityPoint {
    double gradient = 0, opacity = 0;
    friend bool operator==(const GradientOpacityPoint&, const GradientOpacityPoint&) = default;
};

// One SOI's part of the TF: defined on [points.front().hu, points.back().hu] (its range),
// linear between points, absent outside; and, where `owned` is not empty, absent outside
// those regions too. Owned regions are how overlapping tents are resolved once, by
// intensity or by intensity and gradient (tf/ownership.h), so that which SOI draws an
// intensity no longer depends on the opacities the optimiser moves. Its opacity is the
// points' times gradientOpacity's factor at the sample's gradient (1 when empty).
struct TfComponent {
    std::string name;              // the SOI name, unique within the TF
    Rgb colour{1, 1, 1};           // the apex (display) colour
    std::vector<TfPoint> points;   // strictly increasing HU, at least 2
    std::size_t apex = 1;          // the point whose opacity the optimiser moves
    std::string source;            // where the intensities came from: "query", "kb", "import" or ""
    // Grouped by gradient band, the bands increasing and disjoint; within a band increasing,
    // disjoint HU intervals with lo <= hi. Empty: the whole range, every gradient.
    std::vector<OwnedRegion> owned;
    std::vector<GradientOpacityPoint> gradientOpacity;  // gradient >= 0 strictly increasing; empty: 1
    friend bool operator==(const TfComponent&, const TfComponent&) = default;
};

struct TransferFunction {
    std::string name;  // optional; carried into formats that name a TF (ParaView)
    std::vector<TfComponent> components;
    friend bool operator==(const TransferFunction&, const TransferFunction&) = default;
};

// soiColour() (volume/soi_colours.h) scaled to [0,1].
Rgb soiApexColour(std::uint8_t label);

// How a tent's feet are coloured: in the apex colour (a tent reads as one colour, which is
// the default), or black as in the paper, so each tent darkens towards its feet.
enum class TentFeet { coloured, black };

// The tent {(low, 0), (mean, apexOpacity), (high, 0)} with the apex colour at its apex and
// the feet coloured per `feet`; needs low < mean < high.
TfComponent tentComponent(const std::string& name, const Rgb& colour, double low, double mean, double high,
                          double apexOpacity = kInitialApexOpacity, TentFeet feet = TentFeet::coloured);

// Throws Error(reason naming the component, where) for: no components, an empty or
// duplicate name, fewer than 2 points, HU not strictly increasing, non-finite values,
// opacities or colours outside [0,1], an apex index outside the points, owned regions
// that are not as TfComponent::owned says, a gradient opacity with a negative or
// non-finite gradient, gradients not strictly increasing, or an opacity outside [0,1].
void validateTransferFunction(const TransferFunction& tf, const std::string& where = {});

// One component's opacity and colour at `hu` and gradient magnitude `gradient` (HU/mm), or
// nothing outside its range (or its owned regions).
struct TfValue {
    double opacity = 0;
    Rgb colour{0, 0, 0};
    friend bool operator==(const TfValue&, const TfValue&) = default;
};
std::optional<TfValue> evaluateComponent(const TfComponent& c, double hu, double gradient = 0);
// Whether (hu, gradient) lies in one of c's owned regions (always, when it has none).
bool ownsIntensity(const TfComponent& c, double hu, double gradient = 0);
// c's gradient-opacity factor at `gradient`.
double gradientFactor(const TfComponent& c, double gradient);

// Whether some component has a gradient dimension (a gradient opacity, or an owned region
// bounded in gradient).
bool hasGradientDimension(const TransferFunction& tf);
// The 1D TF a 1D-only target gets: gradient opacities dropped, and each component's owned
// regions merged over the gradient bands into HU intervals (the union by the largest
// opacity then settles intensities two components both owned at different gradients).
TransferFunction projectTo1D(const TransferFunction& tf);

// The union at `hu`: the owner is the component whose range holds `hu` with the largest
// opacity there; on equal opacity the one listed first wins. Opacity is the owner's (the
// maximum over components), colour the owner's; outside every range: -1, black, 0.
struct TfSample {
    int component = -1;
    TfValue value;
};
TfSample evaluate(const TransferFunction& tf, double hu, double gradient = 0);

// The table the renderer samples: entry i of a row at huMin + i (huMax - huMin) / (entries -
// 1), with the owning component per entry. A 1D TF gets one row; a TF with a gradient
// dimension kLutGradientRows, each evaluated at its middle level's gradient, so that
// `entries` x rows stays within the 65536 entries a bin index holds. Validates `tf` first.
inline constexpr std::size_t kLutGradientRows = 16;
TransferLut toLut(const TransferFunction& tf, float huMin = -1024, float huMax = 3071, std::size_t entries = 4096);
// The gradient (HU/mm) at which a row of a LUT of `rows` rows is evaluated, and where that
// row's band of gradients begins (0 for the first).
double lutRowGradient(std::size_t row, std::size_t rows);
double lutRowStart(std::size_t row, std::size_t rows);

// The optimiser's parameters: one apex opacity per component, in component order.
std::vector<double> apexOpacities(const TransferFunction& tf);
// Sets each component's apex opacity (and nothing else); throws Error on a count mismatch
// or a value outside [0,1].
void setApexOpacities(TransferFunction& tf, const std::vector<double>& opacities);

// The union as one piecewise-linear curve (opacity and colour at strictly increasing HU)
// that reproduces evaluate() at every double: points at every control point and at every
// crossing of two components; where the union jumps (a change of owner at a crossing, a
// range end with non-zero opacity) the curve holds the one-sided limit at the adjacent
// double, so linear interpolation of the curve equals the union everywhere (up to one ulp
// of HU), except for the colour where the opacity is 0, which draws nothing (a coloured
// foot gives no jump). It is zero (black, transparent) before its first and after its last
// point. A TF with a gradient dimension gives the curve of projectTo1D(tf).
struct TfCurvePoint {
    double hu = 0;
    TfValue value;
    friend bool operator==(const TfCurvePoint&, const TfCurvePoint&) = default;
};
std::vector<TfCurvePoint> unionCurve(const TransferFunction& tf);

}  // namespace cbr
