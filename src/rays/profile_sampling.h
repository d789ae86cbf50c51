// Sampling a volume along a physical segment at a fixed physical step, and reading the
// SOI set off a label profile.
#pragma once

#include <cstdint>
#include <vector>

#include "rays/ray_types.h"
#include "volume/soi.h"
#include "volume/volume.h"

namespace cbr {

float sampleTrilinear(const CtVolume& v, Vec3 ijk);  // outside the grid: kOutsideHu
std::uint8_t sampleNearest(const LabelVolume& v, Vec3 ijk);  // outside: background

// Samples from `fromMm` to `toMm` (both included when the length is a multiple of the
// step). `labels` may be null.
RayProfile sampleSegment(const CtVolume& ct, const LabelVolume* labels, Vec3 fromMm, Vec3 toMm, double stepMm);

// Keeps the samples from the first to the last run of `minRun` samples marked `inside`
// (labels too, when present); returns false (and leaves `p` alone) if there is no such run.
bool trimToRuns(RayProfile& p, const std::vector<bool>& inside, int minRun);
// The same samples walked from the other end (entry and exit swapped).
void reverseProfile(RayProfile& p);

// trimToRuns on non-background labels: a KB ray trimmed to the body.
bool trimToBody(RayProfile& p, int minRun);

// Label values that are SOIs and occur in a run of at least `minRun` samples, ascending.
std::vector<std::uint8_t> soisAlong(const std::vector<std::uint8_t>& labels, const SoiVocabulary& vocab, int minRun);

}  // namespace cbr
