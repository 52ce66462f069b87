#include "speleo/baselines/octomap_baseline.hpp"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

namespace speleo::baselines {
namespace {

constexpr unsigned kTreeDepth = 16;
constexpr std::int32_t kKeyOffset = 1 << 15;  // OctoMap's tree_max_val
constexpr std::string_view kFileHeader = "# Octomap OcTree file";

void check_probability(const char* name, double p) {
  if (!(p > 0.0 && p < 1.0))
    throw std::invalid_argument(std::string("OctoMapOptions::") + name + " must lie in (0, 1)");
}

}  // namespace

void OctoMapOptions::validate() const {
  if (!(std::isfinite(resolution) && resolution > 0.0))
    throw std::invalid_argument("OctoMapOptions::resolution must be finite and positive");
  check_probability("prob_hit", prob_hit);
  check_probability("prob_miss", prob_miss);
  check_probability("clamp_min", clamp_min);
  check_probability("clamp_max", clamp_max);
  check_probability("occupied_threshold", occupied_threshold);
  if (!(clamp_min <= clamp_max))
    throw std::invalid_argument("OctoMapOptions::clamp_min must not exceed clamp_max");
  if (std::isnan(max_range) || max_range == 0.0)
    throw std::invalid_argument("OctoMapOptions::max_range must be < 0 (none) or positive");
}

struct OctoMapModel::Impl {
  std::unique_ptr<octomap::OcTree> tree;
  double max_range = -1.0;
};

OctoMapModel::OctoMapModel(const OctoMapOptions& options) : impl_(std::make_unique<Impl>()) {
  options.validate();
  impl_->tree = std::make_unique<octomap::OcTree>(options.resolution);
  impl_->tree->setProbHit(options.prob_hit);
  impl_->tree->setProbMiss(options.prob_miss);
  impl_->tree->setClampingThresMin(options.clamp_min);
  impl_->tree->setClampingThresMax(options.clamp_max);
  impl_->tree->setOccupancyThres(options.occupied_threshold);
  impl_->max_range = options.max_range;
}

OctoMapModel::OctoMapModel(FromImpl, std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
OctoMapModel::~OctoMapModel() = default;
OctoMapModel::OctoMapModel(OctoMapModel&&) noexcept = default;
OctoMapModel& OctoMapModel::operator=(OctoMapModel&&) noexcept = default;

void OctoMapModel::insert_scan(const Eigen::Vector3f& origin, std::span<const Eigen::Vector3f> points) {
  octomap::Pointcloud cloud;
  cloud.reserve(points.size());
  for (const auto& p : points) {
    if (p.allFinite()) cloud.push_back(p.x(), p.y(), p.z());
  }
  impl_->tree->insertPointCloud(cloud, octomap::point3d(origin.x(), origin.y(), origin.z()), impl_->max_range,
                                /*lazy_eval=*/false, /*discretize=*/false);
}

double OctoMapModel::resolution() const {
  return impl_->tree->getResolution();
}
std::size_t OctoMapModel::node_count() const {
  return impl_->tree->size();
}
std::size_t OctoMapModel::leaf_count() const {
  return impl_->tree->getNumLeafNodes();
}

std::vector<OctoMapLeaf> OctoMapModel::leaves() const {
  std::vector<OctoMapLeaf> out;
  const octomap::OcTree& tree = *impl_->tree;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const octomap::OcTreeKey k = it.getIndexKey();
    out.push_back(OctoMapLeaf{{k[0], k[1], k[2]}, it.getDepth(), it->getLogOdds()});
  }
  return out;
}

VoxelSet OctoMapModel::occupied_voxels() const {
  VoxelSet out;
  const octomap::OcTree& tree = *impl_->tree;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const octomap::OcTreeKey k = it.getIndexKey();
    const std::int32_t span = 1 << (kTreeDepth - it.getDepth());
    const std::int32_t x0 = k[0] - kKeyOffset, y0 = k[1] - kKeyOffset, z0 = k[2] - kKeyOffset;
    for (std::int32_t z = z0; z < z0 + span; ++z)
      for (std::int32_t y = y0; y < y0 + span; ++y)
        for (std::int32_t x = x0; x < x0 + span; ++x) out.keys.push_back(pack_key(x, y, z));
  }
  out.normalise();
  return out;
}

