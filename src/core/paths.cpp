// Atomic file and folder outputs.
#include "core/paths.h"

#include <fstream>
#include <sstream>

#include <unistd.h>

#include "core/error.h"

namespace fs = std::filesystem;

namespace cbr {

void requireNewOutput(const fs::path& out, bool force) {
    std::error_code ec;
    if (fs::exists(out, ec) && !force) throw Error("output already exists; pass --force to replace it", out.string());
    const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
    if (!fs::is_directory(parent, ec)) throw Error("output folder does not exist", parent.string());
}

fs::path temporarySibling(const fs::path& path) {
    return path.parent_path() / (".tmp-" + std::to_string(::getpid()) + "-" + path.filename().string());
}

void commitTemporary(const fs::path& tmp, const fs::path& path) {
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) {
        fs::remove(tmp, ec);
        throw Error("cannot move the finished output into place", path.string());
    }
}

StagedFolder::StagedFolder(fs::path final, bool force) : final_(std::move(final)) {
    requireNewOutput(final_, force);
    staging_ = temporarySibling(final_);
    std::error_code ec;
    fs::remove_all(staging_, ec);
    if (!fs::create_directories(staging_, ec) || ec) throw Error("cannot create output folder", staging_.string());
}

StagedFolder::~StagedFolder() {
    if (committed_) return;
    std::error_code ec;
    fs::remove_all(staging_, ec);
}

void StagedFolder::commit() {
    std::error_code ec;
    fs::path old;
    if (fs::exists(final_, ec)) {
        old = temporarySibling(final_).string() + ".old";
        fs::rename(final_, old, ec);
        if (ec) throw Error("cannot replace the existing output", final_.string());
    }
    fs::rename(staging_, final_, ec);
    if (ec) {
        if (!old.empty()) fs::rename(old, final_, ec);
        throw Error("cannot move the finished output into place", final_.string());
    }
    committed_ = true;
    if (!old.empty()) fs::remove_all(old, ec);
}

std::string readTextFile(const fs::path& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) throw Error("file not found", path.string());
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error("cannot read the file", path.string());
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

void writeTextFileAtomically(const fs::path& path, const std::string& text, bool force) {
    requireNewOutput(path, force);
    const fs::path tmp = temporarySibling(path);
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        out << text;
        out.close();
        if (!out) {
            std::error_code ec;
            fs::remove(tmp, ec);
            throw Error("cannot write the file", path.string());
        }
    }
    commitTemporary(tmp, path);
}

}  // namespace cbr
