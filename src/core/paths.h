// Output discipline: nothing is written in place. Files go to a temporary sibling and are
// renamed when complete; folders are built in a staging folder and renamed. An existing
// output is refused unless the caller forces it.
#pragma once

#include <filesystem>
#include <string>

namespace cbr {

// Throws Error unless `out` is absent, or `force` is set.
void requireNewOutput(const std::filesystem::path& out, bool force);

// ".tmp-<pid>-<name>" beside `path`, keeping the extension so format detection works.
std::filesystem::path temporarySibling(const std::filesystem::path& path);
// Renames `tmp` over `path` (atomic on one file system).
void commitTemporary(const std::filesystem::path& tmp, const std::filesystem::path& path);

// The whole file; throws Error naming the file when it is missing or unreadable.
std::string readTextFile(const std::filesystem::path& path);
// Atomic text output: requireNewOutput, a temporary sibling, commitTemporary.
void writeTextFileAtomically(const std::filesystem::path& path, const std::string& text, bool force);

// A folder output built under a staging name and moved into place by commit();
// destroyed uncommitted (an error, an exception), it removes what it wrote.
class StagedFolder {
public:
    StagedFolder(std::filesystem::path final, bool force);
    ~StagedFolder();
    StagedFolder(const StagedFolder&) = delete;
    StagedFolder& operator=(const StagedFolder&) = delete;

    const std::filesystem::path& path() const { return staging_; }
    void commit();

private:
    std::filesystem::path final_;
    std::filesystem::path staging_;
    bool committed_ = false;
};

}  // namespace cbr
