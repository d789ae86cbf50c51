// Routes of `cbrtf serve` onto ServerApi; the only file that sees httplib.
#include "app/server.h"

#include <iostream>

#include <CLI/CLI.hpp>
#include <httplib.h>

#include "app/commands.h"
#include "app/server_api.h"
#include "app/web_assets.h"
#include "core/error.h"
#include "core/progress.h"
#include "design/demo.h"
#include "kb/kb_store.h"

namespace cbr {

namespace {

void send(httplib::Response& res, const ApiResponse& r) {
    res.status = r.status;
    for (const auto& [name, value] : r.headers) res.set_header(name, value);
    res.set_content(r.body, r.contentType);
}

// A POST route whose body goes through a receiver that keeps no more than kMaxRequestBytes:
// httplib checks its payload limit against Content-Length only, so a chunked body would get
// past it. Past the limit the rest is read and dropped, up to kDrainBytes, so the client gets
// its 413 instead of a reset connection; a longer body is cut off.
constexpr std::size_t kDrainBytes = 8 * kMaxRequestBytes;

template <class Endpoint>
void postJson(httplib::Server& s, const std::string& path, Endpoint endpoint) {
    s.Post(path, [endpoint](const httplib::Request& req, httplib::Response& res, const httplib::ContentReader& read) {
        std::string body;
        std::size_t received = 0;
        const bool whole = read([&](const char* data, std::size_t n) {
            received += n;
            if (received <= kMaxRequestBytes) body.append(data, n);
            return received <= kDrainBytes;
        });
        const bool tooLarge =
            received > kMaxRequestBytes || req.get_header_value<std::uint64_t>("Content-Length") > kMaxRequestBytes;
        send(res, tooLarge ? errorResponse(413, "request body too large")
                  : whole  ? endpoint(body)
                           : errorResponse(400, "the request body could not be read"));
    });
}

}  // namespace

struct HttpServer::Impl {
    httplib::Server server;
    int port = 0;
};

HttpServer::HttpServer(ServerApi& api, const std::string& host, int port) : impl_(std::make_unique<Impl>()) {
    httplib::Server& s = impl_->server;
    s.set_payload_max_length(kMaxRequestBytes);
    // A client that trickles its request holds a worker until the read timeout; enough
    // workers that a few such clients leave the others served.
    s.new_task_queue = [] { return new httplib::ThreadPool(kServerWorkers); };
    s.set_read_timeout(kReadTimeoutSeconds);
    // SO_REUSEADDR only: httplib's default SO_REUSEPORT would let a second server share a busy port.
    s.set_socket_options([](socket_t sock) {
        int yes = 1;
        setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    });
    // Volume ids may hold '/', so the id is everything between the prefix and the suffix;
    // httplib has percent-decoded the path, and ServerApi accepts only listed ids.
    s.Get("/api/kb", [&api](const httplib::Request&, httplib::Response& res) { send(res, api.kbInfo()); });
    s.Get("/api/volumes", [&api](const httplib::Request&, httplib::Response& res) { send(res, api.volumes()); });
    s.Get(R"(/api/volumes/(.+)/histogram)", [&api](const httplib::Request& req, httplib::Response& res) {
        send(res, api.histogram(req.matches[1]));
    });
    s.Get(R"(/api/volumes/(.+)/voxels)", [&api](const httplib::Request& req, httplib::Response& res) {
        send(res, api.voxels(req.matches[1]));
    });
    s.Get(R"(/api/volumes/(.+))", [&api](const httplib::Request& req, httplib::Response& res) {
        send(res, api.volumeInfo(req.matches[1]));
    });
    postJson(s, "/api/query", [&api](const std::string& body) { return api.query(body); });
    postJson(s, "/api/pick", [&api](const std::string& body) { return api.pick(body); });
    postJson(s, "/api/render", [&api](const std::string& body) { return api.render(body); });
    postJson(s, "/api/optimise", [&api](const std::string& body) { return api.optimise(body); });
    postJson(s, "/api/export", [&api](const std::string& body) { return api.exportTf(body); });
    postJson(s, "/api/import", [&api](const std::string& body) { return api.importTf(body); });
    // The page: everything outside /api/ is an embedded file or a 404.
    s.Get(R"(/(?!api/)(.*))", [](const httplib::Request& req, httplib::Response& res) {
        const std::string path = req.path == "/" ? "/index.html" : req.path;
        for (const WebAsset& a : webAssets())
            if (a.path == path) {
                res.set_header("Cache-Control", "no-cache");
                res.set_content(std::string(a.body), std::string(a.contentType));
                return;
            }
        send(res, errorResponse(404, "no such page"));
    });
    // httplib's own failures (no route, body too large, ...) get a JSON body too; handlers'
    // errors already have one.
    s.set_error_handler(httplib::Server::HandlerWithResponse([](const httplib::Request&, httplib::Response& res) {
        if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
        const std::string message = res.status == 404   ? "no such route"
                                    : res.status == 413 ? "request body too large"
                                                        : "request failed (HTTP " + std::to_string(res.status) + ")";
        send(res, errorResponse(res.status, message));
        return httplib::Server::HandlerResponse::Handled;
    }));
    s.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
        send(res, errorResponse(500, "internal error"));
    });
    if (port == 0) {
        impl_->port = s.bind_to_any_port(host);
        if (impl_->port < 0) throw Error("cannot bind any port", host);
    } else {
        if (!s.bind_to_port(host, port))
            throw Error("cannot listen on port " + std::to_string(port) + ": it is in use or not allowed", host);
        impl_->port = port;
    }
}

