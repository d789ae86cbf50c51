// Front-to-back compositing of ray_march.h's samples into an RGB image.
#include "render/raycaster.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "core/cpu_clones.h"
#include "core/error.h"
#include "core/parallel.h"
#include "render/normal_map.h"

namespace cbr {
namespace {

constexpr int kTile = 16;  // square pixel tiles keep neighbouring rays on the same cache lines

// |cos|^specularPower tabulated over |cos| in [0, 1] and read with linear interpolation: a
// pow() per shaded sample would cost as much as the rest of its shading.
constexpr int kSpecularBins = 1024;

std::vector<float> specularTable(double power) {
    std::vector<float> t(kSpecularBins + 2);  // one past |cos| = 1, read with weight 0
    for (int i = 0; i <= kSpecularBins; ++i) t[std::size_t(i)] = float(std::pow(double(i) / kSpecularBins, power));
    t[kSpecularBins + 1] = 1;
    return t;
}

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

using Bytes16 = std::uint8_t __attribute__((vector_size(16)));

// a > b ? a : b per lane, in one instruction where the compiler would not find it.
inline Float4 maxLanes(Float4 a, Float4 b) {
#if defined(__x86_64__)
    return Float4(_mm_max_ps(__m128(a), __m128(b)));
#else
    return a > b ? a : b;
#endif
}

// Headlight shading: the Phong factors of samples from their gradients. Gradient and light
// are taken into physical space (index components over the spacing; the index axes are
// orthonormal there); where the field is flat and no normal exists, |cos| is 1.
struct Shader {
    float ambient = 0, diffuse = 0, specular = 0;
    const float* powTable = nullptr;
    Float4 invSpacing{0, 0, 0, 0};

