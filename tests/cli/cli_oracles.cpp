#include "cli_oracles.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>

#include "test_env.hpp"

namespace speleo::cli_test {

std::filesystem::path gmm_binary() {
  return test::binary_dir() / "tools" / "speleo-gmm";
}

std::string CliRun::transcript() const {
  return "exit " + std::to_string(exit_code) + "\n--- stdout ---\n" + out + "\n--- stderr ---\n" + err;
}

namespace {

std::filesystem::path temp_capture(const char* what) {
  std::string tmpl =
      (std::filesystem::temp_directory_path() / ("speleo-cli-" + std::string(what) + "-XXXXXX")).string();
  const int fd = mkstemp(tmpl.data());
  if (fd < 0) throw std::runtime_error("run_gmm: mkstemp failed");
  close(fd);
  return tmpl;
}

}  // namespace

CliRun run_gmm(const std::vector<std::string>& args, unsigned timeout_s) {
  const std::filesystem::path out_path = temp_capture("out");
  const std::filesystem::path err_path = temp_capture("err");
  std::vector<std::string> argv{gmm_binary().string()};
  argv.insert(argv.end(), args.begin(), args.end());
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("run_gmm: fork failed");
  if (pid == 0) {
    const int out_fd = open(out_path.c_str(), O_WRONLY | O_TRUNC);
    const int err_fd = open(err_path.c_str(), O_WRONLY | O_TRUNC);
    if (out_fd < 0 || err_fd < 0) _exit(126);
    dup2(out_fd, STDOUT_FILENO);
    dup2(err_fd, STDERR_FILENO);
    close(out_fd);
    close(err_fd);
    std::vector<char*> raw;
    for (auto& a : argv) raw.push_back(a.data());
    raw.push_back(nullptr);
    alarm(timeout_s);  // survives exec: a hung child dies of SIGALRM
    execv(raw[0], raw.data());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error("run_gmm: waitpid failed");
  }
  CliRun run;
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  run.out = test::read_file(out_path);
  run.err = test::read_file(err_path);
  std::filesystem::remove(out_path);
  std::filesystem::remove(err_path);
  return run;
}

nlohmann::json load_json(const std::filesystem::path& path) {
  try {
    return nlohmann::json::parse(test::read_file(path));
  } catch (const std::exception& e) {
    ADD_FAILURE() << path << ": " << e.what();
    return nullptr;
  }
}

namespace {

std::vector<double> numbers(const nlohmann::json& j, std::size_t expected, const std::string& where) {
  std::vector<double> v;
  if (!j.is_array() || j.size() != expected) {
    ADD_FAILURE() << where << ": expected an array of " << expected << " numbers, got " << j.dump();
    return std::vector<double>(expected, 0.0);
  }
  for (const auto& x : j) {
    if (!x.is_number()) ADD_FAILURE() << where << ": not a number: " << x.dump();
    v.push_back(x.is_number() ? x.get<double>() : 0.0);
  }
  return v;
}

std::vector<std::string> keys_of(const nlohmann::json& j) {
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  std::sort(keys.begin(), keys.end());
  return keys;
}

}  // namespace

MapFile load_map_checked(const std::filesystem::path& path) {
  MapFile map;
  const nlohmann::json j = load_json(path);
  if (!j.is_object()) {
    ADD_FAILURE() << path << ": not a JSON object";
    return map;
  }
  EXPECT_EQ(keys_of(j), (std::vector<std::string>{"components", "pose", "support"})) << path;
  if (j.contains("support") && j["support"].is_number_unsigned()) {
    map.support = j["support"].get<std::uint64_t>();
  } else {
    ADD_FAILURE() << path << ": support is not a non-negative integer";
  }
  if (j.contains("pose")) map.pose = numbers(j["pose"], 6, "pose");
  if (!j.contains("components") || !j["components"].is_array()) {
    ADD_FAILURE() << path << ": components is not an array";
    return map;
  }
  for (std::size_t k = 0; k < j["components"].size(); ++k) {
    const nlohmann::json& c = j["components"][k];
    const std::string where = "components[" + std::to_string(k) + "]";
    if (!c.is_object()) {
      ADD_FAILURE() << where << ": not an object";
      continue;
    }
    EXPECT_EQ(keys_of(c), (std::vector<std::string>{"cov", "mean", "weight"})) << where;
    Component g;
    if (c.contains("weight") && c["weight"].is_number()) {
      g.weight = c["weight"].get<double>();
    } else {
      ADD_FAILURE() << where << ".weight: not a number";
    }
    if (c.contains("mean")) {
      const auto m = numbers(c["mean"], 3, where + ".mean");
      g.mean = Eigen::Vector3d(m[0], m[1], m[2]);
    }
    if (c.contains("cov")) {
      const auto s = numbers(c["cov"], 6, where + ".cov");
      g.cov << s[0], s[1], s[2], s[1], s[3], s[4], s[2], s[4], s[5];
    }
    map.components.push_back(g);
  }
  return map;
}

double naive_mean_log_likelihood(const MapFile& map, const std::vector<Eigen::Vector3f>& points) {
  struct Term {
    Eigen::Vector3d mean;
    Eigen::Matrix3d l;  // Sigma = L L^T
    double log_norm;
  };
  std::vector<Term> terms;
  for (const Component& g : map.components) {
    const Eigen::LLT<Eigen::Matrix3d> llt(g.cov);
    if (llt.info() != Eigen::Success) {
      ADD_FAILURE() << "a covariance in the map is not positive definite";
      return std::numeric_limits<double>::quiet_NaN();
    }
    const Eigen::Matrix3d l = llt.matrixL();
    const double log_det = 2.0 * (std::log(l(0, 0)) + std::log(l(1, 1)) + std::log(l(2, 2)));
    terms.push_back({g.mean, l, std::log(g.weight) - 1.5 * std::log(2.0 * M_PI) - 0.5 * log_det});
  }
  double sum = 0.0;
  std::vector<double> logs(terms.size());
  for (const Eigen::Vector3f& pf : points) {
    const Eigen::Vector3d p = pf.cast<double>();
    double top = -std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < terms.size(); ++k) {
      const Eigen::Vector3d z = terms[k].l.triangularView<Eigen::Lower>().solve(p - terms[k].mean);
      logs[k] = terms[k].log_norm - 0.5 * z.squaredNorm();
      top = std::max(top, logs[k]);
    }
    double acc = 0.0;
    for (const double v : logs) acc += std::exp(v - top);
    sum += top + std::log(acc);
  }
  return sum / static_cast<double>(points.size());
}

