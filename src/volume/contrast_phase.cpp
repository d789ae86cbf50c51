// Contrast phase names and the phase of a labelled scan.
#include "volume/contrast_phase.h"

namespace cbr {

const char* contrastPhaseName(ContrastPhase p) {
    switch (p) {
        case ContrastPhase::NonContrast: return "non-contrast";
        case ContrastPhase::Arterial: return "arterial";
        case ContrastPhase::Delayed: return "delayed";
        default: return "portal venous";
    }
}

ContrastPhase phaseFromArteryHu(double arteryMedianHu) {
    if (arteryMedianHu < 80) return ContrastPhase::NonContrast;
    if (arteryMedianHu < 140) return ContrastPhase::Delayed;
    if (arteryMedianHu < 230) return ContrastPhase::PortalVenous;
    return ContrastPhase::Arterial;
}

}  // namespace cbr