    // (ambient + diffuse |cos|, specular |cos|^power) of four samples, from their gradients
    // (index components) and the light direction, all lanes at once.
    void terms(const std::array<Float4, 4>& g, Float4 light, Float4& lit, Float4& spec) const {
        const Float4 x = Float4{g[0][0], g[1][0], g[2][0], g[3][0]} * invSpacing[0];
        const Float4 y = Float4{g[0][1], g[1][1], g[2][1], g[3][1]} * invSpacing[1];
        const Float4 z = Float4{g[0][2], g[1][2], g[2][2], g[3][2]} * invSpacing[2];
        const Float4 g2 = x * x + y * y + z * z, gl = x * light[0] + y * light[1] + z * light[2];
        const Float4 zero{0, 0, 0, 0}, one{1, 1, 1, 1}, flat = zero + 1e-6f;
        const Float4 absGl = gl < zero ? -gl : gl;
        Float4 c = absGl / sqrt4(g2 < flat ? one : g2);
        c = g2 < flat ? one : c;
        c = c < one ? c : one;
        const Float4 at = c * float(kSpecularBins);
        const Int4 i = __builtin_convertvector(at, Int4);
        const Float4 frac = at - __builtin_convertvector(i, Float4);
        const Float4 p0{powTable[i[0]], powTable[i[1]], powTable[i[2]], powTable[i[3]]};
        const Float4 p1{powTable[i[0] + 1], powTable[i[1] + 1], powTable[i[2] + 1], powTable[i[3] + 1]};
        lit = ambient + diffuse * c;
        spec = specular * (p0 + frac * (p1 - p0));
    }
    static Float4 sqrt4(Float4 v) {
#if defined(__x86_64__)
        return Float4(_mm_sqrt_ps(__m128(v)));
#else
        return Float4{std::sqrt(v[0]), std::sqrt(v[1]), std::sqrt(v[2]), std::sqrt(v[3])};
#endif
    }
};

// Per normal code (NormalMap), (ambient + diffuse |cos|, specular |cos|^power) under a
// light along `light` (axis-frame components), in 16-bit fixed point of `scale` so that the
// table (256 KiB) stays in the core's cache beside the volume; a flat voxel, like every
// unused code, gets |cos| = 1, as Shader::terms gives a sample without a gradient. Both
// terms of a code share one word (diffuse part low), so four samples' terms are four loads.
struct ShadeTable {
    std::vector<std::uint32_t> terms;
    std::array<float, 2> scale{0, 0};
};
ShadeTable shadeTable(const Material& m, const std::vector<float>& powTable, Vec3 light) {
    light = light * (1 / norm(light));
    ShadeTable t;
    t.scale = {float((m.ambient + m.diffuse) / 65535), float(m.specular / 65535)};
    auto terms = [&](double c) {
        c = std::clamp(c, 0.0, 1.0);
        const double at = c * kSpecularBins;
        const int i = std::min(int(at), kSpecularBins);
        const double p = powTable[std::size_t(i)] + (at - i) * (powTable[std::size_t(i) + 1] - powTable[std::size_t(i)]);
        const double lit = m.ambient + m.diffuse > 0 ? (m.ambient + m.diffuse * c) / (m.ambient + m.diffuse) : 0;
        return std::uint32_t(std::lround(65535 * lit)) | std::uint32_t(std::lround(65535 * p)) << 16;
    };
    t.terms.assign(std::size_t(kFlatNormal) + 1, terms(1));
    for (int code = 0; code < kNormalCodes; ++code)
        t.terms[std::size_t(code)] = terms(std::abs(dot(decodeNormal(std::uint16_t(code)), light)));
    return t;
}

// The shading terms of samples from the normal map, in ShadeTable's fixed point scaled back:
// a sample takes its nearest voxel's terms, except along the axes where voxels are coarse on
// screen, where it blends those of the voxels either side. A nearest voxel's normal holds
// over the whole voxel, so at a few pixels a voxel its shading steps from voxel to voxel in
// terraces. The blend weights each voxel by its trilinear weight times its gradient's
// magnitude, as interpolating the gradients themselves would: a voxel at the faint edge of a
// boundary has a direction of little meaning, which equal weights would let darken the
// boundary in lines. Blending terms (not normals) keeps the cost per corner to three loads:
// the voxel's code and level, and the code's entry in the frame's table.
struct NormalTerms {
    const std::uint16_t* codes = nullptr;  // the NormalMap's
    const std::uint8_t* levels = nullptr;  // its gradient levels, where an axis blends
    const ShadeTable* table = nullptr;
    int blended = 0;                       // how many axes blend
    std::array<int, 3> axis{0, 0, 0};      // which, the first `blended`
    bool slicesOnly = false;               // only z blends: the usual case, slices coarser than rows
    // per axis, the stride to the upper voxel where it snaps to the nearest (0 where it
    // blends), in every lane: one operand, not a load and a broadcast per use
    std::array<UInt4, 3> snap{};
    std::array<unsigned, 8> corner{};       // per blended corner (bit j: upper along axis[j]), its offset from the lower one