Moments mixture_moments(const MapFile& map) {
  Moments m{Eigen::Vector3d::Zero(), Eigen::Matrix3d::Zero()};
  double total = 0.0;
  for (const Component& g : map.components) total += g.weight;
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  for (const Component& g : map.components) {
    const double w = g.weight / total;
    m.mean += w * g.mean;
    second += w * (g.cov + g.mean * g.mean.transpose());
  }
  m.cov = second - m.mean * m.mean.transpose();
  return m;
}

std::vector<Eigen::Vector3f> read_ply_vertices(const std::filesystem::path& path) {
  const std::string bytes = test::read_file(path);
  const std::string end = "end_header\n";
  const std::size_t header_end = bytes.find(end);
  if (bytes.rfind("ply\n", 0) != 0 || header_end == std::string::npos) {
    ADD_FAILURE() << path << ": not a PLY file";
    return {};
  }
  std::istringstream header(bytes.substr(0, header_end));
  std::vector<std::string> properties;
  std::size_t count = 0;
  int elements = 0;
  bool little_endian = false;
  for (std::string line; std::getline(header, line);) {
    std::istringstream words(line);
    std::string word;
    words >> word;
    if (word == "format") {
      std::string format;
      words >> format;
      little_endian = format == "binary_little_endian";
    } else if (word == "element") {
      std::string name;
      words >> name >> count;
      ++elements;
      EXPECT_EQ(name, "vertex") << path;
    } else if (word == "property") {
      std::string type, name;
      words >> type >> name;
      properties.push_back(type + " " + name);
    }
  }
  EXPECT_TRUE(little_endian) << path << ": expected binary_little_endian";
  EXPECT_EQ(elements, 1) << path;
  EXPECT_EQ(properties, (std::vector<std::string>{"float x", "float y", "float z"})) << path;
  const std::size_t data = header_end + end.size();
  EXPECT_EQ(bytes.size() - data, 12 * count) << path << ": vertex data does not match the header's count";
  std::vector<Eigen::Vector3f> points(std::min(count, (bytes.size() - data) / 12));
  for (std::size_t i = 0; i < points.size(); ++i) {
    float xyz[3];
    std::memcpy(xyz, bytes.data() + data + 12 * i, 12);
    points[i] = Eigen::Vector3f(xyz[0], xyz[1], xyz[2]);
  }
  return points;
}

