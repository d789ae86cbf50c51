// `cbrtf serve`: the API over a small phantom KB, through real HTTP requests to an
// in-process server on a free port, for good and bad requests of every endpoint.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <fstream>
#include <future>
#include <thread>

#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "app/server.h"
#include "app/server_api.h"
#include "test_support.h"
#include "tf/tf_json.h"
#include "volume/volume_io.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace cbr {
namespace {

using test::runCbrtf;

class ServerTest : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        tmp_ = new test::ScratchDir;
        const fs::path pop = *tmp_ / "pop", kb = *tmp_ / "kb.sqlite";
        ASSERT_EQ(runCbrtf("phantom --count 3 --seed 6 --quiet --out " + pop.string()).exitCode, 0);
        ASSERT_EQ(runCbrtf("kb build --quiet --out " + kb.string() + " " + pop.string()).exitCode, 0);
        ASSERT_EQ(runCbrtf("kb features --quiet --builtin --kb " + kb.string()).exitCode, 0);
        api_ = new ServerApi(kb, {pop});
        server_ = new HttpServer(*api_, "127.0.0.1", 0);
        thread_ = new std::thread([] { server_->run(); });
        const Geometry g = readCtVolume(pop / "phantom_001_ct.nii.gz").geom;
        const Vec3 c = g.indexToPhysical({g.dims[0] / 2.0, g.dims[1] * 0.6, g.dims[2] / 2.0});
        line_ = {{"volume", "phantom_001_ct.nii.gz"}, {"from", {-200, c.y, c.z}}, {"to", {200, c.y, c.z}}};
    }
    static void TearDownTestSuite() {
        if (server_) server_->stop();
        if (thread_) thread_->join();
        delete thread_;
        delete server_;
        delete api_;
        delete tmp_;
    }
    void SetUp() override { ASSERT_NE(server_, nullptr) << "the suite's KB or server could not be set up"; }
    static httplib::Client client() {
        httplib::Client c("127.0.0.1", server_->port());
        c.set_read_timeout(300, 0);  // queries run retrieval and the optimiser
        return c;
    }
    static httplib::Result post(const std::string& path, const json& body) {
        return client().Post(path.c_str(), body.dump(), "application/json");
    }
    static json body(const httplib::Result& r) { return json::parse(r->body); }
    static json tfOf(const json& query) { return query.at("tf"); }
    static const json& designed() {  // one query's answer, shared by the tests that need a TF
        static const json q = [] {
            const auto r = post("/api/query", line_);
            EXPECT_EQ(r->status, 200) << r->body;
            return body(r);
        }();
        return q;
    }
    static const json& designed2d() {  // the same line's answer with "tf2d": true
        static const json q = [] {
            json request = line_;
            request["tf2d"] = true;
            const auto r = post("/api/query", request);
            EXPECT_EQ(r->status, 200) << r->body;
            return body(r);
        }();
        return q;
    }
    static json camera(int size = 64) { return {{"azimuth", 0}, {"elevation", 0}, {"zoom", 1}, {"width", size}, {"height", size}}; }

    static inline test::ScratchDir* tmp_ = nullptr;
    static inline ServerApi* api_ = nullptr;
    static inline HttpServer* server_ = nullptr;
    static inline std::thread* thread_ = nullptr;
    static inline json line_;
};

void expectError(const httplib::Result& r, int status, const std::string& mention = "") {
    ASSERT_TRUE(r) << "no response";
    EXPECT_EQ(r->status, status) << r->body;
    const json j = json::parse(r->body);
    ASSERT_TRUE(j.contains("error")) << r->body;
    EXPECT_NE(j["error"].get<std::string>().find(mention), std::string::npos) << r->body;
}

