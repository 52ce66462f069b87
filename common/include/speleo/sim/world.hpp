#pragma once
/// @file world.hpp
/// @brief A world to fly in: one triangle mesh in metres (z up) plus what went into it.
///
/// World specs understood by load_world() (and the CLI's `--world`):
///  - `procedural` or `procedural:key=value,...` — the seeded procedural cave (procedural_cave.hpp lists
///    the keys: seed, length, branches, chambers, min_width, max_width, roughness, cell);
///  - a Gazebo world or model file (`.world`, `.sdf`) — see sdf_world.hpp;
///  - a mesh file (`.dae`, `.obj`, `.ply`, `.stl`) — see mesh_loader.hpp.

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "speleo/sim/triangle_mesh.hpp"

namespace speleo::sim {

enum class ModelStatus {
  loaded,   ///< contributed triangles
  missing,  ///< a model or mesh it needs was not found (only with skip_missing; otherwise an error)
  skipped,  ///< held no geometry this loader turns into triangles (e.g. a plane with include_planes off)
};

[[nodiscard]] const char* to_string(ModelStatus status);

/// @brief One model of a world (for SDF worlds; mesh files and procedural caves report one entry).
struct ModelInfo {
  std::string name;
  ModelStatus status = ModelStatus::loaded;
  std::size_t triangle_count = 0;
  std::string detail;  ///< the missing URI, why it was skipped, or the source file
};

/// @brief The geometry of a world.
struct World {
  std::string source;  ///< the spec it was loaded from
  TriangleMesh mesh;
  std::vector<ModelInfo> models;
  /// Points known to lie in the cave's free space (procedural caves: along the tunnel centrelines,
  /// first = the entrance/start). Empty for loaded worlds.
  std::vector<Eigen::Vector3d> interior_points;

  [[nodiscard]] std::vector<std::string> missing_models() const;
  [[nodiscard]] std::size_t loaded_model_count() const;
};

struct WorldLoadOptions {
  /// Load the rest of an SDF world when a model (or a mesh it names) is missing; otherwise a missing
  /// model is an error naming it.
  bool skip_missing = false;
  /// Folders searched first for `model://NAME/...` (each holding NAME/ folders).
  std::vector<std::filesystem::path> model_path;
  /// Also search the world file's folder's `models/`, the world's folder itself, and $GAZEBO_MODEL_PATH.
  bool default_model_path = true;
  /// Turn SDF `<plane>` geometry into a quad of its `<size>`. Off by default: Gazebo's planes are
  /// infinite ground planes, which in the shipped cave world would lie under (and partly in) the tiles'
  /// own floors and stretch the world's box far past the cave.
  bool include_planes = false;
};

/// Loads a world from a spec (see the file comment).
/// @throws io::ReadError naming the file (or "procedural") and the element or field at fault; a world
///         with no triangle at all is an error too.
[[nodiscard]] World load_world(const std::string& spec, const WorldLoadOptions& options = {});

}  // namespace speleo::sim
