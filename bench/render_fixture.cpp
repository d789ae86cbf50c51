// Bench data: the resampled phantom, the tent TF and the view.
#include "render_fixture.h"

#include <algorithm>
#include <cmath>

#include "core/parallel.h"
#include "phantom/phantom.h"
#include "render/ray_march.h"

namespace cbr::bench {

CtVolume benchVolume(std::array<int, 3> dims) {
    const CtVolume src = generatePhantom(1, 0).ct;
    Geometry g = src.geom;
    for (int a = 0; a < 3; ++a) g.spacing[a] = src.geom.spacing[a] * (src.geom.dims[a] - 1) / (dims[a] - 1);
    g.dims = dims;
    CtVolume out(g);
    const VoxelSampler sample(src);
    parallelFor(std::size_t(dims[2]), 0, [&](std::size_t k) {
        for (int j = 0; j < dims[1]; ++j)
            for (int i = 0; i < dims[0]; ++i) {
                const Vec3 idx = src.geom.physicalToIndex(g.indexToPhysical({double(i), double(j), double(k)}));
                out.at(i, j, int(k)) = sample.at(Float4{float(idx.x), float(idx.y), float(idx.z), 0});
            }
    });
    return out;
}

std::vector<BenchTent> benchTents(float apexScale) {
    return {{-950, -850, -700, 0.05f * apexScale, {0.55f, 0.75f, 0.95f}},
            {40, 85, 130, 0.3f * apexScale, {0.85f, 0.35f, 0.25f}},
            {150, 250, 350, 0.3f * apexScale, {0.95f, 0.15f, 0.15f}},
            {300, 700, 1500, 0.3f * apexScale, {0.95f, 0.92f, 0.85f}}};
}

TransferFunction tentTf(const std::vector<BenchTent>& tents) {
    const char* names[] = {"lung", "liver", "contrast", "bone"};
    TransferFunction tf;
    for (std::size_t m = 0; m < tents.size(); ++m) {
        const BenchTent& t = tents[m];
        tf.components.push_back(tentComponent(m < 4 ? names[m] : "tent " + std::to_string(m), {t.rgb[0], t.rgb[1], t.rgb[2]},
                                              t.lo, t.mean, t.hi, t.apex));
    }
    return tf;
}

TransferLut tentLut(const std::vector<BenchTent>& tents) { return toLut(tentTf(tents)); }

TransferLut sameInEveryRow(const TransferLut& flat) {
    TransferLut lut = flat;
    lut.gradientRows = kLutGradientRows;
    lut.rgba.clear();
    lut.component.clear();
    for (std::size_t r = 0; r < lut.gradientRows; ++r) {
        lut.rgba.insert(lut.rgba.end(), flat.rgba.begin(), flat.rgba.end());
        lut.component.insert(lut.component.end(), flat.component.begin(), flat.component.end());
    }
    return lut;
}

CameraSpec benchCameraSpec(int size) {
    CameraSpec s;
    s.width = s.height = size;
    // Zoom 1 fits the volume's projection with a 3% margin; this drops the margin, so the
    // larger of its width and height fills the image exactly (the frame of earlier runs).
    s.zoom = 1.03;
    return s;
}

}  // namespace cbr::bench