std::size_t OctoMapModel::set_voxels(std::span<const occupancy::KeyedLogOdds> voxels) {
  octomap::OcTree& tree = *impl_->tree;
  std::size_t refused = 0;
  for (const occupancy::KeyedLogOdds& v : voxels) {
    bool ok = std::isfinite(v.log_odds);
    octomap::OcTreeKey key;
    for (int i = 0; i < 3 && ok; ++i) {
      const std::int32_t k = v.key[i] + kKeyOffset;
      ok = k >= 0 && k < 2 * kKeyOffset;
      key[static_cast<unsigned>(i)] = static_cast<octomap::key_type>(k);
    }
    if (!ok) {
      ++refused;
      continue;
    }
    tree.setNodeValue(key, v.log_odds, /*lazy_eval=*/true);
  }
  tree.updateInnerOccupancy();
  tree.prune();
  return refused;
}

std::vector<occupancy::KeyedLogOdds> OctoMapModel::voxel_values() const {
  std::vector<occupancy::KeyedLogOdds> out;
  const octomap::OcTree& tree = *impl_->tree;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const octomap::OcTreeKey k = it.getIndexKey();
    const std::int32_t span = 1 << (kTreeDepth - it.getDepth());
    const std::int32_t x0 = k[0] - kKeyOffset, y0 = k[1] - kKeyOffset, z0 = k[2] - kKeyOffset;
    const float value = it->getLogOdds();
    for (std::int32_t z = z0; z < z0 + span; ++z)
      for (std::int32_t y = y0; y < y0 + span; ++y)
        for (std::int32_t x = x0; x < x0 + span; ++x) out.push_back({occupancy::VoxelKey(x, y, z), value});
  }
  std::sort(out.begin(), out.end(), [](const occupancy::KeyedLogOdds& a, const occupancy::KeyedLogOdds& b) {
    return occupancy::key_less(a.key, b.key);
  });
  return out;
}

std::vector<std::uint8_t> OctoMapModel::serialise() const {
  std::ostringstream s(std::ios::out | std::ios::binary);
  if (!impl_->tree->write(s)) throw std::runtime_error("OctoMapModel::serialise: OcTree::write failed");
  const std::string bytes = std::move(s).str();
  return {bytes.begin(), bytes.end()};
}

namespace {

/// Interleaves the low 16 bits of x, y, z (x lowest): OctoMap's child index order (bit 0 x, 1 y, 2 z).
std::uint64_t morton(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  std::uint64_t m = 0;
  for (unsigned b = 0; b < kTreeDepth; ++b) {
    m |= static_cast<std::uint64_t>((x >> b) & 1u) << (3 * b);
    m |= static_cast<std::uint64_t>((y >> b) & 1u) << (3 * b + 1);
    m |= static_cast<std::uint64_t>((z >> b) & 1u) << (3 * b + 2);
  }
  return m;
}

/// Bytes of OcTree::write's text header for a tree of @p nodes nodes at @p resolution.
std::size_t header_bytes(std::size_t nodes, double resolution) {
  OctoMapOptions o;
  o.resolution = resolution;
  OctoMapModel one(o);
  (void)one.set_voxels(std::vector<occupancy::KeyedLogOdds>{{occupancy::VoxelKey::Zero(), 1.0f}});
  const std::vector<std::uint8_t> bytes = one.serialise();
  const std::string text(bytes.begin(), bytes.end());
  const std::size_t at = text.find("\nsize ");
  const std::size_t end = text.find('\n', at + 1);
  const std::size_t data = text.find("\ndata\n");
  if (at == std::string::npos || end == std::string::npos || data == std::string::npos)
    throw std::runtime_error("octomap_stream_bytes: unexpected OcTree::write header");
  const std::string one_nodes = text.substr(at + 6, end - at - 6);  // after "\nsize "
  return data + 6 - one_nodes.size() + std::to_string(nodes).size();
}

}  // namespace

