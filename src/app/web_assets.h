// The web page's files, embedded into the binary at build time (cmake/embed_web.cmake).
#pragma once

#include <span>
#include <string_view>

namespace cbr {

struct WebAsset {
    std::string_view path;         // "/index.html", "/app.js", ...
    std::string_view contentType;
    std::string_view body;
};

std::span<const WebAsset> webAssets();

}  // namespace cbr