TEST_F(ServerTest, ListsTheCtVolumesButNotTheirLabels) {
    const auto r = client().Get("/api/volumes");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    const json j = body(r);
    ASSERT_EQ(j.size(), 3u) << j;
    for (int i = 0; i < 3; ++i) EXPECT_EQ(j[i]["id"], "phantom_00" + std::to_string(i) + "_ct.nii.gz");
    const json g = body(client().Get("/api/volumes/phantom_001_ct.nii.gz"));
    EXPECT_EQ(g["dims"].size(), 3u);
    EXPECT_EQ(g["spacing"].size(), 3u);
    EXPECT_EQ(g["origin"].size(), 3u);
    EXPECT_EQ(g["direction"].size(), 9u);
}

TEST_F(ServerTest, SeveralFoldersPrefixTheirIdsInTheGivenOrder) {
    const test::ScratchDir other;
    fs::create_directories(other / "second");
    fs::copy_file(*tmp_ / "pop" / "phantom_002_ct.nii.gz", other / "second" / "phantom_000_ct.nii.gz");
    const ServerApi two(*tmp_ / "kb.sqlite", {other / "second", *tmp_ / "pop"});
    const std::vector<std::string> expected{"second/phantom_000_ct.nii.gz", "pop/phantom_000_ct.nii.gz",
                                            "pop/phantom_001_ct.nii.gz", "pop/phantom_002_ct.nii.gz"};
    EXPECT_EQ(two.volumeIds(), expected);
}

TEST_F(ServerTest, ServesDicomSeriesFoldersButNotIrcadbMasks) {
    const test::ScratchDir other;
    ASSERT_EQ(runCbrtf("phantom --count 1 --seed 6 --quiet --layout ircadb --out " + (other / "ir").string()).exitCode, 0);
    ServerApi api(*tmp_ / "kb.sqlite", {other / "ir"});
    ASSERT_EQ(api.volumeIds().size(), 1u);
    const std::string id = api.volumeIds()[0];
    EXPECT_TRUE(id.ends_with("PATIENT_DICOM")) << id;
    const ApiResponse info = api.volumeInfo(id);
    ASSERT_EQ(info.status, 200) << info.body;
    const json dims = json::parse(info.body)["dims"];
    const Geometry g = readCtVolume(*tmp_ / "pop" / "phantom_000_ct.nii.gz").geom;
    EXPECT_EQ(dims, json(g.dims)) << "the same phantom as DICOM";
}

TEST_F(ServerTest, KbInfoGivesVocabularyColoursAndKbTents) {
    const auto r = client().Get("/api/kb");
    ASSERT_EQ(r->status, 200) << r->body;
    const json j = body(r);
    EXPECT_EQ(j["vocabulary"][0], "background");
    EXPECT_EQ(j["colours"]["bone"].size(), 3u);
    ASSERT_FALSE(j["kb_tents"].empty());
    for (const auto& t : j["kb_tents"]) {
        EXPECT_LT(t["low"].get<double>(), t["mean"].get<double>()) << t;
        EXPECT_LT(t["mean"].get<double>(), t["high"].get<double>()) << t;
        EXPECT_EQ(t["source"], "kb");
    }
    EXPECT_GT(j["rays"].get<int>(), 0);
}

TEST_F(ServerTest, ServesTheEmbeddedPage) {
    const auto page = client().Get("/");
    ASSERT_EQ(page->status, 200);
    EXPECT_NE(page->get_header_value("Content-Type").find("text/html"), std::string::npos);
    EXPECT_NE(page->body.find("app.js"), std::string::npos);
    const auto script = client().Get("/app.js");
    ASSERT_EQ(script->status, 200);
    EXPECT_NE(script->get_header_value("Content-Type").find("javascript"), std::string::npos);
    expectError(client().Get("/nothing.js"), 404, "no such page");
    expectError(client().Get("/../CMakeLists.txt"), 404);
}

