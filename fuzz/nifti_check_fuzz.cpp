// The NIfTI header check and data pass (volume/nifti_check.h) on arbitrary bytes, as .nii and
// as .nii.gz (gzip-wrapped inputs reach the decompressor).
#include "fuzz_support.h"
#include "volume/nifti_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    cbr::fuzz::expectErrorsOnly([&] { cbr::checkNiftiFile(cbr::fuzz::inputFile(data, size, ".nii")); });
    return 0;
}
