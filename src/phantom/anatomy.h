// The whole patient: every built part of the anatomy in one struct, the helpers the builders
// share, and buildAnatomy, which builds the parts in their order. Owns that order; each part
// is its own file's, and classifying voxels is tissue_classifier.h's. Internal to
// src/phantom/.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "core/vec3.h"
#include "phantom/body_wall.h"
#include "phantom/intensities.h"
#include "phantom/organs.h"
#include "phantom/patient.h"
#include "phantom/random_streams.h"
#include "phantom/shapes.h"
#include "phantom/skeleton.h"

namespace cbr::phantom_detail {

// Kinds of tubes, per tube set.
enum BoneKind : std::uint8_t { kBoneTube, kCartilageTube };
enum VesselKind : std::uint8_t { kVesselPlain, kVesselInLiver };
enum ViscusKind : std::uint8_t { kViscusStomach, kViscusLoop };
enum Content : std::uint8_t { kContentFluid, kContentStool };
enum MuscleKind : std::uint8_t { kMuscleBack, kMuscleTrunk };

struct Anatomy {
    Patient patient;
    NoiseBank noise;
    TissueHu hu;
    Torso torso;
    Spine spine;
    Diaphragm diaphragm;
    Pelvis pelvis;
    TubeSet bones{2}, muscles{2}, vessels{6}, viscera{2}, solids{4}, lungVessels{2};
    TubeSet mesentery{1};                   // small vessels drawn only where there is fat
    std::vector<Vec3> smaPath, smvPath;     // roots of the mesenteric vessels
    Vec3 hepaticArteryEnd;                  // where the hepatic artery enters the liver
    std::array<Kidney, 2> kidneys;  // right, left
    Spleen spleen;
    Liver liver;
    Heart heart;
    Organ gallbladder, bladder;

    explicit Anatomy(const Patient& p) : patient(p), noise(p.seed) {}
};

// Builders. Positions are given for a standard adult and scaled by the patient's width (x, y)
// and height (z) scales, then jittered.

struct Scale {
    double ws, hs;
    Vec3 operator()(double x, double y, double z) const { return {x * ws, y * ws, z * hs}; }
};

// Random points where `accept` holds, drawn from a box.
std::vector<Vec3> samplePoints(Rng& rng, const Box& box, int count, int tries, const std::function<bool(Vec3)>& accept);

Anatomy buildAnatomy(const Patient& p);

}  // namespace cbr::phantom_detail
