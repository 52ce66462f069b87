#include "speleo/sim/sdf_world.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "speleo/io/read_error.hpp"
#include "speleo/sim/world.hpp"
#include "test_env.hpp"

namespace speleo::sim {
namespace {

constexpr const char* kCubeObj =
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
    "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";

std::string world_xml(const std::string& body) {
  return "<?xml version='1.0'?>\n<sdf version='1.6'>\n<world name='test'>\n" + body + "</world>\n</sdf>\n";
}

std::string box_model(const std::string& name, const std::string& model_pose, const std::string& link_pose,
                      const std::string& size = "2 2 2") {
  return "<model name='" + name + "'>" + (model_pose.empty() ? "" : "<pose>" + model_pose + "</pose>") +
         "<link name='link'>" + (link_pose.empty() ? "" : "<pose>" + link_pose + "</pose>") +
         "<visual name='v'><geometry><box><size>" + size +
         "</size></box></geometry></visual>"
         "<collision name='c'><geometry><box><size>" +
         size +
         "</size></box></geometry></collision>"
         "</link></model>\n";
}

/// A model folder NAME/ with model.config naming a custom SDF file, and a cube mesh in cm.
void make_mesh_model(const std::filesystem::path& models, const std::string& name) {
  std::filesystem::create_directories(models / name / "meshes");
  test::write_file(models / name / "meshes" / "cube.obj", kCubeObj);
  test::write_file(models / name / "model.config", "<?xml version='1.0'?><model><name>" + name +
                                                       "</name><sdf version='1.6'>custom.sdf</sdf></model>");
  test::write_file(models / name / "custom.sdf",
                   "<?xml version='1.0'?><sdf version='1.6'><model name='" + name +
                       "'><pose>100 100 100 0 0 0</pose><link name='link'><visual name='v'><geometry><mesh>"
                       "<uri>model://" +
                       name +
                       "/meshes/cube.obj</uri><scale>0.01 0.01 0.01</scale>"
                       "</mesh></geometry></visual></link></model></sdf>");
}

std::string error_of(const std::filesystem::path& file, const WorldLoadOptions& options = {}) {
  try {
    (void)load_sdf_world(file, options);
  } catch (const io::ReadError& e) {
    return e.what();
  }
  return "(no error)";
}

void expect_contains(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "'" << part << "' not in: " << text;
}

TEST(SdfWorld, CaveWorld1NamesTheMissingModel) {
  SPELEO_REQUIRE_DATA(path, "caves/ltu_cave_world/cave_world1.world");
  const std::string err = error_of(path);
  expect_contains(err, path.string());
  expect_contains(err, "cave_tile_2_1");
  expect_contains(err, "--skip-missing");
}

TEST(SdfWorld, CaveWorld1LoadsWithSkipMissing) {
  SPELEO_REQUIRE_DATA(path, "caves/ltu_cave_world/cave_world1.world");
  WorldLoadOptions options;
  options.skip_missing = true;
  const World world = load_sdf_world(path, options);
  // ../shared/PLATFORM.md: 5,333 triangles with the <state> link poses and the entrance's 0.01 scale;
  // about x -77..6, y -30..71, z -3..30 m.
  EXPECT_EQ(world.mesh.triangle_count(), 5333u);
  const Aabb b = world.mesh.bounds();
  EXPECT_NEAR(b.min.x(), -77.0, 0.5);
  EXPECT_NEAR(b.max.x(), 6.0, 0.5);
  EXPECT_NEAR(b.min.y(), -30.0, 0.5);
  EXPECT_NEAR(b.max.y(), 71.0, 0.5);
  EXPECT_NEAR(b.min.z(), -3.0, 0.5);
  EXPECT_NEAR(b.max.z(), 30.0, 0.5);
  EXPECT_EQ(world.missing_models(), std::vector<std::string>{"cave_tile_2_1"});
  EXPECT_EQ(world.models.size(), 35u);
  EXPECT_EQ(world.loaded_model_count(), 33u);  // all but the missing tile and the ground plane
  for (const auto& m : world.models) {
    if (m.name == "ground_plane") {
      EXPECT_EQ(m.status, ModelStatus::skipped);
    }
    if (m.name == "tunnel_entrance") {
      EXPECT_EQ(m.triangle_count, 132u);
      EXPECT_EQ(m.status, ModelStatus::loaded);
    }
  }
}

TEST(SdfWorld, StatePosesOverrideTheModelDefinition) {
  test::ScratchDir dir;
  test::write_file(
      dir / "w.world",
      world_xml(box_model("a", "0 0 0 0 0 0", "0 0 0 0 0 0") + box_model("b", "50 0 0 0 0 0", "") +
                "<state world_name='test'>"
                "<model name='a'><pose>10 0 0 0 0 0</pose><link name='link'><pose>10 5 1 0 0 0</pose>"
                "</link></model>"
                "<model name='b'><pose>-20 0 0 0 0 0</pose></model></state>"));
  const World world = load_sdf_world(dir / "w.world");
  ASSERT_EQ(world.models.size(), 2u);
  EXPECT_EQ(world.mesh.triangle_count(), 24u);  // visual only, not the collision copy
  const Aabb b = world.mesh.bounds();
  // b moved by its state model pose (its link keeps the identity offset): x -21..-19.
  EXPECT_NEAR(b.min.x(), -21.0, 1e-5);
  // a's link state pose is in the world frame: centre (10, 5, 1).
  EXPECT_NEAR(b.max.x(), 11.0, 1e-5);
  EXPECT_NEAR(b.max.y(), 6.0, 1e-5);
  EXPECT_NEAR(b.max.z(), 2.0, 1e-5);
}

TEST(SdfWorld, PosesChainModelLinkVisual) {
  test::ScratchDir dir;
  // Model yaw 90° at (1, 0, 0); link offset (2, 0, 0) in the model frame -> (1, 2, 0); box 2x1x1 along
  // the link's x becomes along world y.
  test::write_file(dir / "w.world",
                   world_xml(box_model("m", "1 0 0 0 0 1.5707963267948966", "2 0 0 0 0 0", "2 1 1")));
  const Aabb b = load_sdf_world(dir / "w.world").mesh.bounds();
  EXPECT_NEAR(b.center().x(), 1.0, 1e-5);
  EXPECT_NEAR(b.center().y(), 2.0, 1e-5);
  EXPECT_NEAR(b.size().x(), 1.0, 1e-5);
  EXPECT_NEAR(b.size().y(), 2.0, 1e-5);
}

TEST(SdfWorld, IncludeResolvesModelUriWithNamePoseAndScale) {
  test::ScratchDir dir;
  make_mesh_model(dir.path() / "models", "cube_m");
  test::write_file(
      dir / "w.world",
      world_xml("<include><uri>model://cube_m</uri><name>first</name><pose>3 0 0 0 0 0</pose></include>"
                "<include><uri>model://cube_m</uri></include>"));
  const World world = load_sdf_world(dir / "w.world");
  ASSERT_EQ(world.models.size(), 2u);
  EXPECT_EQ(world.models[0].name, "first");
  EXPECT_EQ(world.models[1].name, "cube_m");
  EXPECT_EQ(world.mesh.triangle_count(), 24u);
  const Aabb b = world.mesh.bounds();
  // The include's pose replaces the model's own; the second keeps its own (100, 100, 100). Scale 0.01.
  EXPECT_NEAR(b.min.x(), 3.0, 1e-5);
  EXPECT_NEAR(b.max.x(), 100.01, 1e-4);
  EXPECT_NEAR(b.max.z(), 100.01, 1e-4);
}

TEST(SdfWorld, ModelPathComesFromTheEnvironment) {
  test::ScratchDir dir;
  make_mesh_model(dir.path() / "elsewhere", "env_cube");
  std::filesystem::create_directories(dir.path() / "worlds");
  test::write_file(dir / "worlds/w.world", world_xml("<include><uri>model://env_cube</uri></include>"));
  EXPECT_NE(error_of(dir / "worlds/w.world").find("env_cube"), std::string::npos);
  const std::string old = std::getenv("GAZEBO_MODEL_PATH") ? std::getenv("GAZEBO_MODEL_PATH") : "";
  setenv("GAZEBO_MODEL_PATH", ("/nonexistent:" + (dir.path() / "elsewhere").string()).c_str(), 1);
  const World world = load_sdf_world(dir / "worlds/w.world");
  setenv("GAZEBO_MODEL_PATH", old.c_str(), 1);
  EXPECT_EQ(world.mesh.triangle_count(), 12u);
  // An explicit model path works too.
  WorldLoadOptions options;
  options.model_path = {dir.path() / "elsewhere"};
  EXPECT_EQ(load_sdf_world(dir / "worlds/w.world", options).mesh.triangle_count(), 12u);
}

TEST(SdfWorld, MissingIncludeIsAnErrorUnlessSkipped) {
  test::ScratchDir dir;
  test::write_file(dir / "w.world",
                   world_xml(box_model("here", "", "") + "<include><uri>model://not_there</uri></include>"));
  const std::string err = error_of(dir / "w.world");
  expect_contains(err, "not_there");
  expect_contains(err, (dir / "w.world").string());
  WorldLoadOptions options;
  options.skip_missing = true;
  const World world = load_sdf_world(dir / "w.world", options);
  EXPECT_EQ(world.mesh.triangle_count(), 12u);
  ASSERT_EQ(world.models.size(), 2u);
  EXPECT_EQ(world.models[1].status, ModelStatus::missing);
  expect_contains(world.models[1].detail, "model://not_there");
}

TEST(SdfWorld, PlanesOnlyWhenAsked) {
  test::ScratchDir dir;
  test::write_file(
      dir / "w.world",
      world_xml(box_model("b", "", "") +
                "<model name='ground'><link name='link'><visual name='v'><geometry><plane>"
                "<normal>0 0 1</normal><size>100 50</size></plane></geometry></visual></link></model>"));
  const World without = load_sdf_world(dir / "w.world");
  EXPECT_EQ(without.mesh.triangle_count(), 12u);
  EXPECT_EQ(without.models[1].status, ModelStatus::skipped);
  WorldLoadOptions options;
  options.include_planes = true;
  const World with = load_sdf_world(dir / "w.world", options);
  EXPECT_EQ(with.mesh.triangle_count(), 14u);
  EXPECT_NEAR(with.mesh.bounds().size().x(), 100.0, 1e-4);
  EXPECT_NEAR(with.mesh.bounds().size().y(), 50.0, 1e-4);
}

TEST(SdfWorld, BadWorldsGiveClearErrors) {
  test::ScratchDir dir;
  test::write_file(dir / "five.world", world_xml(box_model("tile", "1 2 3 4 5", "")));
  const std::string five = error_of(dir / "five.world");
  expect_contains(five, (dir / "five.world").string());
  expect_contains(five, "model 'tile'/pose");
  expect_contains(five, "got 5");
  expect_contains(five, "line 4");

  test::write_file(dir / "link5.world", world_xml(box_model("tile", "", "0 0 0 0 0")));
  expect_contains(error_of(dir / "link5.world"), "link 'link'/pose");

  test::write_file(dir / "nan.world", world_xml(box_model("tile", "0 0 zero 0 0 0", "")));
  expect_contains(error_of(dir / "nan.world"), "'zero' is not a finite number");

  test::write_file(dir / "broken.world", "<sdf><world name='x'><model name='a'></world></sdf>");
  const std::string broken = error_of(dir / "broken.world");
  expect_contains(broken, (dir / "broken.world").string());
  expect_contains(broken, "XML");

  test::write_file(dir / "empty.world", world_xml("<light name='sun' type='directional'/>"));
  expect_contains(error_of(dir / "empty.world"), "no geometry");

  test::write_file(dir / "notsdf.world", "<?xml version='1.0'?><html/>");
  expect_contains(error_of(dir / "notsdf.world"), "<sdf>");

  std::filesystem::create_directories(dir.path() / "models/bad/meshes");
  test::write_file(dir / "models/bad/meshes/bad.dae", "not a mesh");
  test::write_file(
      dir / "badmesh.world",
      world_xml("<model name='m'><link name='l'><visual name='v'><geometry><mesh>"
                "<uri>model://bad/meshes/bad.dae</uri></mesh></geometry></visual></link></model>"));
  const std::string badmesh = error_of(dir / "badmesh.world");
  expect_contains(badmesh, "bad.dae");
  expect_contains(badmesh, "badmesh.world");

  expect_contains(error_of(dir / "absent.world"), "not found");
}

TEST(World, LoadWorldDispatchesOnTheSpec) {
  test::ScratchDir dir;
  test::write_file(dir / "cube.obj", kCubeObj);
  const World mesh_world = load_world((dir / "cube.obj").string());
  EXPECT_EQ(mesh_world.mesh.triangle_count(), 12u);
  ASSERT_EQ(mesh_world.models.size(), 1u);
  EXPECT_EQ(mesh_world.models[0].name, "cube");
  test::write_file(dir / "cube.xyz", "1 2 3");
  EXPECT_THROW((void)load_world((dir / "cube.xyz").string()), io::ReadError);
  EXPECT_THROW((void)load_world(""), io::ReadError);
  EXPECT_THROW((void)load_world("procedural:seed=x"), io::ReadError);
}

}  // namespace
}  // namespace speleo::sim