TEST_F(ServerTest, HistogramCountsEveryVoxel) {
    const auto r = client().Get("/api/volumes/phantom_002_ct.nii.gz/histogram");
    ASSERT_EQ(r->status, 200) << r->body;
    const json j = body(r);
    EXPECT_EQ(j["counts"].size(), 256u);
    std::uint64_t total = j["below"].get<std::uint64_t>() + j["above"].get<std::uint64_t>();
    for (const auto& c : j["counts"]) total += c.get<std::uint64_t>();
    const auto g = body(client().Get("/api/volumes/phantom_002_ct.nii.gz"))["dims"];
    EXPECT_EQ(total, g[0].get<std::uint64_t>() * g[1].get<std::uint64_t>() * g[2].get<std::uint64_t>());
}

TEST_F(ServerTest, VoxelsAreLittleEndianInt16) {
    const auto r = client().Get("/api/volumes/phantom_001_ct.nii.gz/voxels");
    ASSERT_EQ(r->status, 200);
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/octet-stream");
    const CtVolume ct = readCtVolume(*tmp_ / "pop" / "phantom_001_ct.nii.gz");
    ASSERT_EQ(r->body.size(), ct.voxels.size() * 2);
    EXPECT_EQ(r->get_header_value("X-Dims"),
              std::to_string(ct.geom.dims[0]) + "," + std::to_string(ct.geom.dims[1]) + "," + std::to_string(ct.geom.dims[2]));
    const std::size_t i = ct.voxels.size() / 2;
    const auto v = std::int16_t(std::uint8_t(r->body[2 * i]) | std::uint8_t(r->body[2 * i + 1]) << 8);
    EXPECT_EQ(v, std::lround(ct.voxels[i]));
}

TEST_F(ServerTest, UnknownVolumesTraversalAndRoutesAre404) {
    for (const char* path : {"/api/volumes/nope.nii.gz/histogram", "/api/volumes/..%2Fpop%2Fphantom_001_ct.nii.gz/voxels",
                             "/api/volumes/../pop/phantom_001_ct.nii.gz/histogram",
                             "/api/volumes/%2Fetc%2Fpasswd/voxels", "/api/nothing"})
        expectError(client().Get(path), 404);
    json q = line_;
    q["volume"] = "../pop/phantom_001_ct.nii.gz";
    expectError(post("/api/query", q), 404, "unknown volume");
}

TEST_F(ServerTest, QueryDesignsATransferFunction) {
    const json& j = designed();
    EXPECT_FALSE(j["sois"].empty()) << j;
    EXPECT_FALSE(j["sample_labels"].empty());
    EXPECT_EQ(j["query"]["entry_mm"].size(), 3u);
    EXPECT_GT(j["query"]["step_mm"].get<double>(), 0);
    EXPECT_EQ(j["tents"].size(), j["sois"].size());
    ASSERT_FALSE(j["matches"].empty());
    EXPECT_TRUE(j["matches"][0].contains("ray_id"));
    EXPECT_EQ(j["query"]["profile"].size(), j["sample_labels"].size());
    ASSERT_EQ(j["query"]["images"].size(), 2u);
    EXPECT_EQ(j["query"]["images"][0].get<std::string>().rfind("data:image/png;base64,iVBORw0KGgo", 0), 0u);
    for (const auto& m : j["matches"]) {
        EXPECT_GT(m["profile"].size(), 2u);
        EXPECT_EQ(m["labels"].size(), m["profile"].size());
        ASSERT_EQ(m["images"].size(), 2u);
        EXPECT_EQ(m["images"][1].get<std::string>().rfind("data:image/png;base64,", 0), 0u);
        EXPECT_GE(m["image_distance"].get<double>(), 0);
        EXPECT_GE(m["profile_distance"].get<double>(), 0);
    }
    EXPECT_NE(j["matches"][0]["volume"].get<std::string>().find("phantom_"), std::string::npos);
    EXPECT_EQ(j["tf"]["format"], "cbrtf-transfer-function");
    EXPECT_EQ(j["tf"]["components"].size(), j["sois"].size());
    EXPECT_EQ(j["shares"].size(), j["sois"].size());
    EXPECT_TRUE(j["residual"].is_number());
}

