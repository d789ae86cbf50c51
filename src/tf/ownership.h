// Overlap resolution for tents, beyond the paper's union by the largest opacity (under which
// an optimised spleen tent paints kidneys and vessels yellow, and which SOI draws an
// intensity changes with every opacity the optimiser tries). Each tent is read as the
// distribution of its SOI's intensities: a triangle of unit area over low..high, peaking at
// the mean. Where tents overlap, an intensity goes to the SOI whose distribution is highest
// there (equal priors: the maximum-likelihood label of the intensity), so each SOI's own
// voxels carry its colour wherever the intensities allow it. Tissue that is no SOI (the
// label `other`: muscle, fat, bowel wall) can take part as a rival that owns intensities
// without drawing them, which keeps an organ's tent off the body wall where the wall is the
// likelier explanation.
// In 2D (issue 16) each SOI's distribution is the tent's times the SOI's distribution over
// the gradient rows of a 2D lookup table, from the gradients at its query samples: an
// intensity goes to different SOIs at different gradients where their gradients differ
// (vessels and bone rims against the organs around them). Pure functions.
#pragma once

#include <vector>

#include "tf/tents.h"
#include "tf/transfer_function.h"

namespace cbr {

// The unit-area triangle of a tent at `hu` (0 outside low..high).
double tentDensity(const Tent& t, double hu);

// Per tent of `sois`, the HU intervals it owns against the others and `rivals`, resolved on
// a grid of `stepHu` with boundaries halfway between grid points. A tent that owns all of
// its range (to within a grid step), or nothing at all (an exact duplicate of an earlier
// tent), gets no intervals: the union by the largest opacity then applies to it as before.
std::vector<std::vector<OwnedRegion>> resolveOwnership(const std::vector<Tent>& sois, const std::vector<Tent>& rivals = {},
                                                      double stepHu = 0.5);

// An SOI's gradient magnitudes as a normal in log(1 + gradient), fitted to `gradients`
// (HU/mm, its query samples'), its mean and spread shrunk towards those of `pooled` (every
// sample of the line) by n / (n + shrinkSamples), the spread kept at least minSpread. A
// smooth fit, not a histogram: a line holds tens of samples of an SOI, and per-row counts
// that noisy flip the owner of an intensity from row to row. No samples: the pooled fit.
struct GradientFit {
    double mean = 0, spread = 1;
};
GradientFit fitGradients(const std::vector<double>& gradients, const std::vector<double>& pooled,
                         double shrinkSamples = 20, double minSpread = 0.25);
// The fit's mass over each of `rows` gradient rows (lutRowStart's bands).
std::vector<double> gradientProfile(const GradientFit& fit, std::size_t rows = kLutGradientRows);

// Per tent, its owned regions over intensity and gradient: per gradient row r the intensities
// where tentDensity(t, hu) * profile[r] is highest, rows whose intervals are the same merged
// into one gradient band. `soiProfiles` (and `rivalProfiles`) hold one gradientProfile per
// tent (per rival). A tent that owns all of its range in every row gets no regions, as in 1D.
std::vector<std::vector<OwnedRegion>> resolveOwnership2D(const std::vector<Tent>& sois,
                                                         const std::vector<std::vector<double>>& soiProfiles,
                                                         const std::vector<Tent>& rivals = {},
                                                         const std::vector<std::vector<double>>& rivalProfiles = {},
                                                         double stepHu = 0.5);

// Sets each component's owned intervals (one entry per component, in order).
void applyOwnership(TransferFunction& tf, const std::vector<std::vector<OwnedRegion>>& owned);

}  // namespace cbr
