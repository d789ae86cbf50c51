// Contrast phases of a CT scan, and the phase a labelled scan is in, read off the HU of its
// labelled arteries (the aorta enhances first and most). Used to compare real scans with the
// phantom population phase by phase; pure, no I/O.
#pragma once

#include <optional>

namespace cbr {

enum class ContrastPhase { NonContrast, Arterial, PortalVenous, Delayed };
inline constexpr ContrastPhase kContrastPhases[] = {ContrastPhase::NonContrast, ContrastPhase::Arterial,
                                                    ContrastPhase::PortalVenous, ContrastPhase::Delayed};

const char* contrastPhaseName(ContrastPhase p);  // "non-contrast", "arterial", "portal venous", "delayed"

// From the median HU of the labelled arteries: unenhanced blood is 35-50 HU, the aorta of a
// late arterial phase 250-350 HU, of a portal venous phase 150-200 HU and of a delayed phase
// 100-130 HU (the values cited in phantom/intensities.cpp); the cut points lie between those ranges.
ContrastPhase phaseFromArteryHu(double arteryMedianHu);

}  // namespace cbr