// Owned entries bounded in gradient: [lo, hi, gradientLo, gradientHi] (tf_json.h).
std::size_t gradientBoundedRegions(const json& tf) {
    std::size_t n = 0;
    for (const auto& c : tf.at("components"))
        for (const auto& o : c.value("owned", json::array())) n += o.size() == 4;
    return n;
}

// The suite's line crosses SOIs whose gradients differ (organ interiors against vessels
// and bone rims), so its 2D design owns intensities per gradient band; the 1D one cannot.
TEST_F(ServerTest, Tf2dDesignsAGradientDimension) {
    EXPECT_EQ(gradientBoundedRegions(tfOf(designed())), 0u) << tfOf(designed());
    const json& j = designed2d();
    EXPECT_EQ(j["sois"], designed()["sois"]) << "the same retrieval";
    EXPECT_GT(gradientBoundedRegions(tfOf(j)), 0u) << tfOf(j);
    const TransferFunction tf = transferFunctionFromJson(tfOf(j), "tf");
    EXPECT_TRUE(hasGradientDimension(tf));
    EXPECT_EQ(toLut(tf).gradientRows, kLutGradientRows);
    json off = line_;
    off["tf2d"] = false;
    const auto r = post("/api/query", off);
    ASSERT_EQ(r->status, 200) << r->body;
    EXPECT_EQ(body(r)["tf"], tfOf(designed())) << "tf2d false is the default";
}

TEST_F(ServerTest, PickTakesTf2dToo) {
    json p = {{"volume", "phantom_001_ct.nii.gz"}, {"camera", camera()}, {"x", 32}, {"y", 38}, {"tf2d", true}};
    const auto r = post("/api/pick", p);
    ASSERT_EQ(r->status, 200) << r->body;
    EXPECT_TRUE(hasGradientDimension(transferFunctionFromJson(tfOf(body(r)), "tf"))) << tfOf(body(r));
    p["tf2d"] = 1;
    expectError(post("/api/pick", p), 400, "must be true or false (tf2d)");
}

TEST_F(ServerTest, Tf2dMustBeABoolean) {
    for (const json& bad : {json("true"), json(1), json(nullptr)}) {
        json q = line_;
        q["tf2d"] = bad;
        expectError(post("/api/query", q), 400, "must be true or false (tf2d)");
    }
}

// The gradient dimension reaches the renderer: a gradient opacity of 0 at every gradient
// draws nothing, exactly as opacity 0 does, where the 2D TF itself draws.
TEST_F(ServerTest, RenderDrawsA2dTf) {
    const json tf = tfOf(designed2d());
    json r = {{"volume", "phantom_001_ct.nii.gz"}, {"tf", tf}, {"camera", camera()}, {"shading", false}};
    const auto drawn = post("/api/render", r);
    ASSERT_EQ(drawn->status, 200) << drawn->body;
    json cut = tf, clear = tf;
    for (auto& c : cut["components"]) c["gradientOpacity"] = {{0, 0}, {1000, 0}};
    for (auto& c : clear["components"])
        for (auto& p : c["points"]) p["opacity"] = 0;
    r["tf"] = cut;
    const auto none = post("/api/render", r);
    r["tf"] = clear;
    const auto transparent = post("/api/render", r);
    ASSERT_EQ(none->status, 200) << none->body;
    ASSERT_EQ(transparent->status, 200) << transparent->body;
    EXPECT_EQ(none->body, transparent->body);
    EXPECT_NE(drawn->body, transparent->body);
}

