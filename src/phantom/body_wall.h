// Body wall: the fat/muscle interface ("frame") is an ellipse-like contour flattened at the
// back, changing along z; subcutaneous fat lies outside it, the muscle wall inside. Also the
// trunk muscles drawn as tubes (back muscles, psoas, quadratus lumborum). Owns the layers
// and those muscles; the skeleton and the organs are other files'. Internal to src/phantom/.
#pragma once

#include "core/vec3.h"
#include "phantom/patient.h"
#include "phantom/random_streams.h"

namespace cbr::phantom_detail {

struct Anatomy;

struct Torso {
    ZTable halfWidth, halfDepthFront, back, fatProfile;
    double fat = 20, muscularity = 1, skin = 2, groove = 6, ws = 1, hs = 1;
};

struct Layers {
    double depth = 0;    // mm inside the skin surface, measured radially
    double fatEnd = 0;   // depth where subcutaneous fat ends
    double wallEnd = 0;  // depth where the muscle wall ends and the body cavity starts
};

Torso buildTorso(const Patient& p);
double frameRadius(const Torso& t, const NoiseBank& nb, double ux, double uy, double z);
double fatThickness(const Torso& t, const NoiseBank& nb, double ux, double uy, double z);
double muscleThickness(const Torso& t, double ux, double uy, double z);
Layers torsoLayers(const Torso& t, const NoiseBank& nb, Vec3 q);
// Point on the frame contour at polar angle theta from the posterior midline, on side s.
Vec3 framePoint(const Torso& t, const NoiseBank& nb, double s, double theta, double z, double inset);

void addMuscles(Anatomy& a);

}  // namespace cbr::phantom_detail
