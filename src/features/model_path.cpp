// Model discovery: $CBRTF_MODEL_PATH, then ../shared/models beside the executable's
// ancestors, then beside the current directory.
#include "features/model_path.h"

#include <algorithm>
#include <cstdlib>
#include <sstream>

#include "core/error.h"

namespace fs = std::filesystem;

namespace cbr {

namespace {

std::vector<fs::path> environmentFolders() {
    std::vector<fs::path> out;
    const char* env = std::getenv("CBRTF_MODEL_PATH");
    if (!env) return out;
    std::stringstream list(env);
    for (std::string entry; std::getline(list, entry, ':');)
        if (!entry.empty()) out.emplace_back(entry);
    return out;
}

std::vector<fs::path> besideExecutable() {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    std::vector<fs::path> out;
    if (ec) return out;
    for (fs::path d = exe.parent_path(); d.has_relative_path(); d = d.parent_path())
        out.push_back(d.parent_path() / "shared" / "models");
    return out;
}

bool isFile(const fs::path& p) {
    std::error_code ec;
    return fs::is_regular_file(p, ec);
}

}  // namespace

std::vector<fs::path> modelSearchPath() {
    std::vector<fs::path> candidates = environmentFolders();
    for (const fs::path& p : besideExecutable()) candidates.push_back(p);
    std::error_code ec;
    const fs::path cwd = fs::current_path(ec);
    if (!ec) candidates.push_back(cwd.parent_path() / "shared" / "models");
    std::vector<fs::path> out;
    for (const fs::path& p : candidates)
        if (std::find(out.begin(), out.end(), p) == out.end()) out.push_back(p);
    return out;
}

fs::path findModel(const std::string& nameOrPath) {
    if (nameOrPath.empty()) throw Error("no model given");
    if (isFile(nameOrPath)) return nameOrPath;
    std::string searched = "'" + nameOrPath + "'";
    for (const fs::path& folder : modelSearchPath()) {
        const fs::path candidate = folder / nameOrPath;
        if (isFile(candidate)) return candidate;
        searched += ", " + folder.lexically_normal().string();
    }
    throw Error("model file not found; searched " + searched +
                    " (set CBRTF_MODEL_PATH to the folder holding it)",
                nameOrPath);
}

}  // namespace cbr