TEST_F(ServerTest, OptimiseAndExportTakeA2dTf) {
    const json tf = tfOf(designed2d());
    const auto o = post("/api/optimise", {{"volume", "phantom_001_ct.nii.gz"}, {"tf", tf}});
    ASSERT_EQ(o->status, 200) << o->body;
    const json tuned = body(o)["tf"];
    ASSERT_EQ(tuned["components"].size(), tf["components"].size());
    for (std::size_t i = 0; i < tf["components"].size(); ++i)
        EXPECT_EQ(tuned["components"][i].value("owned", json()), tf["components"][i].value("owned", json()))
            << "the optimiser moves apex opacities only";
    for (const char* format : {"slicer-vp", "slicer-vp-json", "paraview"}) {
        const auto r = post("/api/export", {{"tf", tf}, {"format", format}});
        ASSERT_EQ(r->status, 200) << format << r->body;
        EXPECT_FALSE(r->body.empty()) << format;
        EXPECT_NE(r->get_header_value("X-Cbrtf-Warning").find("projected to 1D"), std::string::npos)
            << format << ": the page is told what the file lost";
    }
    const auto own = post("/api/export", {{"tf", tf}, {"format", "cbrtf"}});
    ASSERT_EQ(own->status, 200) << own->body;
    EXPECT_FALSE(own->has_header("X-Cbrtf-Warning")) << "cbrtf's JSON holds it all";
    const auto flat = post("/api/export", {{"tf", tfOf(designed())}, {"format", "slicer-vp"}});
    ASSERT_EQ(flat->status, 200) << flat->body;
    EXPECT_FALSE(flat->has_header("X-Cbrtf-Warning")) << "a 1D TF loses nothing";
    EXPECT_EQ(parseTransferFunctionJson(own->body, "tf.json"), transferFunctionFromJson(tf, "tf"))
        << "cbrtf's JSON keeps the gradient dimension";
}

TEST_F(ServerTest, QueryAnswersGoOutUncompressed) {
    // Brotli at httplib's quality 11 took longer than the query itself.
    httplib::Client c = client();
    const auto r = c.Post("/api/query", {{"Accept-Encoding", "gzip, deflate, br"}}, line_.dump(), "application/json");
    ASSERT_EQ(r->status, 200) << r->body;
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/json; charset=utf-8");
    EXPECT_FALSE(r->has_header("Content-Encoding"));
    EXPECT_EQ(json::parse(r->body).at("sois"), designed().at("sois"));
}

TEST_F(ServerTest, BadQueriesAre400) {
    expectError(client().Post("/api/query", "{\"volume\": ", "application/json"), 400, "malformed JSON");
    expectError(client().Post("/api/query", "[1, 2]", "application/json"), 400, "object");
    json q = line_;
    q.erase("from");
    expectError(post("/api/query", q), 400, "missing field (from)");
    q = line_;
    q["to"] = {1, 2};
    expectError(post("/api/query", q), 400, "(to)");
    q = line_;
    q["to"] = q["from"];
    expectError(post("/api/query", q), 400);
    q = line_;
    q["targets"] = "nerve=1";
    expectError(post("/api/query", q), 400, "unknown SOI 'nerve'");
    q = line_;
    q["volume"] = "missing.nii.gz";
    expectError(post("/api/query", q), 404, "unknown volume");
}

TEST_F(ServerTest, OversizedBodyIs413) {
    const std::string big(kMaxRequestBytes + 10, ' ');
    expectError(client().Post("/api/query", big, "application/json"), 413, "too large");
}

TEST_F(ServerTest, ChunkedBodyOverTheLimitIs413) {
    // No Content-Length: httplib's own limit does not see it. A little over the limit, so the
    // whole body fits the socket buffers and the client reads the answer (a server that stops
    // reading a larger one may reset the connection under the client's feet).
    const std::string piece(64 * 1024, ' ');
    std::size_t sent = 0;
    const auto r = client().Post(
        "/api/query",
        [&](std::size_t, httplib::DataSink& sink) {
            if (sent > kMaxRequestBytes) {
                sink.done();
                return true;
            }
            sent += piece.size();
            return sink.write(piece.data(), piece.size());
        },
        "application/json");
    ASSERT_TRUE(r) << "no response";
    expectError(r, 413, "too large");
}

