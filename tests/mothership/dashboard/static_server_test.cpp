// StaticServer over a real loopback socket: the test is the HTTP client (raw requests, so malformed ones
// can be sent), the server answers from its own worker threads. Oracles: the files the test wrote.
#include "speleo/mothership/static_server.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "test_env.hpp"

namespace fs = std::filesystem;
using speleo::mothership::StaticServer;
using speleo::mothership::StaticServerOptions;

namespace {

struct Response {
  int status = 0;
  std::map<std::string, std::string> headers;  // lower-case names
  std::string body;
  [[nodiscard]] std::string header(const std::string& name) const {
    const auto it = headers.find(name);
    return it == headers.end() ? std::string("<absent>") : it->second;
  }
};

int connect_loopback(std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  timeval tv{5, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

/// Sends @p raw as is and reads the whole answer (the server closes after each response).
Response http_exchange(std::uint16_t port, const std::string& raw) {
  const int fd = connect_loopback(port);
  EXPECT_GE(fd, 0) << "cannot connect to 127.0.0.1:" << port;
  if (fd < 0) return {};
  EXPECT_EQ(::send(fd, raw.data(), raw.size(), MSG_NOSIGNAL), static_cast<ssize_t>(raw.size()));
  std::string all;
  char buffer[4096];
  for (ssize_t n; (n = ::recv(fd, buffer, sizeof buffer, 0)) > 0;)
    all.append(buffer, static_cast<std::size_t>(n));
  ::close(fd);
  Response r;
  const std::size_t end = all.find("\r\n\r\n");
  EXPECT_NE(end, std::string::npos) << "no complete head in: " << all;
  if (end == std::string::npos) return r;
  const std::string head = all.substr(0, end);
  r.body = all.substr(end + 4);
  std::size_t line_end = head.find("\r\n");
  const std::string status_line = head.substr(0, line_end);
  EXPECT_EQ(status_line.rfind("HTTP/1.1 ", 0), 0u) << status_line;
  r.status = std::stoi(status_line.substr(9, 3));
  while (line_end != std::string::npos) {
    const std::size_t next = head.find("\r\n", line_end + 2);
    const std::string line =
        head.substr(line_end + 2, next == std::string::npos ? std::string::npos : next - line_end - 2);
    const std::size_t colon = line.find(':');
    std::string name = line.substr(0, colon);
    std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
    r.headers[name] = line.substr(line.find_first_not_of(' ', colon + 1));
    line_end = next;
  }
  return r;
}

Response get(std::uint16_t port, const std::string& target, const std::string& method = "GET") {
  return http_exchange(port, method + " " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
}

class StaticServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(dashboard_ / "assets");
    fs::create_directories(export_ / "mothership");
    speleo::test::write_file(dashboard_ / "index.html", "<!doctype html><title>dash</title>\n");
    speleo::test::write_file(dashboard_ / "dashboard.js", "console.log('hi');\n");
    speleo::test::write_file(dashboard_ / "assets" / "style.css", "body{}\n");
    speleo::test::write_file(export_ / "mothership" / "summary.json", R"({"components": 3})");
    speleo::test::write_file(export_ / "mothership" / "robots.csv", "t_s,robot_id\n1,2\n");
    std::string ply = "ply\nformat binary_little_endian 1.0\nend_header\n";
    for (int i = 0; i < 3000; ++i) ply.push_back(static_cast<char>(i % 256));  // NULs and high bytes
    speleo::test::write_file(export_ / "mothership" / "map.ply", ply);
    speleo::test::write_file(export_ / "mothership" / ".map.ply.tmp-abc123", "half written");
    speleo::test::write_file(scratch_ / "secret.txt", "SECRET-CONTENT");
    fs::create_symlink(scratch_ / "secret.txt", export_ / "mothership" / "escape.json");
    StaticServerOptions options;
    options.dashboard_dir = dashboard_;
    options.export_dir = export_;
    options.receive_timeout_ms = 2000;
    server_ = std::make_unique<StaticServer>(options);
    server_->start();
  }

  [[nodiscard]] std::uint16_t port() const { return server_->port(); }

  speleo::test::ScratchDir scratch_;
  fs::path dashboard_ = scratch_ / "dist";
  fs::path export_ = scratch_ / "out";
  std::unique_ptr<StaticServer> server_;
};

TEST_F(StaticServerTest, ServesTheDashboardIndexAtTheRootWithItsTypeAndLength) {
  const std::string expected = speleo::test::read_file(dashboard_ / "index.html");
  for (const std::string target : {"/", "/index.html", "/?export=/export/"}) {
    const Response r = get(port(), target);
    EXPECT_EQ(r.status, 200) << target;
    EXPECT_EQ(r.header("content-type"), "text/html; charset=utf-8") << target;
    EXPECT_EQ(r.header("content-length"), std::to_string(expected.size())) << target;
    EXPECT_EQ(r.body, expected) << target;
  }
  EXPECT_EQ(get(port(), "/assets/style.css").header("content-type"), "text/css; charset=utf-8");
  EXPECT_EQ(get(port(), "/dashboard.js").header("content-type"), "text/javascript; charset=utf-8");
}

TEST_F(StaticServerTest, ServesExportFilesByteForByte) {
  const std::string ply = speleo::test::read_file(export_ / "mothership" / "map.ply");
  const Response r = get(port(), "/export/mothership/map.ply");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.header("content-type"), "application/octet-stream");
  EXPECT_EQ(r.header("content-length"), std::to_string(fs::file_size(export_ / "mothership" / "map.ply")));
  EXPECT_EQ(r.body, ply);
  EXPECT_EQ(get(port(), "/export/mothership/summary.json").header("content-type"), "application/json");
  EXPECT_EQ(get(port(), "/export/mothership/robots.csv").header("content-type"), "text/csv; charset=utf-8");
  EXPECT_EQ(get(port(), "/export/mothership/summary.json").header("cache-control"), "no-store");
}

TEST_F(StaticServerTest, HeadAnswersTheHeadersOfGetWithoutABody) {
  const Response g = get(port(), "/export/mothership/map.ply");
  const Response h = get(port(), "/export/mothership/map.ply", "HEAD");
  EXPECT_EQ(h.status, 200);
  EXPECT_EQ(h.header("content-length"), g.header("content-length"));
  EXPECT_EQ(h.header("content-type"), g.header("content-type"));
  EXPECT_TRUE(h.body.empty());
  EXPECT_TRUE(get(port(), "/missing.js", "HEAD").body.empty());
}

TEST_F(StaticServerTest, ListsExportFoldersAsJsonWithoutDotFiles) {
  const Response r = get(port(), "/export/mothership/");
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.header("content-type"), "application/json");
  const auto listing = nlohmann::json::parse(r.body);
  std::vector<std::string> names;
  for (const auto& e : listing.at("entries")) {
    names.push_back(e.at("name"));
    if (e.at("name") == "map.ply") {
      EXPECT_EQ(e.at("type"), "file");
      EXPECT_EQ(e.at("size").get<std::uintmax_t>(), fs::file_size(export_ / "mothership" / "map.ply"));
      EXPECT_GT(e.at("mtime_ns").get<std::int64_t>(), 0);
    }
  }
  // Oracle: the folder as the file system lists it, dot files and the escaping symlink left out.
  std::vector<std::string> expected;
  for (const auto& entry : fs::directory_iterator(export_ / "mothership")) {
    const std::string name = entry.path().filename().string();
    if (name.front() != '.') expected.push_back(name);
  }
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(names, expected);
  const auto root = nlohmann::json::parse(get(port(), "/export/").body);
  ASSERT_EQ(root.at("entries").size(), 1u);
  EXPECT_EQ(root["entries"][0]["name"], "mothership");
  EXPECT_EQ(root["entries"][0]["type"], "dir");
}

