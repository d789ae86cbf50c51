// Shared by the libFuzzer harnesses: the input as a file (for readers that take paths), and
// the rule that a cbr::Error is the expected answer to a bad input while anything else
// escaping (or a sanitizer report) is a bug.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"

namespace cbr::fuzz {

// One file per fuzzing process, rewritten for every input; `suffix` picks the format.
inline std::filesystem::path inputFile(const std::uint8_t* data, std::size_t size, const std::string& suffix) {
    static const std::filesystem::path dir = std::filesystem::temp_directory_path();
    const std::filesystem::path p = dir / ("cbrtf-fuzz-" + std::to_string(::getpid()) + suffix);
    std::ofstream(p, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), std::streamsize(size));
    return p;
}

template <class F>
void expectErrorsOnly(F&& f) {
    try {
        f();
    } catch (const Error&) {
    }
}

}  // namespace cbr::fuzz
