#include "speleo/sim/procedural_cave.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <unordered_map>
#include <vector>

#include "speleo/io/read_error.hpp"

namespace speleo::sim {
namespace {

constexpr double kStep = 2.0;       // centreline step, metres
constexpr double kAspect = 0.75;    // vertical / horizontal extent of a passage
constexpr double kBlend = 0.6;      // smooth-min radius where tunnels meet, metres
constexpr int kBlock = 8;           // grid points per block side
constexpr double kMaxPitch = 0.16;  // rad

/// SplitMix64: a small, fully specified generator (same numbers on every platform).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  double normal() {
    const double u1 = std::max(uniform(), 1e-300);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * uniform());
  }

 private:
  std::uint64_t state_;
};

std::uint64_t hash3(std::int64_t x, std::int64_t y, std::int64_t z, std::uint64_t seed) {
  std::uint64_t h = seed ^ 0x51ED270B27A1F2C3ull;
  for (std::int64_t v : {x, y, z}) {
    h ^= static_cast<std::uint64_t>(v) + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
    h *= 0xFF51AFD7ED558CCDull;
    h ^= h >> 33;
  }
  return h;
}

double lattice(std::int64_t x, std::int64_t y, std::int64_t z, std::uint64_t seed) {
  return static_cast<double>(hash3(x, y, z, seed) >> 11) * 0x1.0p-52 - 1.0;  // [-1, 1)
}

double value_noise(const Eigen::Vector3d& p, std::uint64_t seed) {
  const Eigen::Vector3d f = p.array().floor();
  const auto ix = static_cast<std::int64_t>(f.x()), iy = static_cast<std::int64_t>(f.y()),
             iz = static_cast<std::int64_t>(f.z());
  Eigen::Vector3d t = p - f;
  t = t.array() * t.array() * (3.0 - 2.0 * t.array());
  double c[2][2][2];
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int d = 0; d < 2; ++d) c[a][b][d] = lattice(ix + a, iy + b, iz + d, seed);
  auto lerp = [](double u, double v, double w) { return u + (v - u) * w; };
  const double x00 = lerp(c[0][0][0], c[1][0][0], t.x()), x10 = lerp(c[0][1][0], c[1][1][0], t.x());
  const double x01 = lerp(c[0][0][1], c[1][0][1], t.x()), x11 = lerp(c[0][1][1], c[1][1][1], t.x());
  return lerp(lerp(x00, x10, t.y()), lerp(x01, x11, t.y()), t.z());
}

/// Fractal noise in [-1, 1]: features of about 2.5 m, 1.2 m and 0.6 m.
double fbm(const Eigen::Vector3d& p, std::uint64_t seed) {
  return (value_noise(p / 2.5, seed) * 0.57 + value_noise(p / 1.2, seed + 1) * 0.29 +
          value_noise(p / 0.6, seed + 2) * 0.14);
}

double smooth_min(double a, double b, double k) {
  const double h = std::clamp(0.5 + 0.5 * (b - a) / k, 0.0, 1.0);
  return b + (a - b) * h - k * h * (1.0 - h);
}

struct Node {
  Eigen::Vector3d p;
  double radius;  // horizontal half-width
  double yaw;
};

/// A capsule between two nodes (radius interpolated) or an ellipsoid chamber.
struct Element {
  bool chamber = false;
  Eigen::Vector3d a = Eigen::Vector3d::Zero();  // capsule start; chamber centre
  Eigen::Vector3d b = Eigen::Vector3d::Zero();  // capsule end
  double ra = 0, rb = 0;  // capsule radii; chamber: horizontal semi-axis in ra, vertical in rb
  Eigen::Vector3d lo = Eigen::Vector3d::Zero();  // inflated bounds
  Eigen::Vector3d hi = Eigen::Vector3d::Zero();

  [[nodiscard]] double max_radius() const { return std::max(ra, rb); }

  /// Signed distance-like value (negative inside) and the local radius.
  [[nodiscard]] double distance(const Eigen::Vector3d& p, double& local_r) const {
    if (chamber) {
      const Eigen::Vector3d q = p - a;
      const Eigen::Vector3d s(q.x() / ra, q.y() / ra, q.z() / rb);
      local_r = ra;
      return (s.norm() - 1.0) * rb;
    }
    const Eigen::Vector3d ab = b - a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    Eigen::Vector3d d = p - (a + t * ab);
    d.z() /= kAspect;
    local_r = ra + (rb - ra) * t;
    return d.norm() - local_r;
  }
};

