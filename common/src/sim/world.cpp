#include "speleo/sim/world.hpp"

#include <algorithm>
#include <cctype>

#include "speleo/io/read_error.hpp"
#include "speleo/sim/mesh_loader.hpp"
#include "speleo/sim/procedural_cave.hpp"
#include "speleo/sim/sdf_world.hpp"

namespace speleo::sim {

const char* to_string(ModelStatus status) {
  switch (status) {
    case ModelStatus::loaded:
      return "loaded";
    case ModelStatus::missing:
      return "missing";
    case ModelStatus::skipped:
      return "skipped";
  }
  return "unknown";
}

std::vector<std::string> World::missing_models() const {
  std::vector<std::string> out;
  for (const auto& m : models) {
    if (m.status == ModelStatus::missing) out.push_back(m.name);
  }
  return out;
}

std::size_t World::loaded_model_count() const {
  return static_cast<std::size_t>(std::count_if(
      models.begin(), models.end(), [](const ModelInfo& m) { return m.status == ModelStatus::loaded; }));
}

World load_world(const std::string& spec, const WorldLoadOptions& options) {
  if (spec.empty()) throw io::ReadError("", "world: empty world spec");
  if (is_procedural_spec(spec)) return generate_cave(parse_procedural_spec(spec));
  const std::filesystem::path path(spec);
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".world" || ext == ".sdf") return load_sdf_world(path, options);
  if (is_mesh_file(path)) {
    World world;
    world.source = spec;
    world.mesh = load_mesh(path);
    world.models.push_back({path.stem().string(), ModelStatus::loaded, world.mesh.triangle_count(), spec});
    return world;
  }
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw io::ReadError(
        path, "world: file not found (a world is a .world/.sdf file, a mesh, or 'procedural[:...]')");
  }
  throw io::ReadError(path, "world: unknown extension '" + path.extension().string() +
                                "' (expected .world, .sdf, .dae, .obj, .ply, .stl or 'procedural[:...]')");
}

}  // namespace speleo::sim