TEST_F(ServerTest, InvalidUtf8Is400) {
    expectError(client().Get("/api/volumes/%FF%FE.nii.gz"), 400, "UTF-8");
    const std::string body = "{\"volume\": \"\xff\xfe\", \"from\": [0, 0, 0], \"to\": [1, 1, 1]}";
    expectError(client().Post("/api/query", body, "application/json"), 400);
}

TEST_F(ServerTest, RenderSizeIsCapped) {
    expectError(post("/api/render", {{"volume", "phantom_001_ct.nii.gz"}, {"tf", tfOf(designed())}, {"camera", camera(4096)}}),
                400, "camera.width");
}

// Slow clients each hold a connection open, sending a header line now and then; the others
// are still served.
TEST_F(ServerTest, SlowClientsDoNotStallOthers) {
    std::atomic<bool> stop{false};
    std::vector<std::thread> slow;
    for (int c = 0; c < 12; ++c)
        slow.emplace_back([&] {
            const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
            sockaddr_in addr{};
            addr.sin_family = AF_INET;
            addr.sin_port = htons(std::uint16_t(server_->port()));
            addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
            if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0) {
                const std::string start = "GET /api/kb HTTP/1.1\r\nHost: x\r\n";
                (void)!::send(fd, start.data(), start.size(), MSG_NOSIGNAL);
                for (int i = 0; i < 30 && !stop; ++i) {
                    std::this_thread::sleep_for(std::chrono::milliseconds(200));
                    if (i % 10 == 9) (void)!::send(fd, "X-Slow: 1\r\n", 11, MSG_NOSIGNAL);
                }
            }
            ::close(fd);
        });
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    httplib::Client c("127.0.0.1", server_->port());
    c.set_read_timeout(3, 0);
    c.set_connection_timeout(3, 0);
    for (int i = 0; i < 3; ++i) {
        const auto r = c.Get("/api/kb");
        ASSERT_TRUE(r) << "request " << i << " got no answer while slow clients held connections";
        EXPECT_EQ(r->status, 200);
    }
    stop = true;
    for (auto& t : slow) t.join();
}

TEST_F(ServerTest, ABusyPortIsAnError) {
    const std::string e = test::errorOf([&] { HttpServer second(*api_, "127.0.0.1", server_->port()); });
    EXPECT_NE(e.find("in use"), std::string::npos) << e;
}

TEST_F(ServerTest, PickQueriesTheViewingRay) {
    json p = {{"volume", "phantom_001_ct.nii.gz"}, {"camera", camera()}, {"x", 32}, {"y", 38}};
    const auto r = post("/api/pick", p);
    ASSERT_EQ(r->status, 200) << r->body;
    EXPECT_FALSE(body(r)["sois"].empty());
    p["x"] = 0.5, p["y"] = 0.5;  // the image corner lies outside the volume's bounding sphere
    expectError(post("/api/pick", p), 400, "the ray misses the volume");
    p["x"] = 500;
    expectError(post("/api/pick", p), 400);
    p["x"] = 32;
    p["camera"]["elevation"] = 120;
    expectError(post("/api/pick", p), 400, "camera.elevation");
}

TEST_F(ServerTest, RenderReturnsAPng) {
    json r = {{"volume", "phantom_001_ct.nii.gz"}, {"tf", tfOf(designed())}, {"camera", camera()}, {"shading", false}};
    const auto res = post("/api/render", r);
    ASSERT_EQ(res->status, 200) << res->body;
    EXPECT_EQ(res->get_header_value("Content-Type"), "image/png");
    EXPECT_EQ(res->body.substr(0, 4), "\x89PNG");
    r["camera"]["width"] = 5;
    expectError(post("/api/render", r), 400, "camera.width");
    r["camera"] = camera();
    r["tf"] = {{"format", "cbrtf-transfer-function"}, {"version", 1}, {"components", json::array()}};
    expectError(post("/api/render", r), 400, "tf");
    r.erase("tf");
    expectError(post("/api/render", r), 400, "missing field (tf)");
}

