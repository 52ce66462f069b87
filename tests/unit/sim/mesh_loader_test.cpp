#include "speleo/sim/mesh_loader.hpp"

#include <gtest/gtest.h>

#include <string>

#include "speleo/io/read_error.hpp"
#include "test_env.hpp"

namespace speleo::sim {
namespace {

std::string collada(const std::string& unit_meter, const std::string& up_axis) {
  return R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit meter=")" +
         unit_meter + R"(" name="u"/><up_axis>)" + up_axis + R"(</up_axis></asset>
  <library_geometries>
    <geometry id="tri" name="tri"><mesh>
      <source id="tri-pos">
        <float_array id="tri-pos-array" count="9">0 0 0 100 0 0 0 200 300</float_array>
        <technique_common><accessor source="#tri-pos-array" count="3" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common>
      </source>
      <vertices id="tri-vtx"><input semantic="POSITION" source="#tri-pos"/></vertices>
      <triangles count="1"><input semantic="VERTEX" source="#tri-vtx" offset="0"/><p>0 1 2</p></triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes><visual_scene id="Scene" name="Scene">
    <node id="outer" name="outer"><matrix sid="transform">1 0 0 500 0 1 0 0 0 0 1 0 0 0 0 1</matrix>
      <node id="inner" name="inner"><matrix sid="transform">2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1</matrix>
        <instance_geometry url="#tri"/></node></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#Scene"/></scene>
</COLLADA>
)";
}

constexpr const char* kCubeObj = R"(# unit cube, quads
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
)";

void expect_near(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tol = 1e-5) {
  EXPECT_NEAR((a - b).norm(), 0.0, tol) << a.transpose() << " vs " << b.transpose();
}

TEST(MeshLoader, CaveStraightSpansPlatformExtentsInMetres) {
  SPELEO_REQUIRE_DATA(path, "caves/subt_cave_straight/cave_straight.dae");
  const TriangleMesh mesh = load_mesh(path);
  EXPECT_EQ(mesh.triangle_count(), 25428u);  // CaveWall + StriatedRock + RockPile
  const Aabb b = mesh.bounds();
  // ../shared/PLATFORM.md: x -13.27..13.18, y -3.74..3.74, z -0.75..4.05 m with node matrices and unit.
  EXPECT_NEAR(b.min.x(), -13.27, 0.01);
  EXPECT_NEAR(b.max.x(), 13.18, 0.01);
  EXPECT_NEAR(b.min.y(), -3.74, 0.01);
  EXPECT_NEAR(b.max.y(), 3.74, 0.01);
  EXPECT_NEAR(b.min.z(), -0.75, 0.01);
  EXPECT_NEAR(b.max.z(), 4.05, 0.01);
}

TEST(MeshLoader, ColladaUnitAndNestedNodeMatricesApplyOnce) {
  test::ScratchDir dir;
  test::write_file(dir / "tri.dae", collada("0.01", "Z_UP"));
  const TriangleMesh mesh = load_mesh(dir / "tri.dae");
  ASSERT_EQ(mesh.triangle_count(), 1u);
  // File units are cm; inner node doubles x, outer node shifts x by 500 cm.
  expect_near(mesh.corner(0, 0), {5.0, 0.0, 0.0});
  expect_near(mesh.corner(0, 1), {7.0, 0.0, 0.0});
  expect_near(mesh.corner(0, 2), {5.0, 2.0, 3.0});
}

TEST(MeshLoader, ColladaYUpBecomesZUp) {
  test::ScratchDir dir;
  test::write_file(dir / "tri.dae", collada("1", "Y_UP"));
  const TriangleMesh mesh = load_mesh(dir / "tri.dae");
  ASSERT_EQ(mesh.triangle_count(), 1u);
  // File (x, y, z) with y up is (x, -z, y) in a z-up world.
  expect_near(mesh.corner(0, 2), {500.0, -300.0, 200.0});
}

TEST(MeshLoader, ObjQuadsAreTriangulatedAndScaled) {
  test::ScratchDir dir;
  test::write_file(dir / "cube.obj", kCubeObj);
  MeshLoadOptions options;
  options.scale = Eigen::Vector3d(0.01, 0.02, 0.03);
  const TriangleMesh mesh = load_mesh(dir / "cube.obj", options);
  EXPECT_EQ(mesh.triangle_count(), 12u);
  expect_near(mesh.bounds().max, {0.01, 0.02, 0.03}, 1e-7);
  expect_near(mesh.bounds().min, {0, 0, 0}, 1e-7);
}

TEST(MeshLoader, AsciiPlyAndStl) {
  test::ScratchDir dir;
  test::write_file(dir / "tet.ply", R"(ply
format ascii 1.0
element vertex 4
property float x
property float y
property float z
element face 4
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
0 1 0
0 0 1
3 0 2 1
3 0 1 3
3 0 3 2
3 1 2 3
)");
  const TriangleMesh tet = load_mesh(dir / "tet.ply");
  EXPECT_EQ(tet.triangle_count(), 4u);
  EXPECT_NEAR(tet.surface_area(), 1.5 + std::sqrt(3.0) / 2.0, 1e-6);

  test::write_file(dir / "quad.stl", R"(solid quad
facet normal 0 0 1
 outer loop
  vertex 0 0 0
  vertex 2 0 0
  vertex 2 3 0
 endloop
endfacet
facet normal 0 0 1
 outer loop
  vertex 0 0 0
  vertex 2 3 0
  vertex 0 3 0
 endloop
endfacet
endsolid quad
)");
  const TriangleMesh quad = load_mesh(dir / "quad.stl");
  EXPECT_EQ(quad.triangle_count(), 2u);
  EXPECT_NEAR(quad.surface_area(), 6.0, 1e-6);
}

TEST(MeshLoader, ErrorsNameTheFile) {
  test::ScratchDir dir;
  auto expect_error = [](const std::filesystem::path& p) {
    try {
      (void)load_mesh(p);
      ADD_FAILURE() << "no error for " << p;
    } catch (const io::ReadError& e) {
      EXPECT_EQ(e.file(), p);
      EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("mesh"), std::string::npos) << e.what();
    }
  };
  expect_error(dir / "absent.obj");
  test::write_file(dir / "notes.txt", "hello");
  expect_error(dir / "notes.txt");
  test::write_file(dir / "garbage.dae", "this is not XML at all");
  expect_error(dir / "garbage.dae");
  test::write_file(dir / "empty.obj", "# no faces\nv 0 0 0\n");
  expect_error(dir / "empty.obj");
  test::write_file(dir / "garbage.stl", std::string(10, '\x01'));
  expect_error(dir / "garbage.stl");
}

}  // namespace
}  // namespace speleo::sim
