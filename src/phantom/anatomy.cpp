// Building the patient's anatomy part by part (anatomy.h).
#include "phantom/anatomy.h"

#include "phantom/hollow_organs.h"
#include "phantom/vessels.h"

namespace cbr::phantom_detail {

std::vector<Vec3> samplePoints(Rng& rng, const Box& box, int count, int tries, const std::function<bool(Vec3)>& accept) {
    std::vector<Vec3> pts;
    for (int i = 0; i < tries && int(pts.size()) < count; ++i) {
        const double x = rng.range(box.lo.x, box.hi.x);
        const double y = rng.range(box.lo.y, box.hi.y);
        const double z = rng.range(box.lo.z, box.hi.z);
        if (accept({x, y, z})) pts.push_back({x, y, z});
    }
    return pts;
}

Anatomy buildAnatomy(const Patient& p) {
    Anatomy a(p);
    a.hu = drawTissueHu(p);
    a.torso = buildTorso(p);
    a.spine = buildSpine(p);
    a.diaphragm = buildDiaphragm(p);
    a.pelvis = buildPelvis(p);
    addVertebralProcesses(a);
    addRibs(a);
    addPelvicRami(a);
    a.bones.index(14);
    addMuscles(a);
    a.muscles.index(16);
    buildKidneys(a);
    buildSpleen(a);
    buildLiver(a);
    buildSmallOrgans(a);
    buildPancreas(a);
    a.solids.index(16);
    buildUpperGi(a);
    buildColon(a);
    a.viscera.index(16);
    buildMajorVessels(a);
    a.vessels.index(14);
    buildLiverVessels(a);
    a.vessels.index(14);
    buildLesions(a);
    buildLungVessels(a);
    a.lungVessels.index(12);
    buildSmallBowel(a);
    a.viscera.index(16);
    buildMesentery(a);
    a.mesentery.index(14);
    return a;
}

}  // namespace cbr::phantom_detail
