#include "speleo/geometry/convex_polyhedron.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <stdexcept>
#include <utility>

namespace speleo::geometry {
namespace {

enum class Side { kInside, kOn, kOutside };

bool finite(const Eigen::Vector3d& v) {
  return v.allFinite();
}

/// Newell's normal of a vertex loop: twice the vector area, robust for any planar polygon.
Eigen::Vector3d newell_normal(const std::vector<Eigen::Vector3d>& v, const std::vector<int>& loop) {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < loop.size(); ++k) {
    const Eigen::Vector3d& a = v[static_cast<std::size_t>(loop[k])];
    const Eigen::Vector3d& b = v[static_cast<std::size_t>(loop[(k + 1) % loop.size()])];
    n += a.cross(b);
  }
  return n;
}

Eigen::Vector3d loop_centroid(const std::vector<Eigen::Vector3d>& v, const std::vector<int>& loop) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i : loop) c += v[static_cast<std::size_t>(i)];
  return c / static_cast<double>(loop.size());
}

/// A face over @p loop, reversed if needed so that its normal points away from @p interior.
PolyhedronFace make_face(const std::vector<Eigen::Vector3d>& v, std::vector<int> loop,
                         const Eigen::Vector3d& interior) {
  Eigen::Vector3d n = newell_normal(v, loop);
  const Eigen::Vector3d c = loop_centroid(v, loop);
  if (n.dot(interior - c) > 0.0) {
    std::reverse(loop.begin(), loop.end());
    n = -n;
  }
  return PolyhedronFace{std::move(loop), Plane::from_point_normal(c, n)};
}

Plane normalised(const Plane& p) {
  if (!finite(p.normal) || !std::isfinite(p.offset)) throw std::invalid_argument("plane: not finite");
  const double len = p.normal.norm();
  if (!(len > 0.0)) throw std::invalid_argument("plane: zero normal");
  return Plane{p.normal / len, p.offset / len};
}

/// Removes repeated indices (consecutive and wrap-around) from a loop.
std::vector<int> tidy_loop(const std::vector<int>& loop) {
  std::vector<int> out;
  for (int i : loop) {
    if (out.empty() || out.back() != i) out.push_back(i);
  }
  while (out.size() > 1 && out.front() == out.back()) out.pop_back();
  return out;
}

/// Orders the (already deduplicated) cap vertices counter-clockwise seen from the plane's outside.
std::vector<int> order_cap(const std::vector<Eigen::Vector3d>& v, std::vector<int> ids, const Plane& plane) {
  const Eigen::Vector3d c = loop_centroid(v, ids);
  const Eigen::Vector3d& n = plane.normal;
  const Eigen::Vector3d helper = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = n.cross(helper).normalized();
  const Eigen::Vector3d e2 = n.cross(e1);  // e1 x e2 = n
  std::vector<std::pair<double, int>> keyed;
  keyed.reserve(ids.size());
  for (int i : ids) {
    const Eigen::Vector3d d = v[static_cast<std::size_t>(i)] - c;
    keyed.emplace_back(std::atan2(d.dot(e2), d.dot(e1)), i);
  }
  std::sort(keyed.begin(), keyed.end());
  for (std::size_t k = 0; k < keyed.size(); ++k) ids[k] = keyed[k].second;
  return ids;
}