std::vector<Node> walk(Rng& rng, Eigen::Vector3d start, double yaw, double start_radius, double length,
                       const ProceduralCaveOptions& o, std::uint64_t width_seed) {
  std::vector<Node> nodes;
  const int steps = std::max(1, static_cast<int>(std::round(length / kStep)));
  double pitch = 0.0, turn = 0.0;
  const double wmin = o.min_width_m, wmax = o.max_width_m;
  Eigen::Vector3d p = start;
  for (int i = 0; i <= steps; ++i) {
    // Width: smooth 1-D noise along the tunnel, skewed towards narrower passages.
    const double s = i * kStep;
    const double n = 0.5 + 0.5 * (0.7 * value_noise(Eigen::Vector3d(s / 24.0, 0.0, 0.0), width_seed) +
                                  0.3 * value_noise(Eigen::Vector3d(s / 9.0, 5.0, 0.0), width_seed));
    double r = 0.5 * (wmin + (wmax - wmin) * std::pow(std::clamp(n, 0.0, 1.0), 1.6));
    // Blend in from the start radius over the first 8 m.
    const double w = std::min(1.0, s / 8.0);
    r = (1.0 - w) * start_radius + w * r;
    nodes.push_back({p, r, yaw});
    turn = std::clamp(0.8 * turn + 0.12 * rng.normal(), -0.35, 0.35);
    yaw += turn;
    pitch = std::clamp(0.85 * pitch + 0.05 * rng.normal(), -kMaxPitch, kMaxPitch);
    p += kStep *
         Eigen::Vector3d(std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch), std::sin(pitch));
  }
  return nodes;
}

using Key = std::int64_t;
Key block_key(std::int64_t bx, std::int64_t by, std::int64_t bz) {
  constexpr std::int64_t off = 1 << 20;
  return ((bx + off) << 42) | ((by + off) << 21) | (bz + off);
}

struct Block {
  std::vector<std::uint32_t> elements;
  std::vector<float> values;  // kBlock^3, x fastest
};

class Field {
 public:
  Field(std::vector<Element> elements, double cell, double roughness, std::uint64_t seed)
      : elements_(std::move(elements)), h_(cell), roughness_(roughness), seed_(seed) {}

  void allocate() {
    const double bs = h_ * kBlock;
    for (std::uint32_t e = 0; e < elements_.size(); ++e) {
      const Element& el = elements_[e];
      const Eigen::Vector3i lo = (el.lo / bs).array().floor().cast<int>();
      const Eigen::Vector3i hi = (el.hi / bs).array().floor().cast<int>();
      for (int x = lo.x(); x <= hi.x(); ++x)
        for (int y = lo.y(); y <= hi.y(); ++y)
          for (int z = lo.z(); z <= hi.z(); ++z) blocks_[block_key(x, y, z)].elements.push_back(e);
    }
  }

  void evaluate() {
    for (auto& [key, block] : blocks_) {
      const std::int64_t bz = (key & ((1 << 21) - 1)) - (1 << 20);
      const std::int64_t by = ((key >> 21) & ((1 << 21) - 1)) - (1 << 20);
      const std::int64_t bx = (key >> 42) - (1 << 20);
      block.values.resize(kBlock * kBlock * kBlock);
      for (int k = 0; k < kBlock; ++k)
        for (int j = 0; j < kBlock; ++j)
          for (int i = 0; i < kBlock; ++i) {
            const Eigen::Vector3d p = point(bx * kBlock + i, by * kBlock + j, bz * kBlock + k);
            block.values[static_cast<std::size_t>((k * kBlock + j) * kBlock + i)] =
                static_cast<float>(value_at(p, block.elements));
          }
    }
  }

