#include "speleo/sim/mesh_loader.hpp"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <string>

#include "speleo/io/read_error.hpp"

namespace speleo::sim {
namespace {

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

Eigen::Matrix4d to_eigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d out;
  out << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3, m.d4;
  return out;
}

void collect(const aiScene& scene, const aiNode& node, const Eigen::Matrix4d& parent, TriangleMesh& out) {
  const Eigen::Matrix4d world = parent * to_eigen(node.mTransformation);
  const Eigen::Matrix3d linear = world.topLeftCorner<3, 3>();
  const Eigen::Vector3d offset = world.topRightCorner<3, 1>();
  const bool mirrored = linear.determinant() < 0.0;
  for (unsigned k = 0; k < node.mNumMeshes; ++k) {
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[k]];
    const auto base = static_cast<std::uint32_t>(out.vertices.size());
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D& p = mesh.mVertices[v];
      out.add_vertex(linear * Eigen::Vector3d(p.x, p.y, p.z) + offset);
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines
      Triangle t{base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]};
      if (mirrored) std::swap(t[1], t[2]);
      out.triangles.push_back(t);
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) collect(scene, *node.mChildren[c], world, out);
}

}  // namespace

bool is_mesh_file(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  return ext == ".dae" || ext == ".obj" || ext == ".ply" || ext == ".stl";
}

TriangleMesh load_mesh(const std::filesystem::path& path, const MeshLoadOptions& options) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw io::ReadError(path, "mesh: file not found");
  if (std::filesystem::is_directory(path, ec)) throw io::ReadError(path, "mesh: is a folder, not a file");
  if (!is_mesh_file(path)) {
    throw io::ReadError(path, "mesh: unknown extension '" + path.extension().string() +
                                  "' (expected .dae, .obj, .ply or .stl)");
  }
  if (!options.scale.allFinite() || (options.scale.array() == 0.0).any()) {
    throw io::ReadError(path, "mesh/scale: must be three finite non-zero numbers");
  }
  Assimp::Importer importer;
  // Keep only triangles; let Assimp check the data it built.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* scene =
      importer.ReadFile(path.string(), aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                           aiProcess_SortByPType | aiProcess_ValidateDataStructure);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    std::string why = importer.GetErrorString();
    if (why.empty()) why = "not a readable mesh";
    throw io::ReadError(path, "mesh: " + why);
  }
  Eigen::Matrix4d root = Eigen::Matrix4d::Identity();
  if (lower_extension(path) == ".dae") {
    // Assimp rotated the file's up axis to +Y (and already applied <unit>); rotate +Y back to +Z.
    root.topLeftCorner<3, 3>() << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  }
  TriangleMesh out;
  collect(*scene, *scene->mRootNode, root, out);
  if (out.empty()) throw io::ReadError(path, "mesh: the file holds no triangles");
  if (options.scale != Eigen::Vector3d::Ones()) out.transform(geometry::Pose(), options.scale);
  for (const auto& v : out.vertices) {
    if (!v.allFinite()) throw io::ReadError(path, "mesh: a vertex is not a finite number");
  }
  return out;
}

}  // namespace speleo::sim
