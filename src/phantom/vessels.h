// Vessels as networks of tapered tubes: aorta and its branches, vena cava with the iliac and
// renal veins, portal system, vessel trees grown into the liver and the lungs, and the
// mesenteric vessels in the fat. Owns the vessel tubes; the organs they serve are other
// files'. Internal to src/phantom/.
#pragma once

namespace cbr::phantom_detail {

struct Anatomy;

// Aorta with its branches, vena cava with the iliac and renal veins.
void buildMajorVessels(Anatomy& a);
// Portal vein, and the portal, hepatic artery and hepatic vein trees inside the liver.
void buildLiverVessels(Anatomy& a);
void buildLungVessels(Anatomy& a);
// Jejunal and ileal arteries and veins fan out from the superior mesenteric vessels through
// the mesenteric fat towards the bowel loops.
void buildMesentery(Anatomy& a);

}  // namespace cbr::phantom_detail