void write_pcd(const std::filesystem::path& path, const std::vector<Eigen::Vector3f>& points, bool binary) {
  std::ostringstream out;
  out << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n"
      << "COUNT 1 1 1\nWIDTH " << points.size() << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS "
      << points.size() << "\nDATA " << (binary ? "binary" : "ascii") << "\n";
  std::string text = out.str();
  if (binary) {
    const std::size_t at = text.size();
    text.resize(at + 12 * points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      const float xyz[3] = {points[i].x(), points[i].y(), points[i].z()};
      std::memcpy(text.data() + at + 12 * i, xyz, 12);
    }
  } else {
    std::ostringstream rows;
    rows.precision(9);
    for (const auto& p : points) {
      for (int i = 0; i < 3; ++i) {
        if (std::isnan(p[i])) {
          rows << "nan";
        } else {
          rows << p[i];
        }
        rows << (i < 2 ? ' ' : '\n');
      }
    }
    text += rows.str();
  }
  test::write_file(path, text);
}

namespace {

std::uint32_t crc32(const std::string& bytes) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (const unsigned char c : bytes) {
    crc ^= c;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

void put_be32(std::string& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<char>((v >> shift) & 0xFF));
}

void put_chunk(std::string& png, const std::string& type, const std::string& data) {
  put_be32(png, static_cast<std::uint32_t>(data.size()));
  const std::string body = type + data;
  png += body;
  put_be32(png, crc32(body));
}

}  // namespace

void write_png_gray8(const std::filesystem::path& path, int width, int height,
                     const std::vector<std::uint8_t>& pixels) {
  std::string raw;  // filter byte 0 before each row
  for (int v = 0; v < height; ++v) {
    raw.push_back('\0');
    raw.append(reinterpret_cast<const char*>(pixels.data()) + static_cast<std::size_t>(v) * width,
               static_cast<std::size_t>(width));
  }
  std::string z = {'\x78', '\x01'};
  for (std::size_t at = 0; at < raw.size() || at == 0;) {
    const std::size_t n = std::min<std::size_t>(65535, raw.size() - at);
    const bool last = at + n == raw.size();
    z.push_back(last ? '\x01' : '\x00');
    z.push_back(static_cast<char>(n & 0xFF));
    z.push_back(static_cast<char>(n >> 8));
    z.push_back(static_cast<char>(~n & 0xFF));
    z.push_back(static_cast<char>((~n >> 8) & 0xFF));
    z += raw.substr(at, n);
    at += n;
    if (last) break;
  }
  std::uint32_t a = 1, b = 0;
  for (const unsigned char c : raw) {
    a = (a + c) % 65521;
    b = (b + a) % 65521;
  }
  put_be32(z, (b << 16) | a);
  std::string ihdr;
  put_be32(ihdr, static_cast<std::uint32_t>(width));
  put_be32(ihdr, static_cast<std::uint32_t>(height));
  ihdr += std::string{'\x08', '\x00', '\x00', '\x00', '\x00'};  // 8-bit, greyscale, no interlace
  std::string png = "\x89PNG\r\n\x1a\n";
  put_chunk(png, "IHDR", ihdr);
  put_chunk(png, "IDAT", z);
  put_chunk(png, "IEND", "");
  test::write_file(path, png);
}

namespace {

// LZF (liblzf's lzf_decompress), as PCL's binary_compressed uses it.
std::string lzf_decompress(const unsigned char* in, std::size_t n, std::size_t out_size) {
  std::string out;
  out.reserve(out_size);
  std::size_t i = 0;
  while (i < n) {
    const unsigned ctrl = in[i++];
    if (ctrl < 32) {
      const std::size_t len = ctrl + 1;
      if (i + len > n) throw std::runtime_error("lzf: literal run past the end");
      out.append(reinterpret_cast<const char*>(in + i), len);
      i += len;
    } else {
      std::size_t len = ctrl >> 5;
      if (len == 7) len += in[i++];
      const std::size_t back = ((ctrl & 0x1F) << 8) + in[i++] + 1;
      if (back > out.size()) throw std::runtime_error("lzf: back reference before the start");
      len += 2;
      const std::size_t from = out.size() - back;
      for (std::size_t k = 0; k < len; ++k) out.push_back(out[from + k]);
    }
  }
  if (out.size() != out_size) throw std::runtime_error("lzf: wrong decompressed size");
  return out;
}

}  // namespace

