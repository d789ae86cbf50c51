// `cbrtf serve`: the HTTP layer over ServerApi (server_api.h). It routes requests, limits
// their size and turns every failure into a JSON error; httplib stays in server.cpp.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace cbr {

class ServerApi;

// The payload limit: TFs and queries are small, so anything larger is refused with 413.
// Bodies sent chunked are held to it too.
inline constexpr std::size_t kMaxRequestBytes = 1 << 20;
inline constexpr int kServerWorkers = 64;        // requests served at once
inline constexpr int kReadTimeoutSeconds = 5;    // a client silent this long is dropped

class HttpServer {
public:
    // Binds `host`:`port` (0: any free port) and throws Error when that fails.
    HttpServer(ServerApi& api, const std::string& host, int port);
    ~HttpServer();
    HttpServer(const HttpServer&) = delete;
    HttpServer& operator=(const HttpServer&) = delete;

    int port() const;
    void run();   // serves on a thread pool until stop()
    void stop();  // from any thread

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

struct ServeOptions {
    std::filesystem::path kb;                 // with `data` empty too: the demo's
    std::vector<std::filesystem::path> data;
    std::filesystem::path demo = "demo";      // the demo's folder, made by runDemo when missing
    std::string host = "127.0.0.1";
    int port = 8080;
};

// Loads the KB, lists the volumes and serves the page and its API until the process ends.
// Without a KB and data folders it serves the demo's KB with its unseen query phantom
// first, then the KB's own phantoms; it runs the demo first when its KB is missing.
void runServe(const ServeOptions& o);

}  // namespace cbr
