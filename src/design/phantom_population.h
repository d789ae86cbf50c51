// Writing a phantom population to disk: NIfTI pairs with a label-map JSON (the form of
// ../shared/data/realct/), or the 3D-IRCADb-01 layout; plus population.md, a per-SOI
// intensity summary (overall and per contrast phase, optionally beside real scans) with a
// three-slice preview PNG per patient. The output folder
// appears only when complete.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "phantom/phantom.h"

namespace cbr {

enum class PhantomLayout { Nifti, Ircadb };

struct PhantomPopulationOptions {
    int count = 20;
    std::uint64_t seed = 1;
    PhantomLayout layout = PhantomLayout::Nifti;
    bool force = false;
    bool progress = true;
    // Labelled real CTs (a folder or label-map JSON, as `kb build` takes) to calibrate
    // against: population.md then compares each real scan's per-SOI HU percentiles with
    // the population's in the scan's contrast phase.
    std::filesystem::path calibrateWith;
};

void writePhantomPopulation(const std::filesystem::path& out, const PhantomPopulationOptions& options);

// One patient in the 3D-IRCADb layout under `patientDir` (created): PATIENT_DICOM/,
// MASKS_DICOM/<structure>/ and MASKS_DICOM/skin/ (the body outline).
void writePhantomIrcadb(const PhantomCase& c, const std::filesystem::path& patientDir);

}  // namespace cbr