  [[nodiscard]] Eigen::Vector3d point(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return Eigen::Vector3d(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)) * h_;
  }

  /// Field value at grid point (i, j, k); +inf (rock) outside every block.
  [[nodiscard]] float at(std::int64_t i, std::int64_t j, std::int64_t k) const {
    const auto fl = [](std::int64_t v) { return v >= 0 ? v / kBlock : -((-v + kBlock - 1) / kBlock); };
    const std::int64_t bx = fl(i), by = fl(j), bz = fl(k);
    const Key key = block_key(bx, by, bz);
    if (key != last_key_) {
      auto it = blocks_.find(key);
      last_key_ = key;
      last_ = it == blocks_.end() ? nullptr : &it->second;
    }
    if (last_ == nullptr) return std::numeric_limits<float>::infinity();
    const auto li = static_cast<int>(i - bx * kBlock), lj = static_cast<int>(j - by * kBlock),
               lk = static_cast<int>(k - bz * kBlock);
    return last_->values[static_cast<std::size_t>((lk * kBlock + lj) * kBlock + li)];
  }

  [[nodiscard]] const std::unordered_map<Key, Block>& blocks() const { return blocks_; }
  [[nodiscard]] double cell() const { return h_; }

 private:
  [[nodiscard]] double value_at(const Eigen::Vector3d& p, const std::vector<std::uint32_t>& ids) const {
    double f = std::numeric_limits<double>::infinity();
    double best = std::numeric_limits<double>::infinity();
    double local_r = 1.0;
    for (std::uint32_t id : ids) {
      double r = 0.0;
      const double d = elements_[id].distance(p, r);
      if (d < best) {
        best = d;
        local_r = r;
      }
      f = std::isinf(f) ? d : smooth_min(f, d, kBlend);
    }
    return f + roughness_ * local_r * fbm(p, seed_);
  }

  std::vector<Element> elements_;
  double h_;
  double roughness_;
  std::uint64_t seed_;
  std::unordered_map<Key, Block> blocks_;
  mutable Key last_key_ = std::numeric_limits<Key>::min();
  mutable const Block* last_ = nullptr;
};

struct CellKeyHash {
  std::size_t operator()(const std::array<std::int64_t, 3>& c) const {
    return static_cast<std::size_t>(hash3(c[0], c[1], c[2], 0));
  }
};

/// Surface nets over the field: one vertex per cell the surface crosses, one quad per crossed edge.
TriangleMesh surface_nets(const Field& field) {
  TriangleMesh mesh;
  std::unordered_map<std::array<std::int64_t, 3>, std::uint32_t, CellKeyHash> cell_vertex;
  static constexpr int kEdges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                                        {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  auto vertex_of = [&](std::int64_t i, std::int64_t j, std::int64_t k) -> std::uint32_t {
    const std::array<std::int64_t, 3> key{i, j, k};
    if (auto it = cell_vertex.find(key); it != cell_vertex.end()) return it->second;
    float v[8];
    for (int c = 0; c < 8; ++c) v[c] = field.at(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int n = 0;
    for (const auto& e : kEdges) {
      const float a = v[e[0]], b = v[e[1]];
      if ((a < 0) == (b < 0)) continue;
      const Eigen::Vector3d pa((e[0] & 1), (e[0] >> 1) & 1, (e[0] >> 2) & 1);
      const Eigen::Vector3d pb((e[1] & 1), (e[1] >> 1) & 1, (e[1] >> 2) & 1);
      double t = 0.5;
      if (std::isfinite(a) && std::isfinite(b))
        t = std::clamp(static_cast<double>(a) / (a - b), 0.0, 1.0);
      else
        t = std::isfinite(a) ? 1.0 : 0.0;
      sum += pa + t * (pb - pa);
      ++n;
    }
    const Eigen::Vector3d local = n > 0 ? Eigen::Vector3d(sum / n) : Eigen::Vector3d::Constant(0.5);
    const std::uint32_t id = mesh.add_vertex(field.point(i, j, k) + local * field.cell());
    cell_vertex.emplace(key, id);
    return id;
  };
  auto quad = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d, bool flip) {
    if (flip) std::swap(b, d);
    mesh.triangles.push_back({a, b, c});
    mesh.triangles.push_back({a, c, d});
  };
  // Visit blocks in a fixed order so that the mesh does not depend on hash-map iteration order.
  std::vector<Key> keys;
  keys.reserve(field.blocks().size());
  for (const auto& kv : field.blocks()) keys.push_back(kv.first);
  std::sort(keys.begin(), keys.end());
  for (Key key : keys) {
    const std::int64_t bz = (key & ((1 << 21) - 1)) - (1 << 20);
    const std::int64_t by = ((key >> 21) & ((1 << 21) - 1)) - (1 << 20);
    const std::int64_t bx = (key >> 42) - (1 << 20);
    for (int lk = 0; lk < kBlock; ++lk)
      for (int lj = 0; lj < kBlock; ++lj)
        for (int li = 0; li < kBlock; ++li) {
          const std::int64_t i = bx * kBlock + li, j = by * kBlock + lj, k = bz * kBlock + lk;
          const float f0 = field.at(i, j, k);
          const bool in0 = f0 < 0;
          // Edge along x: cells (i, j-1..j, k-1..k); ccw order gives normal +x.
          if (const bool in1 = field.at(i + 1, j, k) < 0; in0 != in1) {
            quad(vertex_of(i, j, k), vertex_of(i, j - 1, k), vertex_of(i, j - 1, k - 1),
                 vertex_of(i, j, k - 1), !in1);
          }
          if (const bool in1 = field.at(i, j + 1, k) < 0; in0 != in1) {
            quad(vertex_of(i, j, k), vertex_of(i, j, k - 1), vertex_of(i - 1, j, k - 1),
                 vertex_of(i - 1, j, k), !in1);
          }
          if (const bool in1 = field.at(i, j, k + 1) < 0; in0 != in1) {
            quad(vertex_of(i, j, k), vertex_of(i - 1, j, k), vertex_of(i - 1, j - 1, k),
                 vertex_of(i, j - 1, k), !in1);
          }
        }
  }
  return mesh;
}

void inflate(Element& e, double margin) {
  if (e.chamber) {
    const Eigen::Vector3d r(e.ra, e.ra, e.rb);
    e.lo = e.a - r - Eigen::Vector3d::Constant(margin);
    e.hi = e.a + r + Eigen::Vector3d::Constant(margin);
  } else {
    const double r = std::max(e.ra, e.rb) + margin;
    e.lo = e.a.cwiseMin(e.b) - Eigen::Vector3d::Constant(r);
    e.hi = e.a.cwiseMax(e.b) + Eigen::Vector3d::Constant(r);
  }
}

double parse_number(const std::string& key, const std::string& value) {
  char* end = nullptr;
  const double v = std::strtod(value.c_str(), &end);
  if (value.empty() || *end != '\0' || !std::isfinite(v)) {
    throw io::ReadError("procedural", key + ": '" + value + "' is not a number");
  }
  return v;
}

}  // namespace

