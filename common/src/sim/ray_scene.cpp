#include "speleo/sim/ray_scene.hpp"

#include <embree3/rtcore.h>

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace speleo::sim {

struct RayScene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

namespace {
void check(RTCDevice device, const char* step) {
  const RTCError err = rtcGetDeviceError(device);
  if (err != RTC_ERROR_NONE) {
    throw std::runtime_error(std::string("embree: ") + step + " failed (error " + std::to_string(err) + ")");
  }
}
}  // namespace

RayScene::RayScene(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  if (mesh.empty()) throw std::invalid_argument("ray scene: the mesh has no triangles");
  mesh.validate();
  impl_->device = rtcNewDevice(nullptr);
  if (impl_->device == nullptr) throw std::runtime_error("embree: cannot create a device");
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  RTCGeometry geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                         3 * sizeof(float), mesh.vertices.size()));
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(unsigned), mesh.triangles.size()));
  if (vb == nullptr || ib == nullptr) {
    rtcReleaseGeometry(geom);
    check(impl_->device, "allocating buffers");
    throw std::runtime_error("embree: cannot allocate geometry buffers");
  }
  std::memcpy(vb, mesh.vertices.data(), mesh.vertices.size() * 3 * sizeof(float));
  std::memcpy(ib, mesh.triangles.data(), mesh.triangles.size() * 3 * sizeof(unsigned));
  rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_HIGH);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(impl_->scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(impl_->scene);
  check(impl_->device, "building the scene");
  bounds_ = mesh.bounds();
  triangle_count_ = mesh.triangle_count();
}

RayScene::~RayScene() = default;
RayScene::RayScene(RayScene&&) noexcept = default;
RayScene& RayScene::operator=(RayScene&&) noexcept = default;

std::optional<RayScene::Hit> RayScene::intersect(const Eigen::Vector3d& origin,
                                                 const Eigen::Vector3d& direction, double t_near,
                                                 double t_far) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh{};
  rh.ray.org_x = static_cast<float>(origin.x());
  rh.ray.org_y = static_cast<float>(origin.y());
  rh.ray.org_z = static_cast<float>(origin.z());
  rh.ray.dir_x = static_cast<float>(direction.x());
  rh.ray.dir_y = static_cast<float>(direction.y());
  rh.ray.dir_z = static_cast<float>(direction.z());
  rh.ray.tnear = static_cast<float>(t_near);
  rh.ray.tfar = std::isinf(t_far) ? std::numeric_limits<float>::infinity() : static_cast<float>(t_far);
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  Hit hit;
  hit.t = rh.ray.tfar;
  Eigen::Vector3d n(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
  const double len = n.norm();
  if (len > 0.0) n /= len;
  if (n.dot(direction) > 0.0) n = -n;
  hit.normal = n;
  hit.triangle = rh.hit.primID;
  return hit;
}

bool RayScene::occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_near,
                        double t_far) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay ray{};
  ray.org_x = static_cast<float>(origin.x());
  ray.org_y = static_cast<float>(origin.y());
  ray.org_z = static_cast<float>(origin.z());
  ray.dir_x = static_cast<float>(direction.x());
  ray.dir_y = static_cast<float>(direction.y());
  ray.dir_z = static_cast<float>(direction.z());
  ray.tnear = static_cast<float>(t_near);
  ray.tfar = std::isinf(t_far) ? std::numeric_limits<float>::infinity() : static_cast<float>(t_far);
  ray.mask = 0xFFFFFFFFu;
  rtcOccluded1(impl_->scene, &ctx, &ray);
  return ray.tfar < 0.0f;  // Embree sets tfar to -inf on a hit
}

void RayScene::intersect(RayPacket16& p) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 rh;
  constexpr std::size_t n = RayPacket16::kSize * sizeof(float);
  std::memcpy(rh.ray.org_x, p.ox, n);
  std::memcpy(rh.ray.org_y, p.oy, n);
  std::memcpy(rh.ray.org_z, p.oz, n);
  std::memcpy(rh.ray.dir_x, p.dx, n);
  std::memcpy(rh.ray.dir_y, p.dy, n);
  std::memcpy(rh.ray.dir_z, p.dz, n);
  std::memcpy(rh.ray.tnear, p.tnear, n);
  std::memcpy(rh.ray.tfar, p.tfar, n);
  for (int i = 0; i < RayPacket16::kSize; ++i) {
    rh.ray.mask[i] = 0xFFFFFFFFu;
    rh.ray.flags[i] = 0;
    rh.ray.time[i] = 0.0f;
    rh.ray.id[i] = static_cast<unsigned>(i);
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  rtcIntersect16(p.valid, impl_->scene, &ctx, &rh);
  for (int i = 0; i < RayPacket16::kSize; ++i) {
    const bool hit = p.valid[i] != 0 && rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID;
    p.t[i] = hit ? rh.ray.tfar[i] : std::numeric_limits<float>::infinity();
    p.nx[i] = rh.hit.Ng_x[i];
    p.ny[i] = rh.hit.Ng_y[i];
    p.nz[i] = rh.hit.Ng_z[i];
    p.triangle[i] = rh.hit.primID[i];
  }
}

}  // namespace speleo::sim
