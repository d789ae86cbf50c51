// One frame for the cbrtf-vs-VTK comparison (bench/render_vs_vtk.sh).
//   render_frame write DIR [STEP]  the bench volume as DIR/volume.mhd + volume.raw (float32),
//                                  the LUT as DIR/tf.txt (hu r g b a per bin) and the view,
//                                  sample step (mm; default: the renderer's) and shading
//                                  material (RenderOptions' defaults) as DIR/camera.txt, for
//                                  bench/vtk_render.py
//   render_frame render DIR RUNS   reads DIR/volume.mhd and the step of DIR/camera.txt, renders
//                                  the frame RUNS times after a warm-up, unshaded, shaded and
//                                  shaded with smooth normals, writes DIR/cbrtf.png,
//                                  cbrtf_shaded.png and cbrtf_shaded_smooth.png and prints the
//                                  median wall-clock milliseconds with and without a prebuilt
//                                  RenderCache (unshaded), with it (shaded), the median CPU
//                                  time of all threads with it, and the cache's build time
//   render_frame once DIR KIND     one frame of KIND (unshaded, shaded, own or smooth: as in
//                                  `render`; rows: unshaded, the TF in every row of a 2D
//                                  LUT, render_bench's Dvr2DSameRows) with a prebuilt
//                                  RenderCache warmed by one frame, inside
//                                  renderOnce() and on one thread (callgrind's toggle counts
//                                  the thread that enters it), for instruction counts:
//                                  valgrind --tool=callgrind --toggle-collect='*renderOnce*'
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "render/raycaster.h"
#include "render_fixture.h"
#include "volume/volume_io.h"

using namespace cbr;
using namespace cbr::bench;
namespace fs = std::filesystem;

