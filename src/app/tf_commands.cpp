// `cbrtf render` (a DVR PNG of a volume with a TF), `cbrtf tf optimise` (visibility tuning
// of any TF), `cbrtf tf export` (Slicer / ParaView files) and `cbrtf tf presets` (the
// presets of a Slicer presets file).
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

#include <CLI/CLI.hpp>

#include "app/cli_args.h"
#include "app/commands.h"
#include "core/error.h"
#include "core/paths.h"
#include "core/progress.h"
#include "design/tf_design.h"
#include "design/tf_legend.h"
#include "design/view.h"
#include "render/png_image.h"
#include "render/raycaster.h"
#include "tf/targets.h"
#include "tf/tf_exchange.h"
#include "tf/tf_json.h"
#include "volume/volume_io.h"

namespace fs = std::filesystem;

namespace cbr {
namespace {

struct RenderCommandOptions {
    fs::path volume, tf, out;
    std::string tfFormat;
    CameraSpec camera;
    RenderOptions render;
    int size = 512;
    bool perspective = false, noShading = false, noJitter = false, noLegend = false, nearestNormals = false, force = false;
    bool directionGiven = false;  // --azimuth, --elevation or --roll given
};

void runRender(const RenderCommandOptions& o) {
    requireNewOutput(o.out, o.force);
    const std::optional<TfFormat> format =
        o.tfFormat.empty() ? std::nullopt : std::optional<TfFormat>(parseTfFormat(o.tfFormat));
    RenderOptions render = o.render;
    const ImportedTf imported = importTransferFunctionAndLighting(o.tf, format);
    const TransferFunction& tf = imported.tf;
    if (const auto& l = imported.shading) {  // a Slicer preset renders with its own lighting
        render.material = {l->ambient, l->diffuse, l->specular, l->specularPower};
        render.shading = l->shade;
    }
    const CtVolume ct = readCtVolume(o.volume);
    CameraSpec spec = o.camera;
    spec.width = spec.height = o.size;
    spec.projection = o.perspective ? Projection::perspective : Projection::orthographic;
    render.shading = render.shading && !o.noShading;
    render.jitter = !o.noJitter;
    // A still: a one-off frame would spend on building a NormalMap what interpolating the
    // gradient costs, so it takes the smoother normals unless asked for the web app's.
    render.smoothNormals = !o.nearestNormals;
    Camera camera;
    try {
        camera = bodyCamera(ct, spec, !o.directionGiven);
    } catch (const Error& e) {
        throw forCli(e, o.volume.string());
    }
    RgbImage image = renderDvr(ct, toLut(tf), camera, render);
    if (!o.noLegend) drawTfLegend(image, tf);
    writePng(image, o.out);
}

struct TfOptimiseOptions {
    fs::path volume, tf, out;
    std::string targets;
    bool force = false;
};

void runTfOptimise(const TfOptimiseOptions& o) {
    requireNewOutput(o.out, o.force);
    const TransferFunction tf = importTransferFunction(o.tf);
    const std::vector<double> targets = parseTargets(o.targets, tf);
    const CtVolume ct = readCtVolume(o.volume);
    const OptimiseResult r = optimiseForView(ct, tf, targets);
    writeTransferFunctionJson(r.tf, o.out, o.force);
    for (std::size_t m = 0; m < tf.components.size(); ++m)
        std::cout << "  " << tf.components[m].name << ": opacity " << apexOpacities(tf)[m] << " -> " << apexOpacities(r.tf)[m]
                  << ", visibility " << percent(r.initialShares[m]) << " -> " << percent(r.shares[m]) << " (target "
                  << percent(r.targets[m]) << ")\n";
    std::cout << "residual " << r.initialResidual << " -> " << r.residual << " after " << r.evaluations
              << " visibility passes (" << r.stopReason << ")\n";
    printTargetOutcomes(std::cout, r);
    std::cout << "TF written to " << o.out.string() << "\n";
}

// One line a preset: name, Slicer's effective range, lighting.
void runTfPresets(const fs::path& file) {
    for (const SlicerVolumeProperty& p : readSlicerPresets(file)) {
        std::cout << p.tf.name << "  effective range ";
        if (p.effectiveRange)
            std::cout << (*p.effectiveRange)[0] << " .. " << (*p.effectiveRange)[1];
        else
            std::cout << "unset";
        const SlicerShading& s = p.shading;
        std::cout << "  shade " << (s.shade ? "on" : "off") << " ambient " << s.ambient << " diffuse " << s.diffuse
                  << " specular " << s.specular << " power " << s.specularPower << "\n";
    }
}

struct TfExportOptions {
    fs::path tf, out;
    std::string format;  // slicer-vp, slicer-vp-json, paraview, paraview-2d, cbrtf; empty: from the file name
    fs::path volume;     // paraview-2d only: the volume the 2D TF is made for
    std::string array = ParaViewVolume{}.array;
    bool force = false;
};

// What ParaView maps a 2D TF over and how it samples it (tf_exchange.h, "ParaView 2D").
ParaViewVolume paraViewVolumeOf(const CtVolume& ct, const std::string& array) {
    const auto [lo, hi] = std::minmax_element(ct.voxels.begin(), ct.voxels.end());
    const Vec3& s = ct.geom.spacing;
    return {array, *lo, *hi, (s.x + s.y + s.z) / 3, paraViewSampleDistance({s.x, s.y, s.z}, ct.geom.dims)};
}

void runTfExport(const TfExportOptions& o) {
    const TfFormat format = o.format.empty() ? tfFormatForPath(o.out) : parseTfFormat(o.format);
    if ((format == TfFormat::paraview2d) != !o.volume.empty())
        throw Error(o.volume.empty() ? "the paraview-2d format is made for one volume: give it with --volume"
                                     : "--volume is for the paraview-2d format only",
                    "--volume");
    const TransferFunction tf = importTransferFunction(o.tf);
    if (format == TfFormat::paraview2d) {
        requireNewOutput(o.out, o.force);  // before reading the volume
        exportParaView2d(tf, paraViewVolumeOf(readCtVolume(o.volume), o.array), o.out, o.force);
        return;
    }
    if (const auto warning = exportTransferFunction(tf, o.out, format, o.force))
        warn(*warning + " (" + o.out.string() + ")");
}

constexpr const char* kTfHelp =
    "TF file: cbrtf JSON, Slicer .vp / .vp.json, a Slicer presets file as presets.xml#NAME, or ParaView JSON";

}  // namespace

void addTfCommands(CLI::App& app) {
    auto rc = std::make_shared<RenderCommandOptions>();
    auto* render = app.add_subcommand("render", "render a volume with a transfer function (DVR) to PNG");
    render->add_option("--volume", rc->volume, "the CT")->required();
    render->add_option("--tf", rc->tf, kTfHelp)->required();
    render->add_option("--tf-format", rc->tfFormat,
                       "cbrtf, slicer-vp, slicer-vp-json, slicer-presets or paraview (default: detected; paraview-2d "
                       "states are written only)");
    render->add_option("--azimuth", rc->camera.azimuthDeg,
                       "degrees about the superior axis (90: from the patient's left; default: the body's default "
                       "view, anterior or, for a thin slab, from below)")
        ->capture_default_str();
    render->add_option("--elevation", rc->camera.elevationDeg, "degrees, -90..90 (90: from above the head)")->capture_default_str();
    render->add_option("--roll", rc->camera.rollDeg, "degrees about the viewing direction")->capture_default_str();
    render->add_option("--zoom", rc->camera.zoom, "1: the body just fits")->capture_default_str();
    render->add_option("--size", rc->size, "image width and height in pixels (16..4096)")->capture_default_str();
    render->add_option("--step", rc->render.stepMm, "sample step in mm (0: half the smallest spacing)")->capture_default_str();
    render->add_flag("--perspective", rc->perspective, "perspective instead of orthographic projection");
    render->add_flag("--no-shading", rc->noShading, "no gradient (Phong) shading");
    render->add_flag("--no-legend", rc->noLegend, "no colour legend in the corner");
    render->add_flag("--no-jitter", rc->noJitter, "start every ray on the same sample planes (shows wood-grain banding)");
    render->add_flag("--nearest-normals", rc->nearestNormals,
                     "shade with each voxel's precomputed normal, as the web app's frames do, instead of the gradient "
                     "interpolated at each sample");
    render->add_option("--coarse-voxel-pixels", rc->render.coarseVoxelPixels,
                       "with --nearest-normals: blend the shading of neighbouring voxels along each axis whose voxels "
                       "span more than this many pixels (inf: never, each voxel's own)")
        ->check([](const std::string& text) -> std::string {
            double v = 0;
            return CLI::detail::lexical_cast(text, v) && v > 0 ? "" : "must be a number > 0 or inf, not " + text;
        })
        ->capture_default_str();
    render->add_option("--out", rc->out, "PNG to write")->required();
    render->add_flag("--force", rc->force, "replace an existing PNG");
    render->callback([rc, render] {
        rc->directionGiven = render->count("--azimuth") + render->count("--elevation") + render->count("--roll") > 0;
        runRender(*rc);
    });

    auto* tf = app.add_subcommand("tf", "transfer-function files");
    tf->require_subcommand(1);
    auto te = std::make_shared<TfExportOptions>();
    auto* exportCmd = tf->add_subcommand(
        "export", "convert a TF to 3D Slicer (.vp, .vp.json), ParaView JSON or a ParaView 2D TF state (.pvsm)");
    exportCmd->add_option("--tf", te->tf, kTfHelp)->required();
    exportCmd->add_option("--out", te->out, "file to write")->required();
    exportCmd->add_option("--format", te->format,
                          "slicer-vp, slicer-vp-json, paraview, paraview-2d or cbrtf (default: from --out's name; "
                          ".pvsm is paraview-2d)");
    exportCmd->add_option("--volume", te->volume,
                          "paraview-2d: the volume ParaView will render (the file is made for its range of "
                          "values, spacing and size)");
    exportCmd->add_option("--array", te->array, "paraview-2d: the name ParaView gives the volume's array")
        ->capture_default_str();
    exportCmd->add_flag("--force", te->force, "replace an existing file");
    exportCmd->callback([te] { runTfExport(*te); });
    auto to = std::make_shared<TfOptimiseOptions>();
    auto* optimise = tf->add_subcommand("optimise", "tune a TF's apex opacities to visibility targets (anterior view)");
    optimise->add_option("--volume", to->volume, "the CT")->required();
    optimise->add_option("--tf", to->tf, kTfHelp)->required();
    optimise->add_option("--target", to->targets, "e.g. bone=0.7,lung=0.3 (default: uniform)");
    optimise->add_option("--out", to->out, "TF JSON to write")->required();
    optimise->add_flag("--force", to->force, "replace an existing file");
    optimise->callback([to] { runTfOptimise(*to); });
    auto presetsFile = std::make_shared<fs::path>();
    auto* presets = tf->add_subcommand("presets", "list the presets of a 3D Slicer presets file (presets.xml)");
    presets->add_option("file", *presetsFile, "the presets file")->required();
    presets->callback([presetsFile] { runTfPresets(*presetsFile); });
}

}  // namespace cbr