/// Merges cap vertices closer than @p eps, rewrites every loop through the merge, drops loops that
/// collapse below three vertices, and closes the cut with the cap face (when it has >= 3 vertices).
std::vector<PolyhedronFace> close_with_cap(const std::vector<Eigen::Vector3d>& v,
                                           std::vector<PolyhedronFace> faces, const std::vector<int>& cap,
                                           const Plane& plane, double eps) {
  std::vector<int> alias(v.size());
  std::iota(alias.begin(), alias.end(), 0);
  std::vector<int> distinct;
  for (int c : cap) {
    for (int d : distinct) {
      if ((v[static_cast<std::size_t>(c)] - v[static_cast<std::size_t>(d)]).norm() <= eps) {
        alias[static_cast<std::size_t>(c)] = d;
        break;
      }
    }
    if (alias[static_cast<std::size_t>(c)] == c) distinct.push_back(c);
  }
  std::vector<PolyhedronFace> kept;
  for (auto& f : faces) {
    for (int& i : f.loop) i = alias[static_cast<std::size_t>(i)];
    f.loop = tidy_loop(f.loop);
    if (f.loop.size() >= 3) kept.push_back(std::move(f));
  }
  if (distinct.size() >= 3) kept.push_back(PolyhedronFace{order_cap(v, distinct, plane), plane});
  return kept;
}

}  // namespace

Plane Plane::from_point_normal(const Eigen::Vector3d& point, const Eigen::Vector3d& normal) {
  if (!finite(point) || !finite(normal)) throw std::invalid_argument("plane: not finite");
  const double len = normal.norm();
  if (!(len > 0.0)) throw std::invalid_argument("plane: zero normal");
  const Eigen::Vector3d n = normal / len;
  return Plane{n, n.dot(point)};
}

ConvexPolyhedron::ConvexPolyhedron(std::vector<Eigen::Vector3d> vertices, std::vector<PolyhedronFace> faces)
    : vertices_(std::move(vertices)), faces_(std::move(faces)) {
  if (faces_.size() < 4) {  // a closed convex surface needs >= 4 faces; anything less is degenerate
    vertices_.clear();
    faces_.clear();
    return;
  }
  // Drop vertices no face uses and renumber.
  std::vector<int> remap(vertices_.size(), -1);
  std::vector<Eigen::Vector3d> used;
  for (auto& f : faces_) {
    for (int& i : f.loop) {
      auto& r = remap[static_cast<std::size_t>(i)];
      if (r < 0) {
        r = static_cast<int>(used.size());
        used.push_back(vertices_[static_cast<std::size_t>(i)]);
      }
      i = r;
    }
  }
  vertices_ = std::move(used);
}

