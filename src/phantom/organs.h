// Solid organs and the diaphragm: kidneys, spleen, liver with its lesions, heart,
// gallbladder, bladder, pancreas, and the two domes and central tendon of the diaphragm
// (the thorax lies above it). Owns their shapes; vessels, gut and voxels are vessels.h,
// hollow_organs.h and tissue_classifier.h's. Internal to src/phantom/.
#pragma once

#include <cstdint>
#include <vector>

#include "core/vec3.h"
#include "phantom/det_math.h"
#include "phantom/patient.h"
#include "phantom/shapes.h"
#include "phantom/structure_table.h"

namespace cbr::phantom_detail {

struct Anatomy;

// Diaphragm: two domes (right higher) and a lower central tendon; the thorax is above it.

struct Dome {
    double x, y, z, ax, ayFront, ayBack, drop;
    double height(double qx, double qy) const {
        const double dx = (qx - x) / ax, dy = (qy - y) / (qy < y ? ayFront : ayBack);
        const double r2 = dx * dx + dy * dy;
        return z - drop * (r2 + 0.8 * r2 * r2);
    }
};

struct Diaphragm {
    Dome right, left, central;
    double floor = 150, thickness = 4.5;
    double height(double x, double y) const {
        const double d = smax(smax(right.height(x, y), left.height(x, y), 25), central.height(x, y), 20);
        return smax(d, floor, 18);
    }
};

Diaphragm buildDiaphragm(const Patient& p);

// Solid organs.

struct Kidney {
    Orient o;        // ex towards the hilum, ez towards the upper pole
    Vec3 r;          // semi-axes: transverse, antero-posterior, long
    double cortex = 6;
    Box box;
    std::uint8_t structure = kLeftKidney;
    Vec3 hilum() const { return o.world({r.x * 0.85, 0, -0.05 * r.z}); }
};

struct Spleen {
    Ellipsoid body, notch;
    Box box;
};

struct Lesion {
    Vec3 c;
    double r = 10, hu = 40, rimHu = 0;
};

struct Liver {
    std::vector<Ellipsoid> lobes;
    Box box;
    double coarseAmp = 12;
    std::vector<Lesion> lesions;
};

struct Heart {
    Ellipsoid body;
    Vec3 septumNormal;
    Box box;
};

struct Organ {
    Ellipsoid shape;
    Box box;
    bool present = true;
};

void buildKidneys(Anatomy& a);
void buildSpleen(Anatomy& a);
void buildLiver(Anatomy& a);
// Gallbladder, bladder and heart.
void buildSmallOrgans(Anatomy& a);
void buildPancreas(Anatomy& a);
// Liver lesions, placed inside the built liver.
void buildLesions(Anatomy& a);

}  // namespace cbr::phantom_detail