void ProceduralCaveOptions::validate() const {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("procedural cave: " + what);
  };
  require(std::isfinite(length_m) && length_m >= 10.0 && length_m <= 2000.0, "length must be in 10..2000 m");
  require(branches >= 0 && branches <= 64, "branches must be in 0..64");
  require(chambers >= 0 && chambers <= 64, "chambers must be in 0..64");
  require(std::isfinite(min_width_m) && min_width_m >= 0.5, "min_width must be >= 0.5 m");
  require(std::isfinite(max_width_m) && max_width_m >= min_width_m && max_width_m <= 50.0,
          "max_width must be in min_width..50 m");
  require(std::isfinite(roughness) && roughness >= 0.0 && roughness <= 0.4, "roughness must be in 0..0.4");
  require(std::isfinite(cell_m) && (cell_m == 0.0 || (cell_m >= 0.05 && cell_m <= min_width_m / 2.0)),
          "cell must be 0 (automatic) or in 0.05..min_width/2 m");
}

std::string ProceduralCaveOptions::to_spec() const {
  std::ostringstream os;
  os << "procedural:seed=" << seed << ",length=" << length_m << ",branches=" << branches
     << ",chambers=" << chambers << ",min_width=" << min_width_m << ",max_width=" << max_width_m
     << ",roughness=" << roughness;
  if (cell_m > 0.0) os << ",cell=" << cell_m;
  return os.str();
}

bool is_procedural_spec(const std::string& spec) {
  return spec == "procedural" || spec.rfind("procedural:", 0) == 0;
}

