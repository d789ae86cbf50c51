// The skeleton: vertebral column (L5 up to T1, with the sacrum's position), pelvis (iliac
// wings as curved plates, acetabula and femoral heads), and the bones drawn as tubes
// (vertebral processes, ribs with costal cartilage, sternum, pelvic rami). Owns the bone
// shapes; their voxels are tissue_classifier.cpp's. Internal to src/phantom/.
#pragma once

#include <array>
#include <vector>

#include "core/vec3.h"
#include "phantom/patient.h"
#include "phantom/random_streams.h"

namespace cbr::phantom_detail {

struct Anatomy;

// Vertebral column.

struct Vertebra {
    double zLow = 0, zHigh = 0, nextLow = 0;  // body extent; the disc above ends at nextLow
    double archLow = 0, archHigh = 0;         // the neural arch hangs below the body
    bool thoracic = false;
    int number = 0;
};

struct Spine {
    std::vector<Vertebra> levels;  // L5 upwards
    ZTable x, y, rx, ry, canalRx, canalRy;
    double sacrumTop = 0, sacrumLength = 120;
    double cortex = 2.2;
    double front(double z) const { return y(z) - ry(z); }
    double canalY(double z) const { return y(z) + ry(z) + canalRy(z) - 1; }
};

Spine buildSpine(const Patient& p);

// Pelvis: iliac wings as curved plates, sacrum, acetabula and femoral heads.

struct IliacWing {
    double side = 1;
    ZTable cx, cy, ra, rb, psi0, psi1;
    double crestTop = 0, thin = 2.5, hs = 1;
};

struct Ball {
    Vec3 c;
    double r = 1;
};

struct Pelvis {
    std::array<IliacWing, 2> wings;
    std::array<Ball, 2> femoralHeads;
    double iliacusDepth = 16;
};

Pelvis buildPelvis(const Patient& p);

// Bones as tubes, drawn once the column, the body wall and the diaphragm are built.
void addVertebralProcesses(Anatomy& a);
void addRibs(Anatomy& a);
void addPelvicRami(Anatomy& a);

}  // namespace cbr::phantom_detail