ConvexPolyhedron ConvexPolyhedron::box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  if (!finite(lo) || !finite(hi) || !(lo.array() < hi.array()).all()) {
    throw std::invalid_argument("box: need finite lo < hi in every coordinate");
  }
  std::vector<Eigen::Vector3d> v;
  for (int i = 0; i < 8; ++i) {
    v.emplace_back((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z());
  }
  const Eigen::Vector3d centre = (lo + hi) / 2.0;
  const std::vector<std::vector<int>> loops = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                               {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  std::vector<PolyhedronFace> faces;
  for (const auto& l : loops) faces.push_back(make_face(v, l, centre));
  return ConvexPolyhedron(std::move(v), std::move(faces));
}

ConvexPolyhedron ConvexPolyhedron::pyramid(const Eigen::Vector3d& apex,
                                           const std::vector<Eigen::Vector3d>& base) {
  const std::size_t m = base.size();
  if (m < 3) throw std::invalid_argument("pyramid: the base needs at least 3 vertices");
  if (!finite(apex) || !std::all_of(base.begin(), base.end(), finite)) {
    throw std::invalid_argument("pyramid: vertices must be finite");
  }
  std::vector<Eigen::Vector3d> v = base;
  std::vector<int> base_loop(m);
  std::iota(base_loop.begin(), base_loop.end(), 0);
  const Eigen::Vector3d area2 = newell_normal(v, base_loop);
  double extent = (apex - base[0]).norm();
  for (const auto& b : base) extent = std::max(extent, (b - base[0]).norm());
  if (!(area2.norm() > 1e-12 * extent * extent)) throw std::invalid_argument("pyramid: degenerate base");
  const Plane base_plane = Plane::from_point_normal(loop_centroid(v, base_loop), area2);
  const double tol = 1e-9 * extent;
  for (std::size_t k = 0; k < m; ++k) {
    if (std::abs(base_plane.signed_distance(base[k])) > tol)
      throw std::invalid_argument("pyramid: non-planar base");
    const Eigen::Vector3d turn = (base[(k + 1) % m] - base[k]).cross(base[(k + 2) % m] - base[(k + 1) % m]);
    if (turn.dot(base_plane.normal) < -tol * extent) throw std::invalid_argument("pyramid: non-convex base");
  }
  if (std::abs(base_plane.signed_distance(apex)) <= tol) {
    throw std::invalid_argument("pyramid: the apex lies in the base plane");
  }
  v.push_back(apex);
  const int a = static_cast<int>(m);
  Eigen::Vector3d interior = apex;
  for (const auto& b : base) interior += b;
  interior /= static_cast<double>(m + 1);
  std::vector<PolyhedronFace> faces{make_face(v, base_loop, interior)};
  for (std::size_t k = 0; k < m; ++k) {
    faces.push_back(make_face(v, {a, static_cast<int>(k), static_cast<int>((k + 1) % m)}, interior));
  }
  return ConvexPolyhedron(std::move(v), std::move(faces));
}

ConvexPolyhedron ConvexPolyhedron::from_half_spaces(const std::vector<Plane>& planes, double bound) {
  if (!std::isfinite(bound) || !(bound > 0.0)) throw std::invalid_argument("half-spaces: bound must be > 0");
  ConvexPolyhedron p = box(Eigen::Vector3d::Constant(-bound), Eigen::Vector3d::Constant(bound));
  for (const auto& plane : planes) p = p.clipped(normalised(plane));
  for (const auto& x : p.vertices_) {
    if (x.cwiseAbs().maxCoeff() >= bound * (1.0 - 1e-12)) {
      throw std::invalid_argument("half-spaces: the intersection is unbounded (reaches the bounding cube)");
    }
  }
  return p;
}

double ConvexPolyhedron::scale() const {
  return (bounds_max() - bounds_min()).norm();
}

ConvexPolyhedron ConvexPolyhedron::clipped(const Plane& raw, double tolerance) const {
  const Plane plane = normalised(raw);
  if (empty()) return {};
  const double eps = std::max(tolerance, 0.0) * scale();
  const std::size_t n = vertices_.size();
  std::vector<double> dist(n);
  std::vector<Side> side(n);
  bool any_in = false;
  bool any_out = false;
  for (std::size_t i = 0; i < n; ++i) {
    dist[i] = plane.signed_distance(vertices_[i]);
    side[i] = dist[i] < -eps ? Side::kInside : (dist[i] > eps ? Side::kOutside : Side::kOn);
    any_in = any_in || side[i] == Side::kInside;
    any_out = any_out || side[i] == Side::kOutside;
  }
  if (!any_out) return *this;
  if (!any_in) return {};

  std::vector<Eigen::Vector3d> v;
  std::vector<int> remap(n, -1);
  std::vector<int> cap;  // new indices of vertices on the cutting plane
  for (std::size_t i = 0; i < n; ++i) {
    if (side[i] == Side::kOutside) continue;
    remap[i] = static_cast<int>(v.size());
    v.push_back(vertices_[i]);
    if (side[i] == Side::kOn) cap.push_back(remap[i]);
  }
  std::map<std::pair<int, int>, int> cuts;
  auto cut_vertex = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    if (auto it = cuts.find(key); it != cuts.end()) return it->second;
    const auto i = static_cast<std::size_t>(key.first);
    const auto j = static_cast<std::size_t>(key.second);
    const double t = dist[i] / (dist[i] - dist[j]);
    const int id = static_cast<int>(v.size());
    v.push_back(vertices_[i] + t * (vertices_[j] - vertices_[i]));
    cap.push_back(id);
    cuts.emplace(key, id);
    return id;
  };
  std::vector<PolyhedronFace> faces;
  for (const auto& f : faces_) {
    PolyhedronFace g{{}, f.plane};
    for (std::size_t k = 0; k < f.loop.size(); ++k) {
      const int a = f.loop[k];
      const int b = f.loop[(k + 1) % f.loop.size()];
      const Side sa = side[static_cast<std::size_t>(a)];
      const Side sb = side[static_cast<std::size_t>(b)];
      if (sa != Side::kOutside) g.loop.push_back(remap[static_cast<std::size_t>(a)]);
      if ((sa == Side::kInside && sb == Side::kOutside) || (sa == Side::kOutside && sb == Side::kInside)) {
        g.loop.push_back(cut_vertex(a, b));
      }
    }
    faces.push_back(std::move(g));
  }

  std::vector<PolyhedronFace> kept = close_with_cap(v, std::move(faces), cap, plane, eps);
  return ConvexPolyhedron(std::move(v), std::move(kept));
}