TEST_F(StaticServerTest, RedirectsAFolderWithoutItsSlash) {
  const Response r = get(port(), "/export/mothership");
  EXPECT_EQ(r.status, 301);
  EXPECT_EQ(r.header("location"), "/export/mothership/");
  EXPECT_EQ(get(port(), "/assets").header("location"), "/assets/");
}

TEST_F(StaticServerTest, AnswersNotFoundForMissingAndDotFiles) {
  EXPECT_EQ(get(port(), "/missing.js").status, 404);
  EXPECT_EQ(get(port(), "/export/mothership/missing.csv").status, 404);
  EXPECT_EQ(get(port(), "/export/relay/").status, 404);
  const Response tmp = get(port(), "/export/mothership/.map.ply.tmp-abc123");
  EXPECT_EQ(tmp.status, 404);
  EXPECT_EQ(tmp.body.find("half written"), std::string::npos);
  EXPECT_EQ(get(port(), "/exportx/mothership/summary.json").status, 404);  // not the export prefix
}

TEST_F(StaticServerTest, RefusesPathTraversalInEveryForm) {
  for (const std::string target :
       {"/../secret.txt", "/export/../secret.txt", "/export/../../secret.txt", "/export/%2e%2e/secret.txt",
        "/%2E%2E/secret.txt", "/export/mothership/../../secret.txt", "/assets/..%2f..%2fsecret.txt",
        "/export/mothership/escape.json"}) {
    const Response r = get(port(), target);
    EXPECT_EQ(r.status, 403) << target;
    EXPECT_EQ(r.body.find("SECRET"), std::string::npos) << target;
  }
  EXPECT_EQ(get(port(), "secret.txt").status, 400);  // not an absolute path
  EXPECT_EQ(get(port(), "/export/%00secret").status, 400);
  EXPECT_EQ(get(port(), "/export/%zzsecret").status, 400);
}