    // The terms of four samples in cells with lower-corner voxel indices `offset` and
    // fractions (fx, fy, fz): lane for lane, the same arithmetic for one sample as for four.
    void four(UInt4 offset, Float4 fx, Float4 fy, Float4 fz, Float4& lit, Float4& spec) const {
        const Float4 half{0.5f, 0.5f, 0.5f, 0.5f}, one{1, 1, 1, 1};
        if (slicesOnly) {  // two voxels a slice apart, the axes fixed so that nothing goes through memory
            const UInt4 base = offset + (UInt4(fx >= half) & snap[0]) + (UInt4(fy >= half) & snap[1]);
            UInt4 s0, s1;
            Bytes16 l0{}, l1{};  // each level in the low byte of its lane: an insert from memory
            for (int k = 0; k < 4; ++k) {  // each lane's index taken out of its register once
                const std::size_t v0 = base[k], v1 = v0 + corner[1];
                s0[k] = table->terms[codes[v0]];
                s1[k] = table->terms[codes[v1]];
                l0[4 * k] = levels[v0];
                l1[4 * k] = levels[v1];
            }
            const Float4 w0 = (one - fz) * weights(Int4(l0)), w1 = fz * weights(Int4(l1));
            const Float4 inverse = one / (w0 + w1);
            lit = (w0 * __builtin_convertvector(Int4(s0 & 0xFFFF), Float4) +
                   w1 * __builtin_convertvector(Int4(s1 & 0xFFFF), Float4)) * inverse * table->scale[0];
            spec = (w0 * __builtin_convertvector(Int4(s0 >> 16), Float4) +
                    w1 * __builtin_convertvector(Int4(s1 >> 16), Float4)) * inverse * table->scale[1];
            return;
        }
        const UInt4 base = offset + (UInt4(fx >= half) & snap[0]) + (UInt4(fy >= half) & snap[1]) +
                           (UInt4(fz >= half) & snap[2]);
        if (blended == 0) {
            const UInt4 s = gather(base);
            lit = __builtin_convertvector(Int4(s & 0xFFFF), Float4) * table->scale[0];
            spec = __builtin_convertvector(Int4(s >> 16), Float4) * table->scale[1];
            return;
        }
        const std::array<Float4, 3> f{fx, fy, fz};
        Float4 sumWeight{0, 0, 0, 0}, sumLit{0, 0, 0, 0}, sumSpec{0, 0, 0, 0};
        for (int c = 0; c < 1 << blended; ++c) {
            const UInt4 voxel = base + corner[std::size_t(c)];
            Int4 l;
            for (int k = 0; k < 4; ++k) l[k] = levels[voxel[k]];
            Float4 w = weights(l);
            for (int j = 0; j < blended; ++j) {
                const Float4 fa = f[std::size_t(axis[std::size_t(j)])];
                w *= (c >> j & 1) ? fa : one - fa;
            }
            const UInt4 s = gather(voxel);
            sumWeight += w;
            sumLit += w * __builtin_convertvector(Int4(s & 0xFFFF), Float4);
            sumSpec += w * __builtin_convertvector(Int4(s >> 16), Float4);
        }
        lit = sumLit / sumWeight * table->scale[0];
        spec = sumSpec / sumWeight * table->scale[1];
    }
    // The blend's weight of gradient levels l: their magnitudes up to a common factor, which
    // the blend divides out (levelGradient: level l stands for a magnitude in proportion to
    // l^2), computed in the lanes rather than looked up per voxel. A flat voxel (level 0)
    // weighs what buildNormalMap's flat 1e-3 HU/mm would, so that a cell of flat voxels
    // still has weights.
    static Float4 weights(Int4 l) {
        static constexpr float kFlat = float(1e-3 / levelGradient(1));
        const Float4 x = __builtin_convertvector(l, Float4);
        return maxLanes(x * x, Float4{kFlat, kFlat, kFlat, kFlat});
    }
    UInt4 gather(UInt4 voxel) const {
        UInt4 s;
        for (int k = 0; k < 4; ++k) s[k] = table->terms[codes[voxel[k]]];
        return s;
    }
};

// Which axes blend their terms (NormalTerms) for this view of `volume`: those whose voxels
// span more than `coarsePixels` pixels (at the view's centre for a perspective camera).
NormalTerms normalTerms(const Geometry& volume, const Camera& camera, double coarsePixels, const NormalMap* map,
                        const ShadeTable* table) {
    NormalTerms n{map ? map->code.get() : nullptr, map ? map->level.get() : nullptr, table};
    const double pixelMm = camera.projection == Projection::orthographic
                               ? camera.pixelSize
                               : camera.pixelSize * norm(camera.target - camera.eye);
    const std::array<unsigned, 3> stride{1, unsigned(volume.dims[0]), unsigned(volume.dims[0]) * unsigned(volume.dims[1])};
    for (int a = 0; a < 3; ++a) {
        if (volume.spacing[a] > coarsePixels * pixelMm)
            n.axis[std::size_t(n.blended++)] = a;
        else
            n.snap[std::size_t(a)] = UInt4{0, 0, 0, 0} + stride[std::size_t(a)];
    }
    for (int c = 0; c < 1 << n.blended; ++c)
        for (int j = 0; j < n.blended; ++j)
            if (c >> j & 1) n.corner[std::size_t(c)] += stride[std::size_t(n.axis[std::size_t(j)])];
    n.slicesOnly = n.blended == 1 && n.axis[0] == 2;
    return n;
}

// How a frame shades its samples: not at all, from the normal map (NormalTerms), or from
// gradients interpolated per sample (smooth normals). A compile-time choice, so that each
// kind's inner loop computes only what it reads.
enum class Shading { none, normalMap, smooth };

struct Frame {
    const CtVolume* ct;
    VoxelSampler sampler;
    SkipMap skip;
    const Float4* table;
    BinIndex bin;
    GradientRows rows;  // a 2D LUT's rows; levels null for a 1D one
    Shader shader;
    NormalTerms normals;
    Shading shading;
    const Camera* camera;
    PixelSegments segments;
    float stopTransmittance;
    std::array<float, 3> background;
    RgbImage* image;
};

// Whether every lane of comparison result m is true.
inline bool allLanes(Int4 m) {
#if defined(__x86_64__)
    return _mm_movemask_ps(_mm_castsi128_ps(__m128i(m))) == 0xF;
#else
    return m[0] && m[1] && m[2] && m[3];
#endif
}

// One pixel's ray: its segment, the light direction and the compositing state; called on
// each sample as ray_march.h's visitor. kGradient: the LUT has gradient rows.
template <Shading kShading, bool kGradient>
struct PixelRay {
    static constexpr bool kShade = kShading != Shading::none;
    const Frame* f = nullptr;
    RaySegment seg;
    Float4 light{0, 0, 0, 0};  // towards the eye, in index-axis components (the normal's frame); smooth normals only
    Float4 colour{0, 0, 0, 0};
    float t = 1;

