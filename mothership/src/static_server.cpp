#include "speleo/mothership/static_server.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <utility>

namespace speleo::mothership {
namespace fs = std::filesystem;

namespace {

constexpr std::string_view kExportPrefix = "/export";

bool send_all(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return true;
}

std::string_view reason_phrase(int status) {
  switch (status) {
    case 200:
      return "OK";
    case 301:
      return "Moved Permanently";
    case 400:
      return "Bad Request";
    case 403:
      return "Forbidden";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    case 408:
      return "Request Timeout";
    case 431:
      return "Request Header Fields Too Large";
    case 505:
      return "HTTP Version Not Supported";
    default:
      return "Internal Server Error";
  }
}

std::string head_lines(int status, std::string_view type, std::uintmax_t length) {
  std::string h = "HTTP/1.1 " + std::to_string(status) + " " + std::string(reason_phrase(status)) + "\r\n";
  h += "Content-Type: " + std::string(type) + "\r\n";
  h += "Content-Length: " + std::to_string(length) + "\r\n";
  h += "Cache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n";
  return h;
}

/// Sends a complete in-memory response (error pages, listings, redirects).
bool send_response(int fd, int status, std::string_view type, std::string_view body, bool head_only,
                   std::string_view extra_headers = {}) {
  std::string out = head_lines(status, type, body.size());
  out += extra_headers;
  out += "\r\n";
  if (!head_only) out += body;
  return send_all(fd, out);
}

bool send_error(int fd, int status, bool head_only, std::string_view extra_headers = {}) {
  const std::string body = std::to_string(status) + " " + std::string(reason_phrase(status)) + "\n";
  return send_response(fd, status, "text/plain; charset=utf-8", body, head_only, extra_headers);
}

/// Streams a regular file: the length comes from the opened file, so a rename in between is harmless.
bool send_file(int fd, const fs::path& file, bool head_only) {
  const int in = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (in < 0) return send_error(fd, 404, head_only);
  struct stat st {};
  if (::fstat(in, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(in);
    return send_error(fd, 404, head_only);
  }
  bool ok =
      send_all(fd, head_lines(200, content_type_for(file), static_cast<std::uintmax_t>(st.st_size)) + "\r\n");
  std::vector<char> buffer(64 * 1024);
  for (off_t left = head_only ? 0 : st.st_size; ok && left > 0;) {
    const ssize_t n =
        ::read(in, buffer.data(), std::min<std::size_t>(buffer.size(), static_cast<std::size_t>(left)));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ok = false;  // the file shrank under us: the length sent is now wrong, so drop the connection
      break;
    }
    ok = send_all(fd, std::string_view(buffer.data(), static_cast<std::size_t>(n)));
    left -= n;
  }
  ::close(in);
  return ok;
}

/// Half-closes and reads what the client still sends (briefly), so that closing with unread request bytes
/// (a refused oversized request) does not reset the connection before the client has read the answer.
void linger_close(int fd) {
  ::shutdown(fd, SHUT_WR);
  timeval tv{0, 200 * 1000};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  std::array<char, 4096> sink{};
  for (std::size_t total = 0; total < 256 * 1024;) {
    const ssize_t n = ::recv(fd, sink.data(), sink.size(), 0);
    if (n <= 0) return;
    total += static_cast<std::size_t>(n);
  }
}

/// True when @p inner is @p root or lies below it (both canonical).
bool is_within(const fs::path& root, const fs::path& inner) {
  auto r = root.begin();
  auto i = inner.begin();
  for (; r != root.end(); ++r, ++i) {
    if (i == inner.end() || *r != *i) return false;
  }
  return true;
}

ResolvedTarget map_into(const fs::path& root, std::string_view rel, bool is_export) {
  ResolvedTarget result;
  result.is_export = is_export;
  fs::path path = root;
  std::size_t start = 0;
  while (start <= rel.size()) {
    const std::size_t end = std::min(rel.find('/', start), rel.size());
    const std::string_view segment = rel.substr(start, end - start);
    if (segment == "..") return {403, {}, is_export, {}};
    if (!segment.empty() && segment != ".") {
      if (segment.front() == '.') return {404, {}, is_export, {}};
      path /= std::string(segment);
    }
    start = end + 1;
  }
  std::error_code ec;
  const fs::path canonical_root = fs::canonical(root, ec);
  if (ec) return {404, {}, is_export, {}};
  const fs::path canonical = fs::canonical(path, ec);
  if (ec) return {404, {}, is_export, {}};
  if (!is_within(canonical_root, canonical)) return {403, {}, is_export, {}};
  result.path = canonical;
  return result;
}

}  // namespace

std::string_view content_type_for(const fs::path& file) {
  static const std::pair<std::string_view, std::string_view> kTypes[] = {
      {".html", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".json", "application/json"},
      {".map", "application/json"},
      {".csv", "text/csv; charset=utf-8"},
      {".txt", "text/plain; charset=utf-8"},
      {".yaml", "text/plain; charset=utf-8"},
      {".log", "text/plain; charset=utf-8"},
      {".png", "image/png"},
      {".svg", "image/svg+xml"},
      {".ico", "image/x-icon"},
      {".wasm", "application/wasm"},
  };
  const std::string ext = file.extension().string();
  for (const auto& [e, type] : kTypes) {
    if (ext == e) return type;
  }
  return "application/octet-stream";
}

std::optional<std::string> percent_decode(std::string_view encoded) {
  auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  std::string out;
  out.reserve(encoded.size());
  for (std::size_t i = 0; i < encoded.size(); ++i) {
    char c = encoded[i];
    if (c == '%') {
      if (i + 2 >= encoded.size()) return std::nullopt;
      const int hi = hex(encoded[i + 1]);
      const int lo = hex(encoded[i + 2]);
      if (hi < 0 || lo < 0) return std::nullopt;
      c = static_cast<char>(hi * 16 + lo);
      i += 2;
    }
    if (c == '\0') return std::nullopt;
    out.push_back(c);
  }
  return out;
}

ResolvedTarget resolve_target(const StaticServerOptions& options, std::string_view target) {
  const std::size_t cut = target.find_first_of("?#");
  const std::optional<std::string> decoded = percent_decode(target.substr(0, cut));
  if (!decoded || decoded->empty() || decoded->front() != '/') return {400, {}, false, {}};
  const std::string_view path = *decoded;
  const bool is_export = path.starts_with(kExportPrefix) &&
                         (path.size() == kExportPrefix.size() || path[kExportPrefix.size()] == '/');
  if (is_export && options.export_dir.empty()) return {404, {}, true, {}};
  const fs::path& root = is_export ? options.export_dir : options.dashboard_dir;
  const std::string_view rel = is_export ? path.substr(kExportPrefix.size()) : path;
  ResolvedTarget result = map_into(root, rel, is_export);
  if (result.status != 200) return result;
  std::error_code ec;
  if (fs::is_directory(result.path, ec)) {
    if (!path.ends_with('/')) {
      result.redirect = std::string(target.substr(0, cut)) + "/";
    } else if (!is_export) {
      result = map_into(root, std::string(rel) + "index.html", false);
    }
  } else if (!fs::is_regular_file(result.path, ec)) {
    return {404, {}, is_export, {}};
  }
  return result;
}

std::string directory_listing_json(const fs::path& folder) {
  nlohmann::json entries = nlohmann::json::array();
  std::vector<fs::directory_entry> items;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) items.push_back(entry);
  std::sort(items.begin(), items.end(),
            [](const auto& a, const auto& b) { return a.path().filename() < b.path().filename(); });
  for (const auto& entry : items) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || name.front() == '.') continue;
    struct stat st {};
    if (::stat(entry.path().c_str(), &st) != 0) continue;  // vanished (renamed away) since the listing
    const bool dir = S_ISDIR(st.st_mode);
    if (!dir && !S_ISREG(st.st_mode)) continue;
    const std::int64_t mtime_ns =
        static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
    entries.push_back({{"name", name},
                       {"type", dir ? "dir" : "file"},
                       {"size", dir ? 0 : static_cast<std::uint64_t>(st.st_size)},
                       {"mtime_ns", mtime_ns}});
  }
  return nlohmann::json{{"entries", entries}}.dump();
}

