// The convert command.
#include "app/volume_commands.h"

#include <algorithm>
#include <cmath>
#include <iostream>

#include "core/error.h"
#include "core/paths.h"
#include "volume/patient_frame.h"
#include "volume/volume_io.h"

namespace cbr {

void runConvert(const ConvertOptions& o) {
    requireNewOutput(o.out, o.force);
    const bool keep = o.order == "LPS" || o.order == "lps";  // the patient frame as read, oblique or not
    if (o.labels) {
        const LabelVolume v = readLabelVolume(o.in);
        writeVolume(keep ? v : storedAs(v, o.order, "--order"), o.out);
    } else {
        const CtVolume read = readCtVolume(o.in);
        const CtVolume v = keep ? read : storedAs(read, o.order, "--order");
        // int16 where it loses nothing (CT in HU), float32 otherwise.
        const bool integral = std::all_of(v.voxels.begin(), v.voxels.end(),
                                          [](float x) { return x == std::round(x) && x >= -32768 && x <= 32767; });
        writeVolume(v, o.out, integral ? CtPixel::Int16 : CtPixel::Float32);
    }
    std::cout << "wrote " << o.out.string() << " stored " << o.order << "\n";
}

}  // namespace cbr
