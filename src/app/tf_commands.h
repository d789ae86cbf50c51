// The TF commands of the CLI: `query` (line -> SOIs, labels, initial and optimised TF),
// `render` (a DVR PNG of a volume with a TF), `tf optimise` (visibility tuning of a given
// TF) and `tf export` (Slicer / ParaView files).
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "render/camera.h"
#include "render/raycaster.h"

namespace cbr {

struct QueryCommandOptions {
    std::filesystem::path kb, volume, out, report;
    std::string from, to, method = "fused", extractor, targets;
    bool optimise = true, extend = false, force = false;
};
void runQueryCommand(const QueryCommandOptions& o);

struct RenderCommandOptions {
    std::filesystem::path volume, tf, out;
    std::optional<std::string> tfFormat;
    CameraSpec camera;
    RenderOptions render;
    bool force = false;
};
void runRenderCommand(const RenderCommandOptions& o);

struct TfOptimiseOptions {
    std::filesystem::path volume, tf, out;
    std::string targets;
    CameraSpec view{Projection::orthographic, 0, 0, 0, 1, 30, 256, 256};
    bool force = false;
};
// Tunes the apex opacities of any TF (cbrtf, Slicer or ParaView file) for a view.
void runTfOptimise(const TfOptimiseOptions& o);

struct TfExportOptions {
    std::filesystem::path tf, out;
    std::string format;  // slicer-vp, slicer-vp-json, paraview, cbrtf; empty: from the file name
    bool force = false;
};
void runTfExport(const TfExportOptions& o);

}  // namespace cbr
