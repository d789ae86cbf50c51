// `cbrtf convert`: a volume (any readable format or a DICOM series folder) written as
// NIfTI, NRRD or MetaImage, in the patient frame or re-stored in another storage order
// (for checking that storage order changes nothing, and for tools that expect one).
#pragma once

#include <filesystem>
#include <string>

namespace cbr {

struct ConvertOptions {
    std::filesystem::path in, out;
    std::string order = "LPS";
    bool labels = false, force = false;
};
void runConvert(const ConvertOptions& o);

}  // namespace cbr