ConvexPolyhedron ConvexPolyhedron::intersection(const ConvexPolyhedron& other, double tolerance) const {
  if (empty() || other.empty()) return {};
  const Eigen::Vector3d lo = bounds_min().cwiseMax(other.bounds_min());
  const Eigen::Vector3d hi = bounds_max().cwiseMin(other.bounds_max());
  if (!(lo.array() <= hi.array()).all()) return {};  // boxes apart: cheap exit
  ConvexPolyhedron out = *this;
  for (const auto& f : other.faces_) {
    out = out.clipped(f.plane, tolerance);
    if (out.empty()) break;
  }
  return out;
}

ConvexPolyhedron intersect(const ConvexPolyhedron& a, const ConvexPolyhedron& b, double tolerance) {
  return a.intersection(b, tolerance);
}

ConvexPolyhedron ConvexPolyhedron::transformed(const Pose& pose) const {
  ConvexPolyhedron out = *this;
  for (auto& x : out.vertices_) x = pose.apply(x);
  for (auto& f : out.faces_) {
    f.plane.normal = pose.rotation() * f.plane.normal;
    f.plane.offset += f.plane.normal.dot(pose.translation());
  }
  return out;
}

double ConvexPolyhedron::volume() const {
  if (empty()) return 0.0;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& x : vertices_) c += x;
  c /= static_cast<double>(vertices_.size());
  double six_v = 0.0;
  for (const auto& f : faces_) {
    const Eigen::Vector3d a = vertices_[static_cast<std::size_t>(f.loop[0])] - c;
    for (std::size_t k = 1; k + 1 < f.loop.size(); ++k) {
      const Eigen::Vector3d b = vertices_[static_cast<std::size_t>(f.loop[k])] - c;
      const Eigen::Vector3d d = vertices_[static_cast<std::size_t>(f.loop[k + 1])] - c;
      six_v += a.dot(b.cross(d));
    }
  }
  return std::max(six_v / 6.0, 0.0);
}

bool ConvexPolyhedron::contains(const Eigen::Vector3d& x, double tolerance) const {
  if (empty()) return false;
  return std::all_of(faces_.begin(), faces_.end(),
                     [&](const PolyhedronFace& f) { return f.plane.signed_distance(x) <= tolerance; });
}

std::size_t ConvexPolyhedron::edge_count() const {
  std::set<std::pair<int, int>> edges;
  for (const auto& f : faces_) {
    for (std::size_t k = 0; k < f.loop.size(); ++k)
      edges.insert(std::minmax(f.loop[k], f.loop[(k + 1) % f.loop.size()]));
  }
  return edges.size();
}

Eigen::Vector3d ConvexPolyhedron::bounds_min() const {
  if (vertices_.empty()) return Eigen::Vector3d::Zero();
  Eigen::Vector3d lo = vertices_.front();
  for (const auto& x : vertices_) lo = lo.cwiseMin(x);
  return lo;
}

Eigen::Vector3d ConvexPolyhedron::bounds_max() const {
  if (vertices_.empty()) return Eigen::Vector3d::Zero();
  Eigen::Vector3d hi = vertices_.front();
  for (const auto& x : vertices_) hi = hi.cwiseMax(x);
  return hi;
}

}  // namespace speleo::geometry