TEST_F(ServerTest, OptimiseTunesTheGivenTf) {
    const json tf = tfOf(designed());
    const std::string first = tf["components"][0]["name"];
    json o = {{"volume", "phantom_001_ct.nii.gz"}, {"tf", tf}};
    if (tf["components"].size() > 1) o["targets"] = first + "=1";
    const auto r = post("/api/optimise", o);
    ASSERT_EQ(r->status, 200) << r->body;
    const json j = body(r);
    EXPECT_EQ(j["tf"]["components"].size(), tf["components"].size());
    EXPECT_EQ(j["shares"].size(), tf["components"].size());
    EXPECT_LE(j["residual"].get<double>(), j["residual_initial"].get<double>());
    o["targets"] = "nerve=1";
    expectError(post("/api/optimise", o), 400, "unknown SOI 'nerve'");
}

TEST_F(ServerTest, ExportGivesAnAttachment) {
    const json tf = tfOf(designed());
    for (const char* format : {"slicer-vp", "slicer-vp-json", "paraview", "cbrtf"}) {
        const auto r = post("/api/export", {{"tf", tf}, {"format", format}});
        ASSERT_EQ(r->status, 200) << format << r->body;
        EXPECT_NE(r->get_header_value("Content-Disposition").find("attachment; filename="), std::string::npos) << format;
        EXPECT_FALSE(r->body.empty());
    }
    expectError(post("/api/export", {{"tf", tf}, {"format", "blender"}}), 400, "format");
    // A ParaView 2D state is made for one volume, which an export request does not name.
    expectError(post("/api/export", {{"tf", tf}, {"format", "paraview-2d"}}), 400, "cbrtf tf export --volume");
}

// Each exported file read back by /api/import gives a TF that exports to the same bytes
// (tf_exchange.h's round trip); cbrtf's own JSON comes back as it was.
TEST_F(ServerTest, ImportReadsEveryExportFormat) {
    const json tf = tfOf(designed());
    for (const auto& [format, name] : {std::pair{"slicer-vp", "a/b/mine.vp"}, {"slicer-vp-json", "mine.vp.json"},
                                       {"paraview", "mine-paraview.json"}, {"cbrtf", "mine.json"}}) {
        const auto exported = post("/api/export", {{"tf", tf}, {"format", format}});
        ASSERT_EQ(exported->status, 200) << format;
        const auto r = post("/api/import", {{"file", name}, {"text", exported->body}});
        ASSERT_EQ(r->status, 200) << format << r->body;
        const json imported = body(r);
        ASSERT_TRUE(imported.contains("components")) << r->body;
        const auto again = post("/api/export", {{"tf", imported}, {"format", format}});
        ASSERT_EQ(again->status, 200) << format << again->body;
        EXPECT_EQ(again->body, exported->body) << format;
    }
    const auto vp = post("/api/export", {{"tf", tf}, {"format", "slicer-vp"}});
    EXPECT_EQ(body(post("/api/import", {{"file", "../../x/mine.vp"}, {"text", vp->body}})).value("name", ""), "mine")
        << "only the file name's last part is used";
}

TEST_F(ServerTest, ImportTakesAPresetFromSlicersPresetsFile) {
    const fs::path presets = fs::path(CBRTF_SHARED_DIR) / "data" / "slicer" / "presets.xml";
    std::ifstream in(presets);
    if (!in) {
        if (test::underCi()) FAIL() << presets << " is missing under CI";
        GTEST_SKIP() << presets << " is missing";
    }
    const std::string xml{std::istreambuf_iterator<char>(in), {}};
    const auto r = post("/api/import", {{"file", "presets.xml#CT-AAA"}, {"text", xml}});
    ASSERT_EQ(r->status, 200) << r->body;
    EXPECT_EQ(body(r).value("name", ""), "CT-AAA");
    expectError(post("/api/import", {{"file", "presets.xml#NoSuchPreset"}, {"text", xml}}), 400, "NoSuchPreset");
}

