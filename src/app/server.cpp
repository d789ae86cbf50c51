// Routes of `cbrtf serve` onto ServerApi; the only file that sees httplib.
#include "app/server.h"

#include <iostream>

#include <httplib.h>

#include "app/server_api.h"
#include "core/error.h"

namespace cbr {

namespace {

void send(httplib::Response& res, const ApiResponse& r) {
    res.status = r.status;
    for (const auto& [name, value] : r.headers) res.set_header(name, value);
    res.set_content(r.body, r.contentType);
}

}  // namespace

struct HttpServer::Impl {
    httplib::Server server;
    int port = 0;
};

HttpServer::HttpServer(ServerApi& api, const std::string& host, int port) : impl_(std::make_unique<Impl>()) {
    httplib::Server& s = impl_->server;
    s.set_payload_max_length(kMaxRequestBytes);
    // Volume ids may hold '/', so the id is everything between the prefix and the suffix;
    // httplib has percent-decoded the path, and ServerApi accepts only listed ids.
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
    s.Post("/api/query", [&api](const httplib::Request& req, httplib::Response& res) { send(res, api.query(req.body)); });
    s.Post("/api/pick", [&api](const httplib::Request& req, httplib::Response& res) { send(res, api.pick(req.body)); });
    s.Post("/api/render", [&api](const httplib::Request& req, httplib::Response& res) { send(res, api.render(req.body)); });
    s.Post("/api/optimise", [&api](const httplib::Request& req, httplib::Response& res) {
        send(res, api.optimise(req.body));
    });
    s.Post("/api/export", [&api](const httplib::Request& req, httplib::Response& res) {
        send(res, api.exportTf(req.body));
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
        if (!s.bind_to_port(host, port)) throw Error("cannot bind port " + std::to_string(port), host);
        impl_->port = port;
    }
}

HttpServer::~HttpServer() = default;

int HttpServer::port() const { return impl_->port; }

void HttpServer::run() { impl_->server.listen_after_bind(); }

void HttpServer::stop() { impl_->server.stop(); }

void runServe(const ServeOptions& o) {
    ServerApi api(o.kb, o.data);
    HttpServer server(api, o.host, o.port);
    std::cerr << "cbrtf: " << api.volumeIds().size() << " volumes; serving http://" << o.host << ":" << server.port()
              << "/api/ (Ctrl-C stops)\n";
    server.run();
}

}  // namespace cbr