namespace {

constexpr int kSize = 512;

void writeFrameInputs(const fs::path& dir, double stepMm) {
    fs::create_directories(dir);
    const CtVolume ct = benchVolume({512, 512, 200});
    const Geometry& g = ct.geom;
    {
        std::ofstream raw(dir / "volume.raw", std::ios::binary);
        raw.write(reinterpret_cast<const char*>(ct.voxels.data()), std::streamsize(ct.voxels.size() * sizeof(float)));
        std::ofstream mhd(dir / "volume.mhd");
        mhd.precision(10);
        mhd << "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
               "CompressedData = False\nTransformMatrix = 1 0 0 0 1 0 0 0 1\n"
            << "Offset = " << g.origin.x << " " << g.origin.y << " " << g.origin.z << "\n"
            << "ElementSpacing = " << g.spacing.x << " " << g.spacing.y << " " << g.spacing.z << "\n"
            << "DimSize = " << g.dims[0] << " " << g.dims[1] << " " << g.dims[2] << "\n"
            << "ElementType = MET_FLOAT\nElementDataFile = volume.raw\n";
    }
    const TransferLut lut = tentLut(benchTents());
    std::ofstream tf(dir / "tf.txt");
    for (std::size_t b = 0; b < lut.rgba.size(); ++b) {
        const auto& e = lut.rgba[b];
        tf << lut.huMin + float(b) * lut.binWidth() << " " << e[0] << " " << e[1] << " " << e[2] << " " << e[3] << "\n";
    }
    tf << "# opacity per " << lut.referenceStepMm << " mm\n";
    const Camera c = makeCamera(g, benchCameraSpec(kSize));
    std::ofstream cam(dir / "camera.txt");
    cam.precision(10);
    cam << "width " << c.width << "\nheight " << c.height << "\nstep " << sampleStepMm(g, stepMm) << "\n"
        << "position " << c.eye.x << " " << c.eye.y << " " << c.eye.z << "\n"
        << "focal " << c.target.x << " " << c.target.y << " " << c.target.z << "\n"
        << "viewup " << c.up.x << " " << c.up.y << " " << c.up.z << "\n"
        << "parallel_scale " << 0.5 * c.height * c.pixelSize << "\n";
    const Material m;
    cam << "ambient " << m.ambient << "\ndiffuse " << m.diffuse << "\nspecular " << m.specular << "\nspecular_power "
        << m.specularPower << "\n";
}

double medianMs(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

double processCpuMs() { return 1000.0 * double(std::clock()) / CLOCKS_PER_SEC; }

// Wall-clock milliseconds of f(), and in `cpuMs` the CPU time all threads spent on it, which
// other jobs on a shared machine disturb less.
template <class F>
double timeMs(F&& f, double& cpuMs) {
    const double c0 = processCpuMs();
    const auto t0 = std::chrono::steady_clock::now();
    f();
    const double wall = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    cpuMs = processCpuMs() - c0;
    return wall;
}

double stepOf(const fs::path& cameraFile) {
    std::ifstream in(cameraFile);
    for (std::string key; in >> key;) {
        double value;
        in >> value;
        if (key == "step") return value;
        in.ignore(1 << 20, '\n');
    }
    throw std::runtime_error("no step in " + cameraFile.string());
}

void renderFrame(const fs::path& dir, int runs) {
    const CtVolume ct = readCtVolume(dir / "volume.mhd");
    const TransferLut lut = tentLut(benchTents());
    const Camera cam = makeCamera(ct.geom, benchCameraSpec(kSize));
    RenderOptions o;
    o.shading = false;
    o.stepMm = stepOf(dir / "camera.txt");
    RgbImage im = renderDvr(ct, lut, cam, o);  // warm-up
    std::vector<double> full;
    double cpu = 0;
    for (int r = 0; r < runs; ++r) full.push_back(timeMs([&] { im = renderDvr(ct, lut, cam, o); }, cpu));
    const RenderCache cache = buildRenderCache(ct);
    // Unshaded and shaded frames alternate, so that a change of load on the machine hits both.
    RenderOptions shaded = o, own = o, smooth = o;
    shaded.shading = own.shading = smooth.shading = true;
    own.coarseVoxelPixels = INFINITY;  // each voxel's own normal, not blended across coarse voxels
    smooth.smoothNormals = true;
    RgbImage lit = renderDvr(ct, cache, lut, cam, shaded);  // warm-up
    RgbImage ownLit = renderDvr(ct, cache, lut, cam, own);
    RgbImage smoothLit = renderDvr(ct, cache, lut, cam, smooth);
    std::vector<double> cached, cachedCpu, shadedMs, shadedCpu, ownMs, ownCpu, smoothMs, smoothCpu;
    for (int r = 0; r < runs; ++r) {
        cached.push_back(timeMs([&] { im = renderDvr(ct, cache, lut, cam, o); }, cpu));
        cachedCpu.push_back(cpu);
        shadedMs.push_back(timeMs([&] { lit = renderDvr(ct, cache, lut, cam, shaded); }, cpu));
        shadedCpu.push_back(cpu);
        ownMs.push_back(timeMs([&] { ownLit = renderDvr(ct, cache, lut, cam, own); }, cpu));
        ownCpu.push_back(cpu);
        smoothMs.push_back(timeMs([&] { smoothLit = renderDvr(ct, cache, lut, cam, smooth); }, cpu));
        smoothCpu.push_back(cpu);
    }
    double cacheCpu = 0;
    RenderCache rebuilt;
    const double cacheMs = timeMs([&] { rebuilt = buildRenderCache(ct); }, cacheCpu);
    writePng(im, dir / "cbrtf.png");
    writePng(lit, dir / "cbrtf_shaded.png");
    writePng(smoothLit, dir / "cbrtf_shaded_smooth.png");
    std::printf("full_ms %.2f\ncached_ms %.2f\ncached_cpu_ms %.2f\nshaded_ms %.2f\nshaded_cpu_ms %.2f\n"
                "own_ms %.2f\nown_cpu_ms %.2f\nsmooth_ms %.2f\nsmooth_cpu_ms %.2f\ncache_build_ms %.2f\n"
                "step_mm %.4f\nruns %d\n",
                medianMs(full), medianMs(cached), medianMs(cachedCpu), medianMs(shadedMs), medianMs(shadedCpu),
                medianMs(ownMs), medianMs(ownCpu), medianMs(smoothMs), medianMs(smoothCpu), cacheMs, o.stepMm, runs);
}

// Kept out of line so that callgrind can count this frame alone.
[[gnu::noinline]] RgbImage renderOnce(const CtVolume& ct, const RenderCache& cache, const TransferLut& lut,
                                      const Camera& cam, const RenderOptions& o) {
    return renderDvr(ct, cache, lut, cam, o);
}

void renderOneFrame(const fs::path& dir, const std::string& kind) {
    RenderOptions o;
    o.stepMm = stepOf(dir / "camera.txt");
    o.shading = kind != "unshaded" && kind != "rows";
    o.threads = 1;
    if (kind == "own") o.coarseVoxelPixels = INFINITY;
    if (kind == "smooth") o.smoothNormals = true;
    if (kind != "unshaded" && kind != "shaded" && kind != "own" && kind != "smooth" && kind != "rows")
        throw std::runtime_error("KIND must be unshaded, shaded, own, smooth or rows, not " + kind);
    const CtVolume ct = readCtVolume(dir / "volume.mhd");
    const RenderCache cache = buildRenderCache(ct);
    const TransferLut lut = kind == "rows" ? sameInEveryRow(tentLut(benchTents())) : tentLut(benchTents());
    const Camera cam = makeCamera(ct.geom, benchCameraSpec(kSize));
    renderDvr(ct, cache, lut, cam, o);  // the warm-up the timed frames have: the LUT's skip maps are cached
    const RgbImage im = renderOnce(ct, cache, lut, cam, o);
    writePng(im, dir / ("once_" + kind + ".png"));
}

}  // namespace

int main(int argc, char** argv) {
    const std::string mode = argc > 2 ? argv[1] : "";
    try {
        if (mode == "write" && (argc == 3 || argc == 4)) {
            writeFrameInputs(argv[2], argc == 4 ? std::stod(argv[3]) : 0);
            return 0;
        }
        if (mode == "once" && argc == 4) {
            renderOneFrame(argv[2], argv[3]);
            return 0;
        }
        if (mode == "render" && argc == 4) {
            renderFrame(argv[2], std::max(1, std::stoi(argv[3])));
            return 0;
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "render_frame: error: %s\n", e.what());
        return 1;
    }
    std::fprintf(stderr, "usage: render_frame write DIR [STEP_MM] | render DIR RUNS | once DIR KIND\n");
    return 2;
}
