// Building and extending a KB from labelled inputs. A build writes `<out>.partial`, one
// transaction per volume, and renames it over `<out>` only when complete: a build killed
// part-way leaves any previous KB untouched, and running it again resumes the partial file.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "kb/kb_store.h"
#include "rays/ray_types.h"
#include "volume/soi.h"

namespace cbr {

struct KbBuildOptions {
    SoiVocabulary vocab = SoiVocabulary::defaults();
    RayParams params;
    bool force = false;     // replace an existing KB
    bool progress = true;
};

struct KbBuildReport {
    int added = 0, skipped = 0;  // skipped: already present (resume, or `kb add` of a known volume)
};

std::filesystem::path partialPath(const std::filesystem::path& out);

KbBuildReport buildKb(const std::vector<std::filesystem::path>& inputs, const std::filesystem::path& out,
                      const KbBuildOptions& options);
KbBuildReport addToKb(const std::vector<std::filesystem::path>& inputs, const std::filesystem::path& kb, bool progress);

}  // namespace cbr
