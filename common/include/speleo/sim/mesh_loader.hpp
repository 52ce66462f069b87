#pragma once
/// @file mesh_loader.hpp
/// @brief Mesh files through Assimp: COLLADA (.dae), Wavefront (.obj), PLY (.ply), STL (.stl).
///
/// Every node's transform is applied down the node tree. For COLLADA, Assimp itself multiplies the
/// file's `<unit meter="...">` into the root node (Assimp 5.2), so the loader never applies it a second
/// time, and Assimp's conversion of the file's `<up_axis>` to Y-up is undone by a fixed +90° rotation
/// about x: the result is Z-up, as Gazebo shows the file (a Z_UP file keeps its coordinates).
/// OBJ, PLY and STL keep the file's coordinates (Gazebo does not rotate them either).

#include <filesystem>

#include <Eigen/Core>

#include "speleo/sim/triangle_mesh.hpp"

namespace speleo::sim {

struct MeshLoadOptions {
  /// Per-axis scale applied after the file's own transforms (SDF `<mesh><scale>`).
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
};

/// Whether @p path has an extension this loader reads (.dae .obj .ply .stl, any case).
[[nodiscard]] bool is_mesh_file(const std::filesystem::path& path);

/// Loads all triangles of a mesh file (points and lines are dropped; polygons are triangulated).
/// @throws io::ReadError naming the file: missing, unknown extension, not parseable as a mesh, no triangle.
[[nodiscard]] TriangleMesh load_mesh(const std::filesystem::path& path, const MeshLoadOptions& options = {});

}  // namespace speleo::sim