    PixelRay() = default;
    PixelRay(const Frame& frame, int i, int j) : f(&frame) {
        const Geometry& g = frame.ct->geom;
        seg = frame.segments(i, j);
        if constexpr (kShading == Shading::smooth) {
            const Ray ray = pixelRay(*frame.camera, i + 0.5, j + 0.5);
            for (int a = 0; a < 3; ++a) light[a] = float(-dot(ray.direction, g.axisDirection(a)));
        }
    }
    bool operator()(float hu, Float4 p) {
        // Only the colour lanes of `colour` are used: its fourth gathers terms of no meaning.
        // The sample's cell, where its gradient row or its normal-map shading is read.
        Float4 fr{0, 0, 0, 0};
        const Int4 c = kGradient || kShading == Shading::normalMap ? f->sampler.cell(p, fr) : Int4{0, 0, 0, 0};
        int b = f->bin(hu);
        if constexpr (kGradient) b += int(f->rows(f->sampler.nearestVoxel(c, fr)));
        const Float4 e = f->table[b];
        if constexpr (kShade) {
            if (e[3] == 1) return true;
            Float4 lit, spec;
            if constexpr (kShading == Shading::normalMap) {
                const Float4 zero{0, 0, 0, 0};
                f->normals.four(UInt4{0, 0, 0, 0} + unsigned(f->sampler.offset(c)), zero + fr[0], zero + fr[1],
                                zero + fr[2], lit, spec);
            } else {
                const Float4 g = f->sampler.gradient(p);
                f->shader.terms({g, g, g, g}, light, lit, spec);
            }
            colour = shaded(colour, e, t * lit[0], t * spec[0] * (1 - e[3]));
        } else {  // branch-free: a clear sample adds exactly 0 and keeps t
            colour += t * e;
        }
        t *= e[3];
        return t > f->stopTransmittance;
    }
    // A shaded sample's colour added at weight w (the transmittance before it): its colour
    // lit by wLit = w * lit and a specular highlight wSpec = w * spec * opacity, the sums in
    // the same order for one sample and for four.
    static Float4 shaded(Float4 c, Float4 e, float wLit, float wSpec) { return c + e * wLit + wSpec; }
    // Four samples with entries e, as four calls would composite them, without a branch per
    // sample: the transmittance before each is a product of the ones before, and a sample
    // counts while that is above the stop threshold (as it falls, the counted ones are a
    // prefix), so the decision is taken off the chain of multiplications that links the
    // samples. `lit` and `spec` are the samples' shading terms
    // (1 and 0 unshaded).
    bool composite(const std::array<Float4, 4>& e, Float4 lit, Float4 spec) {
        const float t1 = t * e[0][3], t2 = t1 * e[1][3], t3 = t2 * e[2][3], t4 = t3 * e[3][3];
        const Float4 before{t, t1, t2, t3}, zero{0, 0, 0, 0};
        const Int4 counts = before > zero + f->stopTransmittance;
        const Float4 w = counts ? before : zero;
        Float4 c = colour;
        if constexpr (kShade) {
            const Float4 wl = w * lit, ws = w * spec * (1 - transmittances(e));
            for (int k = 0; k < 4; ++k) c = shaded(c, e[k], wl[k], ws[k]);
        } else {
            for (int k = 0; k < 4; ++k) c += w[k] * e[k];
        }
        colour = c;
        t = counts[3] ? t4 : counts[2] ? t3 : counts[1] ? t2 : t1;  // counts[0]: the ray is live
        return t > f->stopTransmittance;
    }
    // Three shuffles, where building the vector lane by lane took ten instructions.
    static Float4 transmittances(const std::array<Float4, 4>& e) {
        const Float4 t01 = __builtin_shufflevector(e[0], e[1], 3, 7, 3, 7), t23 = __builtin_shufflevector(e[2], e[3], 3, 7, 3, 7);
        return __builtin_shufflevector(t01, t23, 0, 1, 4, 5);
    }
    // The entries of four samples; with gradient rows, those of their nearest voxels' rows.
    std::array<Float4, 4> entries(Float4 hu, const UInt4& nearest) const {
        Int4 b = f->bin.four(hu);
        if constexpr (kGradient)
            for (int k = 0; k < 4; ++k) b[k] += int(f->rows(nearest[k]));
        return {f->table[b[0]], f->table[b[1]], f->table[b[2]], f->table[b[3]]};
    }
    bool four(Float4 hu)
        requires(!kShade && !kGradient)
    {
        const std::array<Float4, 4> e = entries(hu, UInt4{});
        return composite(e, Float4{1, 1, 1, 1}, Float4{0, 0, 0, 0});
    }
    bool four(Float4 hu, const FourCells& at)
        requires(!kShade && kGradient)
    {
        const std::array<Float4, 4> e = entries(hu, f->sampler.nearestVoxels(at));
        return composite(e, Float4{1, 1, 1, 1}, Float4{0, 0, 0, 0});
    }
    // Shaded: four clear samples (most of empty and unclassified tissue) change nothing;
    // otherwise all four are shaded, a clear one adding exactly 0.
    bool four(Float4 hu, const FourCells& at)
        requires kShade
    {
        const std::array<Float4, 4> e = entries(hu, kGradient ? f->sampler.nearestVoxels(at) : UInt4{});
        if (allLanes(transmittances(e) == Float4{1, 1, 1, 1})) return true;
        Float4 lit, spec;
        if constexpr (kShading == Shading::normalMap) {
            f->normals.four(at.offset, at.fx, at.fy, at.fz, lit, spec);
        } else {
            std::array<Float4, 4> g;
            VoxelSampler::CellDifferences d = f->sampler.differences(at.cell(0));
            g[0] = f->sampler.gradient(d, at.cell(0), at.fraction(0));
            for (int k = 1; k < 4; ++k) {
                if (at.offset[k] != at.offset[k - 1]) d = f->sampler.differences(at.cell(k));
                g[k] = f->sampler.gradient(d, at.cell(k), at.fraction(k));
            }
            f->shader.terms(g, light, lit, spec);
        }
        return composite(e, lit, spec);
    }
    void write(int i, int j) const {
        std::uint8_t* px = f->image->pixel(i, j);
        for (int c = 0; c < 3; ++c)
            px[c] = std::uint8_t(std::min(255.f, std::round(255 * colour[c] + t * f->background[c])));
    }
};

// Rays are marched kRays at a time, neighbours along a row taking turns (see marchRays); a
// group cut short by the image edge leaves its last rays empty.
template <Shading kShading, bool kGradient>
void renderTile(const Frame& f, int tx, int ty) {
    constexpr int kRays = 8;
    const int x1 = std::min(tx + kTile, f.image->width);
    for (int j = ty; j < std::min(ty + kTile, f.image->height); ++j)
        for (int i = tx; i < x1; i += kRays) {
            const int n = std::min(kRays, x1 - i);
            std::array<PixelRay<kShading, kGradient>, kRays> pixels;
            std::array<RayMarch, kRays> marches;
            for (int r = 0; r < n; ++r) {
                pixels[r] = PixelRay<kShading, kGradient>(f, i + r, j);
                marches[r] = RayMarch(pixels[r].seg, f.sampler);
            }
            marchRays(f.sampler, f.skip, marches, pixels);
            for (int r = 0; r < n; ++r) pixels[r].write(i + r, j);
        }
}

// A tile of each kind of shading, cloned per CPU (core/cpu_clones.h). One function per kind:
// flattened into one, the kinds' loops cost each other registers (the unshaded one ran 9%
// more instructions so).
CBRTF_CPU_CLONES void unshadedTile(const Frame& f, int tx, int ty, bool gradient) {
    gradient ? renderTile<Shading::none, true>(f, tx, ty) : renderTile<Shading::none, false>(f, tx, ty);
}
CBRTF_CPU_CLONES void normalMapTile(const Frame& f, int tx, int ty, bool gradient) {
    gradient ? renderTile<Shading::normalMap, true>(f, tx, ty) : renderTile<Shading::normalMap, false>(f, tx, ty);
}
CBRTF_CPU_CLONES void smoothTile(const Frame& f, int tx, int ty, bool gradient) {
    gradient ? renderTile<Shading::smooth, true>(f, tx, ty) : renderTile<Shading::smooth, false>(f, tx, ty);
}

void renderTileOf(const Frame& f, int tx, int ty) {
    const bool gradient = f.rows.levels != nullptr;
    switch (f.shading) {
        case Shading::none: return unshadedTile(f, tx, ty, gradient);
        case Shading::normalMap: return normalMapTile(f, tx, ty, gradient);
        case Shading::smooth: return smoothTile(f, tx, ty, gradient);
    }
}

// Whether a frame reads the volume's NormalMap: to shade from its normals, or for a 2D LUT's
// gradient levels (else it needs none).
bool usesNormalMap(const RenderOptions& o, const TransferLut& lut) {
    return (o.shading && !o.smoothNormals) || lut.gradientRows > 1;
}

void checkOptions(const RenderOptions& o, const Camera& camera) {
    if (!std::isfinite(o.earlyTermination) || !(o.earlyTermination > 0 && o.earlyTermination <= 1))
        throw Error("early termination threshold must be in (0, 1]", "earlyTermination");
    const Material& m = o.material;
    for (const auto& [value, name] : {std::pair{m.ambient, "material.ambient"}, std::pair{m.diffuse, "material.diffuse"},
                                      std::pair{m.specular, "material.specular"}})
        if (!std::isfinite(value) || !(value >= 0)) throw Error("must be a finite number >= 0", name);
    if (!std::isfinite(m.specularPower) || !(m.specularPower >= 1))
        throw Error("must be a finite number >= 1", "material.specularPower");
    if (!(o.coarseVoxelPixels > 0)) throw Error("must be a number > 0 (infinity: never blend)", "coarseVoxelPixels");
    if (camera.width < 16 || camera.width > 4096 || camera.height < 16 || camera.height > 4096)
        throw Error("image size must be 16..4096 pixels", "camera");
}

// The maps that let rays skip what `active` (one flag per LUT bin) leaves clear.
SkipMaps skipMapsOf(const BrickMap& bricks, const TransferLut& lut, const std::vector<std::uint8_t>& active) {
    SkipMaps s;
    if (bricks.subLo.size() == 8 * bricks.lo.size()) {
        s.subOccupied = subBrickOccupancy(bricks, lut, active);
        s.distance = brickDistance(bricks, s.subOccupied);  // any nonzero mask counts as occupied
    } else {
        s.distance = brickDistance(bricks, brickOccupancy(bricks, lut, active));
    }
    return s;
}

// The frame, with skipping over `bricks` (built for ct), its maps from `memo` where given,
// and shading and a 2D LUT's gradient levels from `normals` (built for ct; unused by a 1D
// LUT with smooth normals or without shading).
RgbImage render(const CtVolume& ct, const BrickMap& bricks, const NormalMap& normals, SkipMapMemo* memo,
                const TransferLut& lut, const Camera& camera, const RenderOptions& options) {
    const double step = sampleStepMm(ct.geom, options.stepMm);
    const std::vector<Float4> table = premultipliedTable(lut, step);
    std::shared_ptr<const SkipMaps> skips;
    if (options.emptySpaceSkipping) {
        std::vector<std::uint8_t> active(table.size());
        const Float4 clear{0, 0, 0, 1};
        for (std::size_t i = 0; i < table.size(); ++i) {
            const Int4 same = table[i] == clear;
            active[i] = !(same[0] && same[1] && same[2] && same[3]);
        }
        const auto make = [&] { return skipMapsOf(bricks, lut, active); };
        skips = memo ? memo->get(lut, active, make) : std::make_shared<const SkipMaps>(make());
    }
    RgbImage image(camera.width, camera.height, options.background);
    const Material& m = options.material;
    const std::vector<float> powTable = options.shading ? specularTable(m.specularPower) : std::vector<float>{};
    const Geometry& g = ct.geom;
    const bool nearest = options.shading && !options.smoothNormals;
    // A headlight along the view axis for every pixel (for a perspective camera, rays off its
    // centre see it a little obliquely; smooth normals use each ray's own direction).
    const ShadeTable shade =
        nearest ? shadeTable(m, powTable,
                             Vec3{dot(camera.forward, g.axisDirection(0)), dot(camera.forward, g.axisDirection(1)),
                                  dot(camera.forward, g.axisDirection(2))})
                : ShadeTable{};
    const Frame f{&ct,
                  VoxelSampler(ct),
                  SkipMap{skips ? skips->distance.data() : nullptr, bricks.count, bricks.dims,
                          !skips || skips->subOccupied.empty() ? nullptr : skips->subOccupied.data()},
                  table.data(),
                  BinIndex(lut),
                  GradientRows(lut, normals.level.get()),
                  Shader{float(m.ambient), float(m.diffuse), float(m.specular), powTable.data(),
                         Float4{float(1 / g.spacing.x), float(1 / g.spacing.y), float(1 / g.spacing.z), 0}},
                  normalTerms(g, camera, options.coarseVoxelPixels, nearest ? &normals : nullptr, &shade),
                  !options.shading ? Shading::none : nearest ? Shading::normalMap : Shading::smooth,
                  &camera,
                  PixelSegments(g, camera, step, options.jitter),
                  float(1 - options.earlyTermination),
                  {float(options.background[0]), float(options.background[1]), float(options.background[2])},
                  &image};
    const int tilesX = (camera.width + kTile - 1) / kTile, tilesY = (camera.height + kTile - 1) / kTile;
    parallelFor(std::size_t(tilesX) * tilesY, options.threads, [&](std::size_t tile) {
        renderTileOf(f, int(tile % tilesX) * kTile, int(tile / tilesX) * kTile);
    });
    return image;
}

}  // namespace

RenderCache buildRenderCache(const CtVolume& ct, unsigned threads) {
    return {buildBrickMap(ct, threads), buildNormalMap(ct, threads)};
}

RgbImage renderDvr(const CtVolume& ct, const RenderCache& cache, const TransferLut& lut, const Camera& camera,
                   const RenderOptions& options) {
    checkLut(lut, "lut");
    checkOptions(options, camera);
    if (cache.bricks.dims != ct.geom.dims || cache.normals.dims != ct.geom.dims)
        throw Error("the render cache was built for another volume", "cache");
    return render(ct, cache.bricks, cache.normals, cache.skips.get(), lut, camera, options);
}

RgbImage renderDvr(const CtVolume& ct, const TransferLut& lut, const Camera& camera, const RenderOptions& options) {
    checkLut(lut, "lut");
    checkOptions(options, camera);
    BrickMap bricks;
    bricks.dims = ct.geom.dims;
    if (options.emptySpaceSkipping) bricks = buildBrickMap(ct, options.threads);
    NormalMap normals;
    if (usesNormalMap(options, lut)) normals = buildNormalMap(ct, options.threads);
    return render(ct, bricks, normals, nullptr, lut, camera, options);
}

}  // namespace cbr