RawCloud read_compressed_pcd(const std::filesystem::path& path) {
  const std::string bytes = test::read_file(path);
  std::istringstream in(bytes);
  RawCloud cloud;
  std::vector<std::string> fields;
  std::vector<std::size_t> sizes, counts;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key == "FIELDS") {
      for (std::string w; words >> w;) fields.push_back(w);
    } else if (key == "SIZE") {
      for (std::size_t v; words >> v;) sizes.push_back(v);
    } else if (key == "COUNT") {
      for (std::size_t v; words >> v;) counts.push_back(v);
    } else if (key == "WIDTH") {
      words >> cloud.width;
    } else if (key == "HEIGHT") {
      words >> cloud.height;
    } else if (key == "DATA") {
      std::string kind;
      words >> kind;
      if (kind != "binary_compressed") throw std::runtime_error(path.string() + ": not binary_compressed");
      break;
    }
  }
  if (fields.size() < 3 || fields[0] != "x" || fields[1] != "y" || fields[2] != "z" ||
      sizes.size() != fields.size() || counts.size() != fields.size() || sizes[0] != 4 || sizes[1] != 4 ||
      sizes[2] != 4) {
    throw std::runtime_error(path.string() + ": expected float x y z first");
  }
  const std::size_t at = static_cast<std::size_t>(in.tellg());
  std::uint32_t compressed = 0, uncompressed = 0;
  std::memcpy(&compressed, bytes.data() + at, 4);
  std::memcpy(&uncompressed, bytes.data() + at + 4, 4);
  if (at + 8 + compressed > bytes.size()) throw std::runtime_error(path.string() + ": truncated");
  const std::string data =
      lzf_decompress(reinterpret_cast<const unsigned char*>(bytes.data() + at + 8), compressed, uncompressed);
  const std::size_t n = static_cast<std::size_t>(cloud.width) * cloud.height;
  // Fields are stored one after the other (all x, then all y, ...).
  cloud.points.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int axis = 0; axis < 3; ++axis) {
      float value = 0.0f;
      std::memcpy(&value, data.data() + axis * 4 * n + 4 * i, 4);
      cloud.points[i][axis] = value;
    }
  }
  return cloud;
}

std::size_t count_finite(const std::vector<Eigen::Vector3f>& points) {
  return static_cast<std::size_t>(
      std::count_if(points.begin(), points.end(), [](const Eigen::Vector3f& p) { return p.allFinite(); }));
}

std::vector<Eigen::Vector3f> finite_only(const std::vector<Eigen::Vector3f>& points) {
  std::vector<Eigen::Vector3f> out;
  for (const auto& p : points) {
    if (p.allFinite()) out.push_back(p);
  }
  return out;
}

nlohmann::json load_report_checked(const std::filesystem::path& path) {
  const nlohmann::json r = load_json(path);
  EXPECT_TRUE(r.is_object()) << path;
  if (!r.is_object()) return r;
  for (const char* key : {"points", "components", "iterations", "bytes_paper", "bytes_compact"}) {
    EXPECT_TRUE(r.contains(key) && r[key].is_number_unsigned()) << path << ": " << key << " in " << r.dump();
  }
  for (const char* key : {"fit_ms", "mean_log_likelihood"}) {
    EXPECT_TRUE(r.contains(key) && r[key].is_number() && std::isfinite(r[key].get<double>()))
        << path << ": " << key << " in " << r.dump();
  }
  if (r.contains("fit_ms") && r["fit_ms"].is_number()) {
    EXPECT_GE(r["fit_ms"].get<double>(), 0.0);
  }
  return r;
}

double printed_number(const CliRun& run) {
  std::istringstream lines(run.out);
  std::string last;
  for (std::string line; std::getline(lines, line);) {
    if (!line.empty()) last = line;
  }
  std::size_t used = 0;
  double v = std::numeric_limits<double>::quiet_NaN();
  try {
    v = std::stod(last, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0) ADD_FAILURE() << "score printed no number:\n" << run.transcript();
  return v;
}

}  // namespace speleo::cli_test
