// Overlap resolution for tents, beyond the paper's union by the largest opacity (under which
// an optimised spleen tent paints kidneys and vessels yellow, and which SOI draws an
// intensity changes with every opacity the optimiser tries). Each tent is read as the
// distribution of its SOI's intensities: a triangle of unit area over low..high, peaking at
// the mean. Where tents overlap, an intensity goes to the SOI whose distribution is highest
// there (equal priors: the maximum-likelihood label of the intensity), so each SOI's own
// voxels carry its colour wherever the intensities allow it. Tissue that is no SOI (the
// label `other`: muscle, fat, bowel wall) can take part as a rival that owns intensities
// without drawing them, which keeps an organ's tent off the body wall where the wall is the
// likelier explanation. Pure functions.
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

// Sets each component's owned intervals (one entry per component, in order).
void applyOwnership(TransferFunction& tf, const std::vector<std::vector<OwnedRegion>>& owned);

}  // namespace cbr
