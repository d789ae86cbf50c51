// SHA-256 of a file, so an extractor id names the exact model weights (the shared models
// README lists each file's sha256 to compare with). Reads only; owns no other I/O.
#pragma once

#include <filesystem>
#include <string>

namespace cbr {

// Lower-case hex digest; throws Error naming the file when it cannot be read.
std::string sha256File(const std::filesystem::path& path);
// The same for bytes in memory.
std::string sha256(const std::string& bytes);

}  // namespace cbr