std::size_t octomap_stream_bytes(std::span<const occupancy::KeyedLogOdds> voxels, double resolution) {
  if (voxels.empty()) return header_bytes(0, resolution);
  struct Node {
    std::uint64_t code;
    float value;
    bool leaf;
  };
  std::vector<Node> level;
  level.reserve(voxels.size());
  for (const auto& v : voxels) {
    std::uint32_t k[3];
    for (int i = 0; i < 3; ++i) {
      const std::int32_t key = v.key[i] + kKeyOffset;
      if (key < 0 || key >= 2 * kKeyOffset)
        throw std::invalid_argument("octomap_stream_bytes: a key lies outside OctoMap's range");
      k[i] = static_cast<std::uint32_t>(key);
    }
    level.push_back({morton(k[0], k[1], k[2]), v.log_odds, true});
  }
  std::sort(level.begin(), level.end(), [](const Node& a, const Node& b) { return a.code < b.code; });
  for (std::size_t i = 1; i < level.size(); ++i) {
    if (level[i].code == level[i - 1].code)
      throw std::invalid_argument("octomap_stream_bytes: duplicate key");
  }
  std::size_t nodes = 0;
  std::vector<Node> parents;
  for (unsigned depth = kTreeDepth; depth > 0; --depth) {
    parents.clear();
    for (std::size_t i = 0; i < level.size();) {
      std::size_t j = i;
      bool collapsible = true;
      while (j < level.size() && (level[j].code >> 3) == (level[i].code >> 3)) {
        collapsible = collapsible && level[j].leaf && level[j].value == level[i].value;
        ++j;
      }
      collapsible = collapsible && j - i == 8;
      if (!collapsible) nodes += j - i;
      parents.push_back({level[i].code >> 3, level[i].value, collapsible});
      i = j;
    }
    level.swap(parents);
  }
  nodes += 1;  // the root
  return header_bytes(nodes, resolution) + 5 * nodes;
}

// Decoder ------------------------------------------------------------------------------------------------

namespace {

OctoMapDecodeResult fail(const std::string& why) {
  return OctoMapDecodeResult{std::nullopt, ".ot stream: " + why};
}

/// Walks the node stream (value float32 + child mask byte, depth first) without OctoMap. Returns the byte
/// offset after the last node, or an error.
struct WalkResult {
  std::size_t end = 0;
  std::size_t nodes = 0;
  std::string error;
};

WalkResult walk_nodes(std::span<const std::uint8_t> bytes, std::size_t at) {
  WalkResult r;
  // Explicit stack of (depth, children still to visit as a mask).
  struct Frame {
    unsigned depth;
    std::uint8_t pending;
  };
  std::vector<Frame> stack;
  auto read_node = [&](unsigned depth) -> bool {
    if (bytes.size() - at < 5) {
      r.error = "truncated node data at byte " + std::to_string(at);
      return false;
    }
    std::uint32_t bits = 0;
    for (int i = 0; i < 4; ++i)
      bits |= static_cast<std::uint32_t>(bytes[at + static_cast<std::size_t>(i)]) << (8 * i);
    const float value = std::bit_cast<float>(bits);
    const std::uint8_t children = bytes[at + 4];
    at += 5;
    ++r.nodes;
    if (!std::isfinite(value)) {
      r.error = "node " + std::to_string(r.nodes - 1) + ": log-odds not finite";
      return false;
    }
    if (children != 0 && depth >= kTreeDepth) {
      r.error = "node " + std::to_string(r.nodes - 1) + ": children below the finest level";
      return false;
    }
    stack.push_back(Frame{depth, children});
    return true;
  };
  if (!read_node(0)) return r;
  while (!stack.empty()) {
    Frame& top = stack.back();
    if (top.pending == 0) {
      stack.pop_back();
      continue;
    }
    const unsigned child = static_cast<unsigned>(std::countr_zero(top.pending));
    top.pending = static_cast<std::uint8_t>(top.pending & ~(1u << child));
    if (!read_node(top.depth + 1)) return r;
  }
  r.end = at;
  return r;
}

}  // namespace