HttpServer::~HttpServer() = default;

int HttpServer::port() const { return impl_->port; }

void HttpServer::run() { impl_->server.listen_after_bind(); }

void HttpServer::stop() { impl_->server.stop(); }

namespace {

bool demoKbIsOutdated(const std::filesystem::path& kb) {
    try {
        KbStore::open(kb, false);
        return false;
    } catch (const Error& e) {
        if (e.reason().rfind("KB schema version", 0) == 0) return true;
        throw;
    }
}

}  // namespace

void runServe(const ServeOptions& options) {
    ServeOptions o = options;
    if (o.kb.empty() != o.data.empty()) throw Error("give both --kb and --data, or neither for the demo", "serve");
    if (o.kb.empty()) {
        o.kb = o.demo / "kb.sqlite";
        o.data = {o.demo / "query", o.demo / "phantoms"};
        if (!std::filesystem::exists(o.kb)) {
            std::cerr << "cbrtf: no demo at " << o.demo << " yet; making it first\n";
            runDemo(DemoOptions{o.demo});
        } else if (demoKbIsOutdated(o.kb)) {
            // The demo is generated data: an older cbrtf's demo is simply made again.
            std::cerr << "cbrtf: the demo at " << o.demo << " was made by an older cbrtf; making it again\n";
            runDemo(DemoOptions{o.demo, 20, 1, true});
        }
    }
    if (o.host != "127.0.0.1" && o.host != "localhost" && o.host != "::1")
        warn("serving on " + o.host + ": the page, the KB and the volumes are reachable from the network, without "
             "authentication");
    ServerApi api(o.kb, o.data);
    HttpServer server(api, o.host, o.port);
    // The URL on stdout, one line, so scripts (and the e2e test) can find a free port's number.
    std::cout << "http://" << o.host << ":" << server.port() << "/" << std::endl;
    std::cerr << "cbrtf: " << api.volumeIds().size() << " volumes; serving the page at http://" << o.host << ":"
              << server.port() << "/ (Ctrl-C stops)\n";
    server.run();
}

void addServeCommands(CLI::App& app) {
    auto serve = std::make_shared<ServeOptions>();
    auto* serveCmd = app.add_subcommand(
        "serve", "serve the web app over a KB and folders of CTs (neither given: the demo's, made first if missing)");
    serveCmd->add_option("--kb", serve->kb, "KB file (with image features)");
    serveCmd->add_option("--data", serve->data, "folder(s) of CT volumes (.nii.gz, .nii, .nrrd, .mha, .mhd)");
    serveCmd->add_option("--port", serve->port, "TCP port (0: any free one)")->capture_default_str()->check(CLI::Range(0, 65535));
    serveCmd->add_option("--host", serve->host, "address to bind")->capture_default_str();
    serveCmd->callback([serve] { runServe(*serve); });

    auto demo = std::make_shared<DemoOptions>();
    auto* demoCmd = app.add_subcommand("demo", "generate phantoms, build the KB and report");
    demoCmd->add_option("--out", demo->out, "output folder")->capture_default_str();
    demoCmd->add_option("--count", demo->count, "number of phantom patients")->capture_default_str()->check(CLI::Range(2, 200));
    demoCmd->add_option("--seed", demo->seed, "population seed")->capture_default_str();
    demoCmd->add_flag("--force", demo->force, "replace an existing output folder");
    demoCmd->callback([demo] { runDemo(*demo); });
}

}  // namespace cbr