TEST_F(StaticServerTest, AnswersOnlyGetAndHead) {
  for (const std::string method : {"POST", "PUT", "DELETE", "OPTIONS"}) {
    const Response r = get(port(), "/index.html", method);
    EXPECT_EQ(r.status, 405) << method;
    EXPECT_EQ(r.header("allow"), "GET, HEAD") << method;
  }
  EXPECT_EQ(http_exchange(port(), "GARBAGE\r\n\r\n").status, 400);
  EXPECT_EQ(http_exchange(port(), "GET / HTTP/2.0\r\n\r\n").status, 505);
  EXPECT_EQ(http_exchange(port(), "GET /  HTTP/1.1\r\n\r\n").status, 400);
  EXPECT_EQ(http_exchange(port(), "GET / HTTP/1.1\r\nX: " + std::string(20000, 'a') + "\r\n\r\n").status,
            431);
}

TEST_F(StaticServerTest, AnIdleConnectionDoesNotBlockOthers) {
  const int idle = connect_loopback(port());  // a browser's speculative socket: connects, sends nothing
  ASSERT_GE(idle, 0);
  const Response r = get(port(), "/index.html");  // answered by another worker, not after the idle timeout
  EXPECT_EQ(r.status, 200);
  ::close(idle);
}

TEST_F(StaticServerTest, ManyClientsAtOnceGetTheSameBytes) {
  const std::string expected = speleo::test::read_file(export_ / "mothership" / "map.ply");
  std::vector<std::string> bodies(24);
  std::vector<std::thread> clients;
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    clients.emplace_back([&, i] { bodies[i] = get(port(), "/export/mothership/map.ply").body; });
  }
  for (auto& c : clients) c.join();
  for (const auto& body : bodies) EXPECT_EQ(body, expected);
  EXPECT_GE(server_->requests_served(), bodies.size());
}

TEST_F(StaticServerTest, StopsWhileAClientHoldsAConnection) {
  const int idle = connect_loopback(port());
  ASSERT_GE(idle, 0);
  ASSERT_EQ(get(port(), "/").status, 200);  // answered after the idle socket was accepted (FIFO backlog)
  server_->stop();
  char c;
  EXPECT_LE(::recv(idle, &c, 1, 0), 0);  // closed by the server, no answer
  ::close(idle);
  EXPECT_LT(connect_loopback(port()), 0);  // nothing listens any more
}

TEST(StaticServerOptions, ListensOnLoopbackByDefaultAndRefusesBadAddresses) {
  StaticServerOptions options;
  EXPECT_EQ(options.bind_address, "127.0.0.1");
  const StaticServer server(options);
  EXPECT_EQ(server.url(), "http://127.0.0.1:" + std::to_string(server.port()) + "/");
  EXPECT_GT(server.port(), 0);
  options.bind_address = "not-an-address";
  EXPECT_THROW(StaticServer{options}, std::runtime_error);
  options.bind_address = "127.0.0.1";
  options.port = server.port();  // taken
  EXPECT_THROW(StaticServer{options}, std::runtime_error);
}

TEST(StaticServerPure, PercentDecodingAndTypes) {
  EXPECT_EQ(speleo::mothership::percent_decode("/a%20b%2Fc"), "/a b/c");
  EXPECT_FALSE(speleo::mothership::percent_decode("/a%2").has_value());
  EXPECT_FALSE(speleo::mothership::percent_decode("/a%").has_value());
  EXPECT_FALSE(speleo::mothership::percent_decode("/a%g0").has_value());
  EXPECT_FALSE(speleo::mothership::percent_decode("/a%00").has_value());
  EXPECT_EQ(speleo::mothership::content_type_for("x/map.bt"), "application/octet-stream");
  EXPECT_EQ(speleo::mothership::content_type_for("dashboard.js.map"), "application/json");
  EXPECT_EQ(speleo::mothership::content_type_for("a.png"), "image/png");
}

}  // namespace

TEST(StartDashboardServer, NeedsABuiltPageAndPrintsTheAddress) {
  speleo::test::ScratchDir scratch;
  StaticServerOptions options;
  options.dashboard_dir = scratch / "dist";
  options.export_dir = scratch / "mission";
  std::ostringstream out;
  try {
    (void)speleo::mothership::start_dashboard_server(options, out);
    ADD_FAILURE() << "started without index.html";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((scratch / "dist" / "index.html").string()), std::string::npos)
        << e.what();
  }
  fs::create_directories(scratch / "dist");
  speleo::test::write_file(scratch / "dist" / "index.html", "<!doctype html>");
  const auto server = speleo::mothership::start_dashboard_server(options, out);
  EXPECT_NE(out.str().find("does not exist"), std::string::npos)
      << out.str();  // export not made yet: a warning
  EXPECT_NE(out.str().find(server->url() + "?export=/export/"), std::string::npos) << out.str();
  EXPECT_EQ(get(server->port(), "/export/mothership/summary.json").status, 404);
  fs::create_directories(scratch / "mission" / "mothership");  // the mission starts exporting later
  speleo::test::write_file(scratch / "mission" / "mothership" / "summary.json", "{}");
  EXPECT_EQ(get(server->port(), "/export/mothership/summary.json").body, "{}");
  EXPECT_EQ(get(server->port(), "/").body, "<!doctype html>");
}