StaticServer::StaticServer(StaticServerOptions options) : options_(std::move(options)) {
  const std::string where = options_.bind_address + ":" + std::to_string(options_.port);
  if (options_.workers == 0) throw std::runtime_error("static server: workers must be at least 1");
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(options_.port);
  if (::inet_pton(AF_INET, options_.bind_address.c_str(), &addr.sin_addr) != 1) {
    throw std::runtime_error("static server: bind address '" + options_.bind_address +
                             "' is not an IPv4 address");
  }
  listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (listen_fd_ < 0)
    throw std::runtime_error("static server: socket() failed: " + std::string(std::strerror(errno)));
  const int one = 1;
  ::setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      ::listen(listen_fd_, 64) != 0) {
    const int err = errno;
    ::close(listen_fd_);
    throw std::runtime_error("static server: cannot listen on " + where + ": " + std::strerror(err));
  }
  socklen_t len = sizeof addr;
  ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  port_ = ntohs(addr.sin_port);
}

StaticServer::~StaticServer() {
  stop();
  ::close(listen_fd_);
}

std::string StaticServer::url() const {
  return "http://" + options_.bind_address + ":" + std::to_string(port_) + "/";
}

void StaticServer::start() {
  if (!workers_.empty()) return;
  for (std::size_t i = 0; i < options_.workers; ++i) workers_.emplace_back([this] { worker_loop(); });
}