TEST_F(ServerTest, BadImportsAre400WithAReason) {
    expectError(post("/api/import", {{"text", "x"}}), 400, "file");
    expectError(post("/api/import", {{"file", "tf.vp"}}), 400, "text");
    expectError(post("/api/import", {{"file", "", }, {"text", "{}"}}), 400, "file");
    expectError(post("/api/import", {{"file", "tf.vp"}, {"text", "1\n2 3\n"}}), 400, "tf.vp");
    expectError(post("/api/import", {{"file", "tf.json"}, {"text", "{not json"}}), 400, "tf.json");
    expectError(post("/api/import", {{"file", "tf.json"}, {"text", R"({"format": "cbrtf-transfer-function", "version": 1, "components": []})"}}),
                400, "tf.json");
    expectError(post("/api/import", {{"file", "tf.vp#CT-AAA"}, {"text", "x"}}), 400, "preset");
    const auto r = post("/api/import", {{"file", "tf.vp"}, {"text", "garbage"}});
    ASSERT_TRUE(r);
    EXPECT_EQ(body(r).at("error").get<std::string>().find('\n'), std::string::npos) << "one line: " << r->body;
}

TEST_F(ServerTest, ConcurrentRequestsAgree) {
    const json& reference = designed();
    std::vector<std::future<httplib::Result>> queries;
    for (int t = 0; t < 3; ++t) queries.push_back(std::async(std::launch::async, [] { return post("/api/query", line_); }));
    // A fresh API whose cache is empty, so these threads race to load one volume.
    ServerApi fresh(*tmp_ / "kb.sqlite", {*tmp_ / "pop"});
    std::vector<std::future<ApiResponse>> histograms;
    for (int t = 0; t < 4; ++t)
        histograms.push_back(std::async(std::launch::async, [&] { return fresh.histogram("phantom_002_ct.nii.gz"); }));
    for (auto& q : queries) {
        const httplib::Result r = q.get();
        ASSERT_TRUE(r);
        ASSERT_EQ(r->status, 200) << r->body;
        EXPECT_EQ(body(r)["tf"], reference["tf"]);
        EXPECT_EQ(body(r)["sample_labels"], reference["sample_labels"]);
    }
    const std::string expected = api_->histogram("phantom_002_ct.nii.gz").body;
    for (auto& h : histograms) {
        const ApiResponse r = h.get();
        EXPECT_EQ(r.status, 200) << r.body;
        EXPECT_EQ(r.body, expected);
    }
}

TEST(ServeCli, RefusesKbWithoutDataAndABadPort) {
    test::expectOneErrorLine(runCbrtf("serve --kb kb.sqlite"), "--kb and --data");
    EXPECT_NE(runCbrtf("serve --port 70000").exitCode, 0);
}

TEST(ServeCli, ANonLoopbackHostIsWarnedAbout) {
    test::ScratchDir tmp;
    const auto r = runCbrtf("serve --host 0.0.0.0 --kb " + (tmp / "none.sqlite").string() + " --data " + tmp.path().string());
    EXPECT_NE(r.exitCode, 0);
    EXPECT_NE(r.err.find("warning: serving on 0.0.0.0"), std::string::npos) << r.err;
    EXPECT_EQ(runCbrtf("serve --kb " + (tmp / "none.sqlite").string() + " --data " + tmp.path().string()).err.find("warning"),
              std::string::npos);
}

TEST(ServerApi, RefusesAMissingKb) {
    test::ScratchDir tmp;
    EXPECT_NE(test::errorOf([&] { ServerApi(tmp / "kb.sqlite", {tmp / "none"}); }), "");
}

}  // namespace
}  // namespace cbr
