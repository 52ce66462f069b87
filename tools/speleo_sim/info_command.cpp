// speleo-sim info: what a world holds.
#include <nlohmann/json.hpp>

#include <iomanip>
#include <iostream>
#include <memory>

#include "cli_common.hpp"
#include "commands.hpp"

namespace speleo::sim::cli {
namespace {

struct InfoArgs {
  WorldArgs world;
  bool json = false;
};

nlohmann::json vec(const Eigen::Vector3d& v) {
  return {v.x(), v.y(), v.z()};
}

void run(const InfoArgs& a) {
  const World w = a.world.load();
  const Aabb b = w.mesh.bounds();
  if (a.json) {
    nlohmann::json j;
    j["world"] = w.source;
    j["triangles"] = w.mesh.triangle_count();
    j["vertices"] = w.mesh.vertex_count();
    j["surface_area_m2"] = w.mesh.surface_area();
    j["bounds"] = {{"min", vec(b.min)}, {"max", vec(b.max)}, {"size", vec(b.size())}};
    nlohmann::json models = nlohmann::json::array();
    nlohmann::json missing = nlohmann::json::array();
    for (const auto& m : w.models) {
      models.push_back({{"name", m.name},
                        {"status", to_string(m.status)},
                        {"triangles", m.triangle_count},
                        {"detail", m.detail}});
      if (m.status == ModelStatus::missing) missing.push_back(m.name);
    }
    j["models"] = models;
    j["models_loaded"] = w.loaded_model_count();
    j["models_missing"] = missing;
    j["interior_points"] = w.interior_points.size();
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::cout << std::fixed << std::setprecision(3);
  std::cout << "world:      " << w.source << "\n"
            << "triangles:  " << w.mesh.triangle_count() << "\n"
            << "vertices:   " << w.mesh.vertex_count() << "\n"
            << "area:       " << w.mesh.surface_area() << " m^2\n"
            << "bounds:     x " << b.min.x() << " .. " << b.max.x() << ", y " << b.min.y() << " .. "
            << b.max.y() << ", z " << b.min.z() << " .. " << b.max.z() << " m\n"
            << "size:       " << b.size().x() << " x " << b.size().y() << " x " << b.size().z() << " m\n"
            << "models:     " << w.models.size() << " (" << w.loaded_model_count() << " loaded, "
            << w.missing_models().size() << " missing)\n";
  for (const auto& m : w.models) {
    std::cout << "  " << std::left << std::setw(8) << to_string(m.status) << " " << m.name;
    if (m.status == ModelStatus::loaded) std::cout << " (" << m.triangle_count << " triangles)";
    if (m.status != ModelStatus::loaded && !m.detail.empty()) std::cout << ": " << m.detail;
    std::cout << "\n";
  }
  const auto missing = w.missing_models();
  if (!missing.empty()) {
    std::cout << "missing:   ";
    for (const auto& m : missing) std::cout << " " << m;
    std::cout << "\n";
  }
}

}  // namespace

void add_info_command(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* sub = app.add_subcommand("info", "Bounding box, triangle count, models loaded and missing");
  args->world.add_to(*sub);
  sub->add_flag("--json", args->json, "Print JSON");
  sub->callback([args] { run(*args); });
}

}  // namespace speleo::sim::cli