OctoMapDecodeResult decode_octomap(std::span<const std::uint8_t> bytes) {
  // Header: text lines up to and including "data\n".
  std::size_t at = 0;
  auto next_line = [&](std::string_view& line) -> bool {
    const std::size_t limit = std::min<std::size_t>(bytes.size(), at + 1024);
    for (std::size_t i = at; i < limit; ++i) {
      if (bytes[i] == '\n') {
        line = std::string_view(reinterpret_cast<const char*>(bytes.data()) + at, i - at);
        at = i + 1;
        return true;
      }
    }
    return false;
  };
  std::string_view line;
  if (!next_line(line) || line.substr(0, kFileHeader.size()) != kFileHeader)
    return fail("does not start with \"# Octomap OcTree file\"");
  bool have_id = false, have_size = false, have_res = false;
  std::size_t size = 0;
  double resolution = 0.0;
  for (int lines = 0;; ++lines) {
    if (lines > 64 || !next_line(line)) return fail("header without a \"data\" line");
    if (line.empty()) return fail("empty header line");
    if (line[0] == '#') continue;
    if (line == "data") break;
    const std::size_t space = line.find(' ');
    if (space == std::string_view::npos) return fail("bad header line \"" + std::string(line) + "\"");
    const std::string_view key = line.substr(0, space);
    const std::string value(line.substr(space + 1));
    char* end = nullptr;
    if (key == "id") {
      if (value != "OcTree") return fail("tree type \"" + value + "\" is not OcTree");
      have_id = true;
    } else if (key == "size") {
      errno = 0;
      const unsigned long long v = std::strtoull(value.c_str(), &end, 10);
      if (value.empty() || *end != '\0' || errno != 0 || value[0] == '-')
        return fail("bad size \"" + value + "\"");
      size = static_cast<std::size_t>(v);
      have_size = true;
    } else if (key == "res") {
      resolution = std::strtod(value.c_str(), &end);
      if (value.empty() || *end != '\0' || !std::isfinite(resolution) || !(resolution > 0.0))
        return fail("bad resolution \"" + value + "\"");
      have_res = true;
    } else {
      return fail("unknown header field \"" + std::string(key) + "\"");
    }
  }
  if (!have_id || !have_size || !have_res) return fail("header lacks id, size or res");
  // Each node takes 5 bytes: refuse a size the stream cannot hold before walking it.
  if (size > (bytes.size() - at) / 5) return fail("size " + std::to_string(size) + " exceeds the data");
  if (size == 0) {
    if (at != bytes.size()) return fail("bytes after an empty tree");
  } else {
    const WalkResult walk = walk_nodes(bytes, at);
    if (!walk.error.empty()) return fail(walk.error);
    if (walk.nodes != size)
      return fail("header size " + std::to_string(size) + " but " + std::to_string(walk.nodes) + " nodes");
    if (walk.end != bytes.size()) return fail(std::to_string(bytes.size() - walk.end) + " trailing bytes");
  }
  // The stream is well formed: let OctoMap build the tree.
  std::istringstream s(std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size()),
                       std::ios::in | std::ios::binary);
  std::unique_ptr<octomap::AbstractOcTree> read(octomap::AbstractOcTree::read(s));
  auto* tree = dynamic_cast<octomap::OcTree*>(read.get());
  if (tree == nullptr) return fail("OctoMap could not read the stream");
  read.release();
  auto impl = std::make_unique<OctoMapModel::Impl>();
  impl->tree.reset(tree);
  if (impl->tree->size() != size) return fail("OctoMap read a different node count");
  return OctoMapDecodeResult{OctoMapModel(OctoMapModel::FromImpl{}, std::move(impl)), {}};
}

}  // namespace speleo::baselines