ProceduralCaveOptions parse_procedural_spec(const std::string& spec) {
  if (!is_procedural_spec(spec))
    throw io::ReadError("procedural", "spec '" + spec + "' does not start with 'procedural'");
  ProceduralCaveOptions o;
  if (spec.size() > std::string("procedural:").size()) {
    std::stringstream ss(spec.substr(std::string("procedural:").size()));
    std::string item;
    while (std::getline(ss, item, ',')) {
      const auto eq = item.find('=');
      if (eq == std::string::npos) throw io::ReadError("procedural", "'" + item + "': expected key=value");
      const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
      const double v = parse_number(key, value);
      auto whole = [&] {
        if (v != std::floor(v) || v < 0 || v > 1e18)
          throw io::ReadError("procedural", key + ": '" + value + "' is not a whole number >= 0");
        return v;
      };
      if (key == "seed")
        o.seed = static_cast<std::uint64_t>(whole());
      else if (key == "length")
        o.length_m = v;
      else if (key == "branches")
        o.branches = static_cast<int>(std::min(whole(), 1e6));
      else if (key == "chambers")
        o.chambers = static_cast<int>(std::min(whole(), 1e6));
      else if (key == "min_width")
        o.min_width_m = v;
      else if (key == "max_width")
        o.max_width_m = v;
      else if (key == "roughness")
        o.roughness = v;
      else if (key == "cell")
        o.cell_m = v;
      else {
        throw io::ReadError("procedural", key +
                                              ": unknown key (seed, length, branches, chambers, min_width, "
                                              "max_width, roughness, cell)");
      }
    }
  }
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    throw io::ReadError("procedural", e.what());
  }
  return o;
}

World generate_cave(const ProceduralCaveOptions& o) {
  o.validate();
  Rng rng(o.seed);
  const double cell = o.cell_m > 0.0 ? o.cell_m : std::min(0.4, o.min_width_m / 3.0);
  std::vector<std::vector<Node>> tunnels;
  const double main_len = o.branches > 0 ? 0.5 * o.length_m : o.length_m;
  const double start_r = std::clamp(1.5, 0.5 * o.min_width_m, 0.5 * o.max_width_m);
  tunnels.push_back(walk(rng, Eigen::Vector3d::Zero(), 0.0, start_r, main_len, o, o.seed * 31 + 1));
  const double branch_len = o.branches > 0 ? (o.length_m - main_len) / o.branches : 0.0;
  for (int b = 0; b < o.branches; ++b) {
    // Branch off a random node of an earlier tunnel, away from the start and the parent's end.
    const auto& parent = tunnels[static_cast<std::size_t>(rng.next() % tunnels.size())];
    const std::size_t n = parent.size();
    const std::size_t lo = std::min<std::size_t>(n - 1, 5), hi = n > lo + 2 ? n - 2 : lo;
    const Node& at = parent[lo + static_cast<std::size_t>(rng.next() % (hi - lo + 1))];
    const double side = (rng.next() & 1) ? 1.0 : -1.0;
    const double yaw = at.yaw + side * rng.uniform(0.6, 1.57);
    tunnels.push_back(walk(rng, at.p, yaw, std::min(at.radius, 0.5 * o.max_width_m),
                           std::max(branch_len, kStep), o, o.seed * 31 + 2 + static_cast<std::uint64_t>(b)));
  }
  std::vector<Element> elements;
  World world;
  for (const auto& t : tunnels) {
    for (std::size_t i = 0; i + 1 < t.size(); ++i) {
      Element e;
      e.a = t[i].p;
      e.b = t[i + 1].p;
      e.ra = t[i].radius;
      e.rb = t[i + 1].radius;
      elements.push_back(e);
    }
    for (const auto& node : t) world.interior_points.push_back(node.p);
  }
  for (int c = 0; c < o.chambers; ++c) {
    const auto& t = tunnels[static_cast<std::size_t>(rng.next() % tunnels.size())];
    const Node& at = t[std::min(t.size() - 1, 3 + static_cast<std::size_t>(rng.next() % t.size()))];
    Element e;
    e.chamber = true;
    e.a = at.p;
    e.ra = std::max(at.radius * 1.2, 0.5 * o.max_width_m * rng.uniform(0.8, 1.5));
    e.rb = e.ra * rng.uniform(0.45, 0.7);
    e.rb = std::max(e.rb, at.radius * kAspect);
    elements.push_back(e);
  }
  for (Element& e : elements) inflate(e, e.max_radius() * o.roughness + 3.0 * cell + kBlend);
  Field field(std::move(elements), cell, o.roughness, o.seed ^ 0xC0FFEEull);
  field.allocate();
  field.evaluate();
  world.mesh = surface_nets(field);
  world.source = o.to_spec();
  world.models.push_back({"procedural_cave", ModelStatus::loaded, world.mesh.triangle_count(), o.to_spec()});
  return world;
}

}  // namespace speleo::sim
