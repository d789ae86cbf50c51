// Front-to-back compositing of ray_march.h's samples into an RGB image.
#include "render/raycaster.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/parallel.h"

namespace cbr {
namespace {

constexpr int kTile = 16;  // square pixel tiles keep neighbouring rays on the same cache lines

// Headlight Phong terms; two-sided, since CT gradients point either way across a boundary.
constexpr float kAmbient = 0.25f, kDiffuse = 0.75f, kSpecular = 0.35f;
constexpr int kShininess = 20;

// Per LUT bin: colour times corrected opacity, and the transmittance 1 - opacity that a
// sample multiplies the ray's by.
std::vector<Float4> premultipliedTable(const TransferLut& lut, double stepMm) {
    std::vector<Float4> t(lut.rgba.size());
    for (std::size_t i = 0; i < t.size(); ++i) {
        const auto& e = lut.rgba[i];
        const float a = correctedOpacity(e[3], stepMm, lut.referenceStepMm);
        t[i] = Float4{e[0] * a, e[1] * a, e[2] * a, 1 - a};
    }
    return t;
}

struct Frame {
    const CtVolume* ct;
    VoxelSampler sampler;
    SkipMap skip;
    const Float4* table;
    BinIndex bin;
    const Camera* camera;
    double stepMm;
    float stopTransmittance;
    std::array<float, 3> background;
    RgbImage* image;
};

float powInt(float x, int n) {
    float r = 1;
    for (; n > 0; n >>= 1, x *= x)
        if (n & 1) r *= x;
    return r;
}

// |cos| between the gradient at index-space point p and the direction to the light, both
// taken into physical space; 1 where the field is flat and no normal exists.
float headlight(const VoxelSampler& s, Float4 halfInvSpacing, Float4 light, Float4 p) {
    const Float4 ex{1, 0, 0, 0}, ey{0, 1, 0, 0}, ez{0, 0, 1, 0};
    const Float4 g = Float4{s.at(p + ex) - s.at(p - ex), s.at(p + ey) - s.at(p - ey), s.at(p + ez) - s.at(p - ez), 0} *
                     halfInvSpacing;
    const float g2 = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
    if (g2 < 1e-6f) return 1;
    return std::abs(g[0] * light[0] + g[1] * light[1] + g[2] * light[2]) / std::sqrt(g2);
}

// One pixel's ray: its segment, the light direction and the compositing state; called on
// each sample as ray_march.h's visitor.
template <bool kShade>
struct PixelRay {
    const Frame* f = nullptr;
    RaySegment seg;
    Float4 light{0, 0, 0, 0};  // towards the eye, in index-axis components (the normal's frame)
    Float4 halfInvSpacing{0, 0, 0, 0};
    Float4 colour{0, 0, 0, 0};
    float t = 1;

