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
inline constexpr std::size_t kMaxRequestBytes = 1 << 20;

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
    std::filesystem::path kb;
    std::vector<std::filesystem::path> data;
    std::string host = "127.0.0.1";
    int port = 8080;
};

// Loads the KB, lists the volumes and serves until the process ends.
void runServe(const ServeOptions& o);

}  // namespace cbr
