// `cbrtf phantom` (a population of labelled phantom CTs) and `cbrtf convert` (a volume, any
// readable format or a DICOM series folder, written as NIfTI, NRRD or MetaImage in the
// patient frame or re-stored in another storage order, for checking that storage order
// changes nothing and for tools that expect one).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "core/error.h"
#include "core/paths.h"
#include "design/phantom_population.h"
#include "volume/patient_frame.h"
#include "volume/volume_io.h"

namespace fs = std::filesystem;

namespace cbr {
namespace {

struct ConvertOptions {
    fs::path in, out;
    std::string order = "LPS";
    bool labels = false, force = false;
};

void runConvert(const ConvertOptions& o) {
    requireNewOutput(o.out, o.force);
    const bool keep = o.order == "LPS" || o.order == "lps";  // the patient frame as read, oblique or not
    if (o.labels) {
        const LabelVolume v = readLabelVolume(o.in);
        writeVolume(keep ? v : storedAs(v, o.order, "order"), o.out);
    } else {
        const CtVolume read = readCtVolume(o.in);
        const CtVolume v = keep ? read : storedAs(read, o.order, "order");
        // int16 where it loses nothing (CT in HU), float32 otherwise.
        const bool integral = std::all_of(v.voxels.begin(), v.voxels.end(),
                                          [](float x) { return x == std::round(x) && x >= -32768 && x <= 32767; });
        writeVolume(v, o.out, integral ? CtPixel::Int16 : CtPixel::Float32);
    }
    std::cout << "wrote " << o.out.string() << " stored " << o.order << "\n";
}

struct PhantomCommandOptions {
    PhantomPopulationOptions population;
    std::string layout = "nifti";
    fs::path out;
    bool quiet = false;
};

}  // namespace

void addDataCommands(CLI::App& app) {
    auto ph = std::make_shared<PhantomCommandOptions>();
    auto* phantom = app.add_subcommand("phantom", "write a population of labelled phantom CTs");
    phantom->add_option("--count", ph->population.count, "number of patients")->capture_default_str();
    phantom->add_option("--seed", ph->population.seed, "population seed")->capture_default_str();
    phantom->add_option("--out", ph->out, "output folder (must not exist)")->required();
    phantom->add_option("--layout", ph->layout, "nifti or ircadb")->check(CLI::IsMember({"nifti", "ircadb"}))->capture_default_str();
    phantom->add_flag("--force", ph->population.force, "replace an existing output folder");
    phantom->add_flag("--quiet", ph->quiet, "no progress output");
    phantom->add_option("--calibrate-with", ph->population.calibrateWith,
                        "labelled real CTs (folder or label-map JSON): compare their HU with the population's, per phase, "
                        "in population.md");
    phantom->callback([ph] {
        PhantomPopulationOptions o = ph->population;
        o.layout = ph->layout == "ircadb" ? PhantomLayout::Ircadb : PhantomLayout::Nifti;
        o.progress = !ph->quiet;
        writePhantomPopulation(ph->out, o);
    });

    auto cv = std::make_shared<ConvertOptions>();
    auto* convert = app.add_subcommand("convert", "write a volume (any format, or a DICOM folder) as NIfTI, NRRD or MetaImage");
    convert->add_option("--in", cv->in, "input volume file or DICOM series folder")->required();
    convert->add_option("--out", cv->out, "output file (.nii.gz, .nrrd, .mha)")->required();
    convert->add_option("--order", cv->order, "storage order of the output, e.g. LPS (the patient frame), RAS, PIL")->capture_default_str();
    convert->add_flag("--labels", cv->labels, "the input is a label map (integer values 0..255)");
    convert->add_flag("--force", cv->force, "replace an existing output file");
    convert->callback([cv] { runConvert(*cv); });
}

}  // namespace cbr
