#pragma once
/// @file static_server.hpp
/// @brief A small static HTTP/1.1 server for the dashboard: the built page at `/`, an export folder at
/// `/export/` (with JSON listings of its folders, which the page polls). GET and HEAD only, loopback by
/// default, one request per connection (`Connection: close`), no path outside the two roots.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <ostream>
#include <set>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace speleo::mothership {

/// @brief Where and what the server serves.
struct StaticServerOptions {
  std::string bind_address = "127.0.0.1";  ///< IPv4 address to listen on; loopback unless asked otherwise
  std::uint16_t port = 0;                  ///< 0: an ephemeral port (read it back with port())
  std::filesystem::path dashboard_dir;     ///< served at `/` (`/` itself is index.html)
  std::filesystem::path export_dir;        ///< served at `/export/`; empty: `/export/` answers 404
  std::size_t workers = 8;                 ///< connections handled at once
  int receive_timeout_ms = 5000;           ///< a client that sends no full request in this time is dropped
  std::size_t max_request_bytes = 8192;    ///< request line + headers; larger requests get 431
};

/// @brief The outcome of mapping a request target onto the file system (pure; exposed for tests).
struct ResolvedTarget {
  int status = 200;            ///< 200, or the error status to answer (400, 403, 404)
  std::filesystem::path path;  ///< the file or folder to serve when status is 200
  bool is_export = false;      ///< under `/export/` (folders there are listed as JSON)
  std::string redirect;        ///< non-empty: answer 301 to this location (a folder without its slash)
};

/// @brief The Content-Type for a file name, by extension (`application/octet-stream` when unknown).
[[nodiscard]] std::string_view content_type_for(const std::filesystem::path& file);

/// @brief Decodes %XX escapes of a URL path; std::nullopt on a malformed escape or a decoded NUL.
[[nodiscard]] std::optional<std::string> percent_decode(std::string_view encoded);

/// @brief Maps a request target (`/export/mothership/map.ply?x=1`) onto @p options' roots. Any `..`
/// segment, a target not starting with `/`, or a path that (through symlinks) leaves its root is
/// refused (403); dot files (the atomic writer's temporaries) are not found (404).
[[nodiscard]] ResolvedTarget resolve_target(const StaticServerOptions& options, std::string_view target);

/// @brief The JSON listing of a folder: `{"entries": [{"name", "type": "file"|"dir", "size", "mtime_ns"}]}`,
/// sorted by name, dot files left out.
[[nodiscard]] std::string directory_listing_json(const std::filesystem::path& folder);

/// @brief The server. The constructor binds and listens (throws std::runtime_error naming the address
/// and the reason); start() launches the workers; stop() (and the destructor) ends them, dropping
/// connections in progress.
class StaticServer {
 public:
  explicit StaticServer(StaticServerOptions options);
  ~StaticServer();
  StaticServer(const StaticServer&) = delete;
  StaticServer& operator=(const StaticServer&) = delete;

  void start();
  void stop();

  /// @brief The port actually bound (the ephemeral one when options.port was 0).
  [[nodiscard]] std::uint16_t port() const { return port_; }
  /// @brief `http://ADDRESS:PORT/`.
  [[nodiscard]] std::string url() const;
  /// @brief Requests answered so far (any status).
  [[nodiscard]] std::uint64_t requests_served() const { return requests_.load(); }

 private:
  void worker_loop();
  void handle_connection(int fd);

  StaticServerOptions options_;
  int listen_fd_ = -1;
  std::uint16_t port_ = 0;
  std::atomic<bool> stopping_{false};
  std::atomic<std::uint64_t> requests_{0};
  std::vector<std::thread> workers_;
  std::mutex clients_mutex_;
  std::set<int> clients_;
};

/// @brief `speleo-mothership --serve`: checks that @p options.dashboard_dir holds a built page (index.html)
/// and that the export folder is given, starts the server and prints its address and folders to @p out
/// (`dashboard: http://127.0.0.1:PORT/?export=/export/ ...`). A missing export folder is only a warning (a
/// mission may be about to create it).
/// @throws std::runtime_error naming the folder or the address.
[[nodiscard]] std::unique_ptr<StaticServer> start_dashboard_server(const StaticServerOptions& options,
                                                                   std::ostream& out);

}  // namespace speleo::mothership