void StaticServer::stop() {
  if (stopping_.exchange(true)) return;
  ::shutdown(listen_fd_, SHUT_RDWR);  // wakes every accept()
  {
    const std::lock_guard lock(clients_mutex_);
    for (const int fd : clients_) ::shutdown(fd, SHUT_RDWR);
  }
  for (auto& worker : workers_) worker.join();
  workers_.clear();
}

void StaticServer::worker_loop() {
  while (!stopping_.load()) {
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) {
      if (errno == EINTR || errno == ECONNABORTED) continue;
      if (stopping_.load()) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));  // EMFILE and the like: back off, retry
      continue;
    }
    {
      const std::lock_guard lock(clients_mutex_);
      clients_.insert(fd);
    }
    if (!stopping_.load()) {
      handle_connection(fd);
      linger_close(fd);
    }
    {
      const std::lock_guard lock(clients_mutex_);
      clients_.erase(fd);
    }
    ::close(fd);
  }
}

void StaticServer::handle_connection(int fd) {
  timeval tv{options_.receive_timeout_ms / 1000, (options_.receive_timeout_ms % 1000) * 1000};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  std::string request;
  std::array<char, 2048> chunk{};
  while (request.find("\r\n\r\n") == std::string::npos) {
    if (request.size() > options_.max_request_bytes) {
      ++requests_;
      send_error(fd, 431, false);
      return;
    }
    const ssize_t n = ::recv(fd, chunk.data(), chunk.size(), 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;  // closed, timed out or stopped before a full request: nothing to answer
    request.append(chunk.data(), static_cast<std::size_t>(n));
  }
  ++requests_;
  const std::string_view line = std::string_view(request).substr(0, request.find("\r\n"));
  const std::size_t sp1 = line.find(' ');
  const std::size_t sp2 = sp1 == std::string_view::npos ? sp1 : line.find(' ', sp1 + 1);
  if (sp2 == std::string_view::npos || line.find(' ', sp2 + 1) != std::string_view::npos) {
    send_error(fd, 400, false);
    return;
  }
  const std::string_view method = line.substr(0, sp1);
  const std::string_view target = line.substr(sp1 + 1, sp2 - sp1 - 1);
  const std::string_view version = line.substr(sp2 + 1);
  const bool head_only = method == "HEAD";
  if (!version.starts_with("HTTP/1.")) {
    send_error(fd, version.starts_with("HTTP/") ? 505 : 400, head_only);
    return;
  }
  if (method != "GET" && !head_only) {
    send_error(fd, 405, false, "Allow: GET, HEAD\r\n");
    return;
  }
  const ResolvedTarget resolved = resolve_target(options_, target);
  if (resolved.status != 200) {
    send_error(fd, resolved.status, head_only);
  } else if (!resolved.redirect.empty()) {
    send_error(fd, 301, head_only, "Location: " + resolved.redirect + "\r\n");
  } else if (std::error_code ec; fs::is_directory(resolved.path, ec)) {
    send_response(fd, 200, "application/json", directory_listing_json(resolved.path), head_only);
  } else {
    send_file(fd, resolved.path, head_only);
  }
}

std::unique_ptr<StaticServer> start_dashboard_server(const StaticServerOptions& options, std::ostream& out) {
  std::error_code ec;
  if (!fs::is_regular_file(options.dashboard_dir / "index.html", ec)) {
    throw std::runtime_error("--dashboard: " + (options.dashboard_dir / "index.html").string() +
                             " not found (build the speleo_dashboard target, which needs node and npm)");
  }
  if (options.export_dir.empty()) throw std::runtime_error("--export: no export folder to serve");
  if (!fs::is_directory(options.export_dir, ec)) {
    out << "dashboard: warning: export folder " << options.export_dir.string() << " does not exist (yet)\n";
  }
  auto server = std::make_unique<StaticServer>(options);
  server->start();
  out << "dashboard: " << server->url() << "?export=/export/ (page " << options.dashboard_dir.string()
      << ", export folder " << options.export_dir.string() << ")" << std::endl;
  return server;
}

}  // namespace speleo::mothership