    PixelRay() = default;
    PixelRay(const Frame& frame, int i, int j) : f(&frame) {
        const Geometry& g = frame.ct->geom;
        const Ray ray = pixelRay(*frame.camera, i + 0.5, j + 0.5);
        seg = raySegment(g, ray, frame.stepMm);
        for (int a = 0; a < 3; ++a) light[a] = float(-dot(ray.direction, g.axisDirection(a)));
        halfInvSpacing = Float4{float(0.5 / g.spacing.x), float(0.5 / g.spacing.y), float(0.5 / g.spacing.z), 0};
    }
    bool operator()(float hu, Float4 p) {
        // Only the colour lanes of `colour` are used: its fourth gathers terms of no meaning.
        const Float4 e = f->table[f->bin(hu)];
        if constexpr (kShade) {
            if (e[3] == 1) return true;
            const float c = headlight(f->sampler, halfInvSpacing, light, p);
            const float lit = kAmbient + kDiffuse * c, spec = kSpecular * powInt(c, kShininess) * (1 - e[3]);
            colour += t * (e * lit + spec);
        } else {  // branch-free: a clear sample adds exactly 0 and keeps t
            colour += t * e;
        }
        t *= e[3];
        return t > f->stopTransmittance;
    }
    // Four unshaded samples, as four calls would composite them, without a branch per
    // sample: once the ray is opaque enough, the rest count as clear.
    bool four(float hu0, float hu1, float hu2, float hu3)
        requires(!kShade)
    {
        const Float4 clear{0, 0, 0, 1}, stop = Float4{0, 0, 0, 0} + f->stopTransmittance;
        Float4 c = colour, tt = Float4{0, 0, 0, 0} + t;
        for (float hu : {hu0, hu1, hu2, hu3}) {
            const Float4 e = tt > stop ? f->table[f->bin(hu)] : clear;
            c += tt * e;
            tt *= __builtin_shufflevector(e, e, 3, 3, 3, 3);
        }
        colour = c;
        t = tt[0];
        return t > f->stopTransmittance;
    }
    void write(int i, int j) const {
        std::uint8_t* px = f->image->pixel(i, j);
        for (int c = 0; c < 3; ++c)
            px[c] = std::uint8_t(std::min(255.f, std::round(255 * colour[c] + t * f->background[c])));
    }
};

// Rays are marched kRays at a time, neighbours along a row taking turns (see marchRays); a
// group cut short by the image edge leaves its last rays empty.
template <bool kShade>
void renderTile(const Frame& f, int tx, int ty) {
    constexpr int kRays = 8;
    const int x1 = std::min(tx + kTile, f.image->width);
    for (int j = ty; j < std::min(ty + kTile, f.image->height); ++j)
        for (int i = tx; i < x1; i += kRays) {
            const int n = std::min(kRays, x1 - i);
            std::array<PixelRay<kShade>, kRays> pixels;
            std::array<RayMarch, kRays> marches;
            for (int r = 0; r < n; ++r) {
                pixels[r] = PixelRay<kShade>(f, i + r, j);
                marches[r] = RayMarch(pixels[r].seg);
            }
            marchRays(f.sampler, f.skip, marches, pixels);
            for (int r = 0; r < n; ++r) pixels[r].write(i + r, j);
        }
}

void checkOptions(const RenderOptions& o, const Camera& camera) {
    if (!std::isfinite(o.earlyTermination) || !(o.earlyTermination > 0 && o.earlyTermination <= 1))
        throw Error("early termination threshold must be in (0, 1]", "earlyTermination");
    if (camera.width < 16 || camera.width > 4096 || camera.height < 16 || camera.height > 4096)
        throw Error("image size must be 16..4096 pixels", "camera");
}

}  // namespace

RgbImage renderDvr(const CtVolume& ct, const BrickMap& bricks, const TransferLut& lut, const Camera& camera,
                   const RenderOptions& options) {
    checkLut(lut, "lut");
    checkOptions(options, camera);
    if (bricks.dims != ct.geom.dims) throw Error("the brick map was built for another volume", "bricks");
    const double step = sampleStepMm(ct.geom, options.stepMm);
    const std::vector<Float4> table = premultipliedTable(lut, step);
    std::vector<std::uint8_t> distance, subOccupied;
    if (options.emptySpaceSkipping) {
        std::vector<std::uint8_t> active(table.size());
        const Float4 clear{0, 0, 0, 1};
        for (std::size_t i = 0; i < table.size(); ++i) {
            const Int4 same = table[i] == clear;
            active[i] = !(same[0] && same[1] && same[2] && same[3]);
        }
        if (bricks.subLo.size() == 8 * bricks.lo.size()) {
            subOccupied = subBrickOccupancy(bricks, lut, active);
            distance = brickDistance(bricks, subOccupied);  // any nonzero mask counts as occupied
        } else {
            distance = brickDistance(bricks, brickOccupancy(bricks, lut, active));
        }
    }
    RgbImage image(camera.width, camera.height, options.background);
    const Frame f{&ct,
                  VoxelSampler(ct),
                  SkipMap{options.emptySpaceSkipping ? distance.data() : nullptr, bricks.count, bricks.dims,
                          subOccupied.empty() ? nullptr : subOccupied.data()},
                  table.data(),
                  BinIndex(lut),
                  &camera,
                  step,
                  float(1 - options.earlyTermination),
                  {float(options.background[0]), float(options.background[1]), float(options.background[2])},
                  &image};
    const int tilesX = (camera.width + kTile - 1) / kTile, tilesY = (camera.height + kTile - 1) / kTile;
    parallelFor(std::size_t(tilesX) * tilesY, options.threads, [&](std::size_t tile) {
        const int tx = int(tile % tilesX) * kTile, ty = int(tile / tilesX) * kTile;
        if (options.shading)
            renderTile<true>(f, tx, ty);
        else
            renderTile<false>(f, tx, ty);
    });
    return image;
}

RgbImage renderDvr(const CtVolume& ct, const TransferLut& lut, const Camera& camera, const RenderOptions& options) {
    checkLut(lut, "lut");
    checkOptions(options, camera);
    if (options.emptySpaceSkipping) return renderDvr(ct, buildBrickMap(ct, options.threads), lut, camera, options);
    BrickMap none;
    none.dims = ct.geom.dims;
    return renderDvr(ct, none, lut, camera, options);
}

}  // namespace cbr
