// CT values of the phantom's tissues: the mean HU of every tissue for one patient, following
// the contrast phase and the injection strength, from published values. Owns the means
// only: texture, blur and noise are added where the voxels are made (tissue_classifier.cpp,
// phantom.cpp). Internal to src/phantom/.
#pragma once

#include "phantom/patient.h"

namespace cbr::phantom_detail {

// Mean CT values of the tissues for this patient and phase.
struct TissueHu {
    double air = -1000, fat, muscle, skin, cortex, cancellous, disc, csf, cartilage;
    double aorta, portal, hepaticVein, ivcLow, ivcHigh, renalVein, lungVessel;
    double liver, spleen, spleenMottle, kidneyCortex, kidneyMedulla, urine, pancreas;
    double bowelWall, fluid, oral, bile, myocardium, heartLeft, heartRight, lung, lungGradient;
};

TissueHu drawTissueHu(const Patient& p);

}  // namespace cbr::phantom_detail
