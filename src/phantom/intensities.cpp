// Tissue HU per patient and contrast phase (intensities.h).
#include "phantom/intensities.h"

#include <array>

#include "phantom/random_streams.h"

namespace cbr::phantom_detail {
namespace {

// Contrast-enhanced HU per phase, each scaled by the patient's injection strength c (the
// liver and spleen as base + gain * c); the values cited in drawTissueHu.
struct Enhancement {
    double aorta, portal, hepaticVein, ivcLow, ivcHigh, renalVein, lungVessel;
    std::array<double, 2> liver, spleen;
    double spleenMottle, kidneyCortex, kidneyMedulla, pancreas, bowelWall, heartLeft, heartRight;
};

const Enhancement& enhancementOf(ContrastPhase phase) {
    static const Enhancement kArterial{285, 125, 95, 95, 125, 165, 210, {50, 18}, {0, 85}, 32, 185, 75, 105, 85, 285, 165};
    static const Enhancement kPortalVenous{175, 175, 160, 130, 150, 165, 160, {55, 50}, {60, 50}, 6, 175, 148, 95, 95, 165, 165};
    static const Enhancement kDelayed{115, 115, 115, 115, 115, 115, 115, {50, 35}, {45, 40}, 4, 130, 135, 75, 75, 115, 115};
    return phase == ContrastPhase::Arterial ? kArterial : (phase == ContrastPhase::Delayed ? kDelayed : kPortalVenous);
}

}  // namespace

TissueHu drawTissueHu(const Patient& p) {
    Rng rng(hashTag(p.seed, "tissue-hu"));
    TissueHu h;
    h.fat = rng.range(-118, -86);
    h.muscle = rng.range(42, 62);
    h.skin = rng.range(10, 40);
    const double density = rng.range(0.75, 1.15);
    h.cortex = 800 * density;
    // Trabecular bone spans 50-300 HU across adults and falls with age and osteoporosis
    // (Pickhardt et al., Ann Intern Med 2013: L1 under 110 HU osteoporotic, over 160 normal).
    h.cancellous = rng.range(90, 260);
    h.disc = rng.range(70, 95);
    h.csf = rng.range(10, 30);
    h.cartilage = rng.range(90, 170);
    h.urine = rng.range(0, 15);
    h.fluid = rng.range(0, 30);
    h.oral = rng.range(150, 330);
    h.bile = rng.range(0, 20);
    h.lung = rng.range(-900, -820);
    h.lungGradient = rng.range(40, 120);
    h.myocardium = rng.range(80, 110);
    const double c = p.contrast;
    const double steatosis = rng.range(-12, 6);
    // Organ and blood HU per phase, from published CT values:
    // - non-contrast: blood 35-50 HU, rising with the haematocrit (New & Aronow, Radiology
    //   1976); liver 50-65 HU and spleen about 8-10 HU below it (Boll & Merkle, RadioGraphics
    //   2009; Kodama et al., AJR 2007); renal parenchyma 30-45 HU; pancreas 40-50 HU.
    // - arterial (late arterial, about 35 s): aorta 250-350 HU, renal cortex 150-200 HU over a
    //   darker medulla (corticomedullary phase), liver 60-80 HU, spleen heterogeneous.
    // - portal venous (about 70 s): aorta and portal vein 150-200 HU, liver enhancing by at
    //   least 50 HU (Heiken et al., Radiology 1995), spleen 110-130 HU, kidney homogeneous.
    // - delayed (3-5 min): blood 100-130 HU, liver and spleen 80-100 HU, renal parenchyma
    //   fading, urine in the collecting system enhancing (excretory).
    switch (p.phase) {
        case ContrastPhase::NonContrast: {
            const double blood = rng.range(33, 50);
            h.aorta = blood;
            h.portal = blood;
            h.hepaticVein = blood;
            h.ivcLow = blood;
            h.ivcHigh = blood;
            h.renalVein = blood;
            h.lungVessel = blood;
            h.liver = rng.range(50, 64) + steatosis;
            h.spleen = h.liver - rng.range(4, 14);
            h.spleenMottle = 4;
            h.kidneyCortex = rng.range(30, 42);
            h.kidneyMedulla = h.kidneyCortex - rng.range(2, 8);
            h.pancreas = rng.range(38, 50);
            h.bowelWall = rng.range(35, 48);
            h.myocardium = rng.range(40, 55);
            h.heartLeft = blood;
            h.heartRight = blood;
            break;
        }
        case ContrastPhase::Arterial:
        case ContrastPhase::PortalVenous:
        case ContrastPhase::Delayed: {
            const Enhancement& e = enhancementOf(p.phase);
            h.aorta = e.aorta * c;
            h.portal = e.portal * c;
            h.hepaticVein = e.hepaticVein * c;
            h.ivcLow = e.ivcLow * c;
            h.ivcHigh = e.ivcHigh * c;
            h.renalVein = e.renalVein * c;
            h.lungVessel = e.lungVessel * c;
            h.liver = e.liver[0] + e.liver[1] * c + steatosis;
            h.spleen = e.spleen[0] + e.spleen[1] * c;
            h.spleenMottle = e.spleenMottle;
            h.kidneyCortex = e.kidneyCortex * c;
            h.kidneyMedulla = e.kidneyMedulla * c;
            if (p.phase == ContrastPhase::Delayed) h.urine = rng.range(120, 320);
            h.pancreas = e.pancreas * c;
            h.bowelWall = e.bowelWall * c;
            h.heartLeft = e.heartLeft * c;
            h.heartRight = e.heartRight * c;
            break;
        }
    }
    return h;
}

}  // namespace cbr::phantom_detail
