// JSON scene files: strict schema errors (key path, line and column), and that a file builds
// the same Model as the equivalent C++ calls.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <string>

#include "vbd/core/error.hpp"
#include "vbd/io/scene.hpp"
#include "vbd/io/tet_io.hpp"
#include "vbd/mesh/builders.hpp"
#include "vbd/solver/solver.hpp"

using namespace vbd;

namespace {

std::string error_of(const std::string& text) {
  try {
    build_scene<double>(parse_scene(text, "scene.json"));
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "";
}

// A scene with one object whose JSON members (inside the object) are `object_extra`.
std::string one_object(const std::string& object_extra, const std::string& top_extra = "") {
  return "{\n  \"objects\": [\n    {\"shape\": {\"type\": \"tet_box\", \"cells\": [2, 1, 1], "
         "\"size\": [2, 1, 1]}" +
         object_extra + "}\n  ]" + top_extra + "\n}\n";
}

#define EXPECT_ERROR(text, fragment)                                         \
  do {                                                                       \
    const std::string msg_ = error_of(text);                                 \
    EXPECT_NE(msg_.find(fragment), std::string::npos) << "message: " << msg_; \
  } while (0)

std::filesystem::path scenes_dir() {
  return std::filesystem::path(VBD_TEST_DATA_DIR) / ".." / ".." / ".." / "scenes";
}

}  // namespace

TEST(SceneFile, UnknownKeyNamesItsPathLineAndTheAllowedKeys) {
  const std::string text =
      "{\n"
      "  \"objects\": [\n"
      "    {\"shape\": {\"type\": \"tet_ball\"}},\n"
      "    {\"shape\": {\"type\": \"tet_ball\"},\n"
      "     \"material\": {\"youngs_modulus\": 1e5,\n"
      "                  \"yong\": 3}}\n"
      "  ]\n"
      "}\n";
  EXPECT_EQ(error_of(text),
            "scene.json:6:19: objects[1].material: unknown key \"yong\"; expected one of: model, "
            "youngs_modulus, poisson_ratio, density, damping");
  EXPECT_ERROR("{\"objects\": [], \"frame\": 3}", "scene.json:1:17: (top level): unknown key \"frame\"");
  EXPECT_ERROR(one_object("", ", \"solver\": {\"iteration\": 3}"), "solver: unknown key \"iteration\"");
}

TEST(SceneFile, WrongTypesAndRangesNameTheKey) {
  EXPECT_ERROR(one_object("", ", \"frames\": \"ten\""),
               "frames: expected an integer in [1, 10000000], got a string");
  EXPECT_ERROR(one_object("", ", \"frames\": 2.5"), "frames: expected an integer in [1, 10000000], got 2.5");
  EXPECT_ERROR(one_object("", ", \"fps\": 0"), "fps: expected a frame rate in [0.1, 1e6] (1/s), got 0");
  EXPECT_ERROR(one_object("", ", \"gravity\": [0, -9.81]"), "gravity: expected an array of 3 numbers, got an array of 2");
  EXPECT_ERROR(one_object("", ", \"gravity\": [0, \"a\", 0]"), "gravity[1]: expected a number in [-1e6, 1e6] (m/s^2), got a string");
  EXPECT_ERROR(one_object("", ", \"gravity\": [0, 1e999, 0]"), "out of the range of a double");
  EXPECT_ERROR(one_object("", ", \"drag\": -0.5"), "drag: expected a drag rate in [0, 1e6] (1/s), got -0.5");
  EXPECT_ERROR(one_object("", ", \"drag\": \"air\""), "drag: expected a drag rate in [0, 1e6] (1/s), got a string");
  EXPECT_ERROR(one_object(", \"material\": {\"poisson_ratio\": 0.5}"),
               "objects[0].material.poisson_ratio: expected a number in [0, 0.5), got 0.5");
  EXPECT_ERROR(one_object(", \"material\": {\"model\": \"rubber\"}"),
               "objects[0].material.model: unknown value \"rubber\"; expected one of \"neo_hookean\", \"stvk\"");
  EXPECT_ERROR(one_object(", \"velocity\": true"), "objects[0].velocity: expected an array of 3 numbers, got a boolean");
  EXPECT_ERROR("{\"objects\": 3}", "objects: expected an array, got a number");
  EXPECT_ERROR("{\"objects\": []}", "objects: expected at least one object");
  EXPECT_ERROR("{\"frames\": 3}", "(top level): missing required key \"objects\"");
  EXPECT_ERROR("[1]", "scene.json:1:1: (top level): expected an object, got an array");
  EXPECT_ERROR("{\"objects\": [{\"shape\": {\"type\": \"cube\"}}]}",
               "objects[0].shape.type: unknown value \"cube\"");
  // A key allowed for another shape type is unknown for this one.
  EXPECT_ERROR("{\"objects\": [{\"shape\": {\"type\": \"tet_ball\", \"size\": [1, 1, 1]}}]}",
               "objects[0].shape: unknown key \"size\"; expected one of: type, cells, radius");
}

TEST(SceneFile, HugeCountsAndBadIndicesAreCleanErrors) {
  EXPECT_ERROR("{\"objects\": [{\"shape\": {\"type\": \"tet_box\", \"cells\": [1000, 1000, 1000]}}]}",
               "objects[0].shape.cells: 1000000000 cells, more than the limit");
  EXPECT_ERROR("{\"objects\": [{\"shape\": {\"type\": \"tet_box\", \"cells\": [1e12, 1, 1]}}]}",
               "objects[0].shape.cells[0]: expected an integer in [1, 1000], got 1000000000000");
  EXPECT_ERROR("{\"objects\": [{\"shape\": {\"type\": \"tet_box\", \"cells\": [0, 1, 1]}}]}",
               "cells[0]: expected an integer in [1, 1000], got 0");
  EXPECT_ERROR(one_object(", \"pins\": [{\"vertices\": [-1]}]"),
               "objects[0].pins[0].vertices[0]: expected an integer in [0, 2147483646], got -1");
  EXPECT_ERROR(one_object(", \"pins\": [{\"vertices\": [12]}]"),
               "objects[0].pins[0]: vertex 12 out of range: object \"objects[0]\" has 12 vertices");
  EXPECT_ERROR(one_object(", \"pins\": [{\"box\": {\"min\": [5, 5, 5], \"max\": [6, 6, 6]}}]"),
               "objects[0].pins[0]: selects no vertex");
  EXPECT_ERROR(one_object(", \"pins\": [{}]"), "objects[0].pins[0]: expected \"vertices\"");
  EXPECT_ERROR(one_object(", \"transform\": {\"scale\": [1, -1, 1]}"), "objects[0].transform.scale: expected positive");
  EXPECT_ERROR("{\"objects\": [{\"shape\": {\"type\": \"tet_box\", \"cells\": [1, 1, 1], \"size\": [1e100, 1e100, 1e100]}}]}",
               "objects[0].shape.size[0]: expected a number in [-1e9, 1e9] (m), got 1e+100");
  EXPECT_ERROR("{\"objects\": [{\"shape\": {\"type\": \"tet_box\", \"cells\": [1, 1, 1], \"size\": [1e8, 1e8, 1e8]},"
               " \"initial_state\": {\"type\": \"scaled\", \"scale\": [1e9, 1, 1]}}]}",
               "objects[0].initial_state: vertex 0 starts at a position out of range");
  EXPECT_ERROR(one_object(", \"transform\": {\"rotations\": [{\"axis\": [0, 0, 0], \"degrees\": 9}]}"),
               "objects[0].transform.rotations[0].axis: expected a non-zero direction");
}

TEST(SceneFile, TruncatedFilesAreErrorsWithALocation) {
  const std::string full = one_object(", \"pins\": [{\"vertices\": [0, 3]}]", ", \"frames\": 4");
  ASSERT_EQ(error_of(full), "");
  for (std::size_t n = 0; n + 1 < full.size(); ++n) {
    const std::string msg = error_of(full.substr(0, n));
    EXPECT_EQ(msg.rfind("scene.json", 0), 0u) << n << ": " << msg;
  }
  EXPECT_ERROR(full.substr(0, 40), "scene.json:3:");
}

TEST(SceneFile, MissingAndBrokenMeshFilesNameTheFile) {
  const auto dir = std::filesystem::temp_directory_path() / "vbd_test_scene_mesh";
  std::filesystem::create_directories(dir / "meshes");
  {
    std::ofstream bad(dir / "meshes" / "bad.msh");
    bad << "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 2 1 2\n";
  }
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream f(dir / name);
    f << text;
    return dir / name;
  };
  const auto missing = write("missing.json",
                             "{\"objects\": [{\"shape\": {\"type\": \"tet_file\", \"path\": \"meshes/nope.msh\"}}]}");
  try {
    build_scene<double>(read_scene(missing));
    ADD_FAILURE() << "no error";
  } catch (const InvalidInput& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("missing.json:1:14: objects[0].shape"), std::string::npos) << msg;
    EXPECT_NE(msg.find("nope.msh"), std::string::npos) << msg;
  }
  const auto bad = write("bad.json",
                         "{\"objects\": [{\"shape\": {\"type\": \"tet_file\", \"path\": \"meshes/bad.msh\"}}]}");
  try {
    build_scene<double>(read_scene(bad));
    ADD_FAILURE() << "no error";
  } catch (const InvalidInput& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.msh"), std::string::npos) << msg;
  }
  EXPECT_THROW(read_scene(dir / "no_such_scene.json"), InvalidInput);
  std::filesystem::remove_all(dir);
}

TEST(SceneFile, RelativeMeshPathsResolveAgainstTheSceneDirectory) {
  const auto dir = std::filesystem::temp_directory_path() / "vbd_test_scene_rel";
  std::filesystem::create_directories(dir / "meshes");
  const TetMesh box = make_tet_box(2, 2, 1, {{1.0, 1.0, 0.5}});
  write_msh(dir / "meshes" / "box.msh", box);
  {
    std::ofstream f(dir / "s.json");
    f << R"({"objects": [{"shape": {"type": "tet_file", "path": "meshes/box.msh"},
                          "transform": {"translation": [0, 2, 0]}}]})";
  }
  const auto s = build_scene<double>(read_scene(dir / "s.json"));
  ASSERT_EQ(s.model.num_vertices(), Index(box.X.size()));
  EXPECT_EQ(s.model.num_elements(), box.tets.size());
  for (std::size_t v = 0; v < box.X.size(); ++v) EXPECT_EQ(s.model.rest_positions()[v][1], box.X[v][1] + 2.0);
  std::filesystem::remove_all(dir);
}

TEST(SceneFile, CapsuleShapeIsTheBuildersAndItsLimitsAreCleanErrors) {
  const SceneDescription d = parse_scene(
      R"({"objects": [{"shape": {"type": "tet_capsule", "radius": 0.1, "height": 0.4, "cells": 4},
                       "transform": {"translation": [0, 1, 0]}}]})",
      "capsule.json");
  const BuiltScene<double> s = build_scene<double>(d);
  const TetMesh expected = make_tet_capsule(0.1, 0.4, 4, {{0.0, 1.0, 0.0}});
  ASSERT_EQ(s.model.num_vertices(), static_cast<Index>(expected.X.size()));
  for (std::size_t i = 0; i < expected.X.size(); ++i)
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(s.model.rest_positions()[i][c], expected.X[i][c], 1e-15) << "vertex " << i;
  EXPECT_ERROR("{\"objects\": [{\"shape\": {\"type\": \"tet_capsule\", \"cells\": 5}}]}",
               "objects[0].shape.cells: expected an even number of cells across, got 5");
  EXPECT_ERROR("{\"objects\": [{\"shape\": {\"type\": \"tet_capsule\", \"height\": -1}}]}",
               "objects[0].shape.height: expected a number in [0, 1000000000], got -1");
  EXPECT_ERROR("{\"objects\": [{\"shape\": {\"type\": \"tet_capsule\", \"cells\": 160, \"height\": 1e6}}]}",
               "objects[0].shape.height: height / radius = 4000000 at 160 cells across needs more than "
               "4096000 cells");
  EXPECT_ERROR("{\"objects\": [{\"shape\": {\"type\": \"tet_capsule\", \"size\": [1, 1, 1]}}]}",
               "objects[0].shape: unknown key \"size\"; expected one of: type, cells, radius, height");
}

TEST(SceneFile, BuildsTheSameModelAsTheEquivalentCalls) {
  const std::string text = R"({
    "gravity": [0, -5, 0], "drag": 0.25,
    "frames": 7, "fps": 24, "substeps": 3,
    "solver": {"iterations": 11, "chebyshev": true, "chebyshev_rho": 0.9, "initialization": "inertia"},
    "objects": [
      {"name": "beam",
       "shape": {"type": "tet_box", "cells": [4, 2, 2], "size": [2, 0.5, 0.5]},
       "material": {"model": "stvk", "youngs_modulus": 2e6, "poisson_ratio": 0.25, "density": 800, "damping": 0.01},
       "transform": {"rotations": [{"axis": [0, 0, 1], "degrees": 90}], "translation": [1, 2, 3]},
       "pins": [{"vertices": [0, 1]}]},
      {"name": "cloth",
       "shape": {"type": "cloth_grid", "cells": [3, 2], "size": [1.5, 1]},
       "material": {"youngs_modulus": 1e5, "thickness": 0.002, "areal_density": 0.3, "bending_stiffness": 0.01},
       "animated": [{"vertices": [0], "linear_velocity": [1, 0, 0]}]}
    ],
    "colliders": [{"type": "plane", "point": [0, -1, 0], "normal": [0, 2, 0], "k_c": 5e4, "mu_c": 0.2}]
  })";
  const SceneDescription d = parse_scene(text, "scene.json");
  const BuiltScene<double> s = build_scene<double>(d);

  Model<double> m;
  SolidMaterial solid;
  solid.model = SolidModel::stvk;
  solid.youngs_modulus = 2e6;
  solid.poisson_ratio = 0.25;
  solid.density = 800;
  solid.damping = 0.01;
  TetMesh beam = make_tet_box(4, 2, 2, {{2.0, 0.5, 0.5}}, {{-1.0, -0.25, -0.25}});
  for (auto& x : beam.X) x = Vec3d{{-x[1] + 1.0, x[0] + 2.0, x[2] + 3.0}};  // 90° about z, then +t
  const Index b0 = m.add_tet_mesh(beam, solid, "beam").first_vertex;
  m.fix_vertex(b0 + 0);
  m.fix_vertex(b0 + 1);
  ClothMaterial cloth;
  cloth.youngs_modulus = 1e5;
  cloth.thickness = 0.002;
  cloth.areal_density = 0.3;
  cloth.bending_stiffness = 0.01;
  const TriMesh grid = make_cloth_grid(3, 2, 1.5, 1.0, {{-0.75, 0.0, 0.5}}, {{1.0, 0.0, 0.0}}, {{0.0, 0.0, -1.0}});
  const Index c0 = m.add_cloth(grid, cloth, "cloth").first_vertex;
  RigidMotion motion;
  motion.linear_velocity = {{1.0, 0.0, 0.0}};
  const Index pin[1] = {c0};
  m.add_kinematic_group(pin, motion);
  m.add_plane({{0.0, -1.0, 0.0}}, {{0.0, 1.0, 0.0}}, 5e4, 0.2);
  m.finalize();

  ASSERT_EQ(s.model.num_vertices(), m.num_vertices());
  EXPECT_EQ(s.model.num_elements(), m.num_elements());
  EXPECT_EQ(s.model.block<StVKTet<double>>().elements.size(), m.block<StVKTet<double>>().elements.size());
  EXPECT_EQ(s.model.block<StVKMembrane<double>>().elements.size(), m.block<StVKMembrane<double>>().elements.size());
  EXPECT_EQ(s.model.block<DihedralBending<double>>().elements.size(),
            m.block<DihedralBending<double>>().elements.size());
  for (Index v = 0; v < m.num_vertices(); ++v) {
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(s.model.rest_positions()[v][k], m.rest_positions()[v][k], 1e-12) << "vertex " << v;
    EXPECT_NEAR(s.model.masses()[v], m.masses()[v], 1e-12 * m.masses()[v]) << "vertex " << v;
    EXPECT_EQ(s.model.constraints()[v], m.constraints()[v]) << "vertex " << v;
  }
  ASSERT_EQ(s.model.planes().size(), 1u);
  EXPECT_EQ(s.model.planes()[0].normal[1], 1.0);
  EXPECT_EQ(s.model.planes()[0].k_c, 5e4);
  EXPECT_EQ(s.model.planes()[0].mu_c, 0.2);
  ASSERT_EQ(s.model.kinematic_groups().size(), 1u);
  EXPECT_EQ(s.model.kinematic_groups()[0].vertices, std::vector<Index>{c0});
  EXPECT_EQ(s.model.kinematic_groups()[0].motion.linear_velocity[0], 1.0);
  // Settings and run values.
  EXPECT_EQ(s.settings.gravity[1], -5.0);
  EXPECT_EQ(s.settings.drag, 0.25);
  EXPECT_EQ(s.settings.iterations, 11);
  EXPECT_TRUE(s.settings.chebyshev);
  EXPECT_EQ(s.settings.chebyshev_rho, 0.9);
  EXPECT_EQ(s.settings.initialization, Initialization::inertia);
  EXPECT_EQ(s.frames, 7);
  EXPECT_EQ(s.fps, 24.0);
  EXPECT_EQ(s.substeps, 3);
  EXPECT_EQ(s.contacts, nullptr);  // two objects but no contact section... see below
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(s.objects[1].first_vertex, c0);
  EXPECT_EQ(s.initial_positions.size(), std::size_t(m.num_vertices()));
}

TEST(SceneFile, InitialStates) {
  const auto build = [](const std::string& state) {
    return build_scene<double>(parse_scene(
        one_object(", \"pins\": [{\"vertices\": [0]}], \"velocity\": [1, 2, 3], \"initial_state\": " + state),
        "scene.json"));
  };
  const auto rest = build("{\"type\": \"rest\"}");
  const auto& X = rest.model.rest_positions();
  for (std::size_t v = 0; v < X.size(); ++v)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(rest.initial_positions[v][k], X[v][k]);
  EXPECT_EQ(rest.initial_velocities[0][0], 0.0);  // pinned
  EXPECT_EQ(rest.initial_velocities[1][1], 2.0);

  const auto a = build("{\"type\": \"random\", \"seed\": 3}"), b = build("{\"type\": \"random\", \"seed\": 3}"),
             c = build("{\"type\": \"random\", \"seed\": 4}");
  bool differs = false;
  for (std::size_t v = 0; v < X.size(); ++v)
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(a.initial_positions[v][k], b.initial_positions[v][k]);  // seeded: reproducible
      differs = differs || a.initial_positions[v][k] != c.initial_positions[v][k];
      EXPECT_GE(a.initial_positions[v][k], (k == 0 ? -1.0 : -0.5));  // inside the rest bounding box
      EXPECT_LE(a.initial_positions[v][k], (k == 0 ? 1.0 : 0.5));
    }
  EXPECT_TRUE(differs);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(a.initial_positions[0][k], X[0][k]);  // pinned stays

  const auto flat = build("{\"type\": \"flattened\", \"axis\": \"z\"}");
  for (std::size_t v = 1; v < X.size(); ++v) EXPECT_NEAR(flat.initial_positions[v][2], 0.0, 1e-15);

  const auto scaled = build("{\"type\": \"scaled\", \"scale\": [3, 1, 1]}");
  for (std::size_t v = 1; v < X.size(); ++v) EXPECT_NEAR(scaled.initial_positions[v][0], 3.0 * X[v][0], 1e-12);

  EXPECT_ERROR(one_object(", \"initial_state\": {\"type\": \"rest\", \"seed\": 2}"),
               "objects[0].initial_state.seed: only for type \"random\"");
  EXPECT_ERROR(one_object(", \"initial_state\": {\"type\": \"flattened\", \"axis\": \"w\"}"),
               "objects[0].initial_state.axis: unknown value \"w\"");
}

TEST(SceneFile, ContactSetOnlyWhenAsked) {
  const std::string two = R"({"objects": [
      {"shape": {"type": "tet_box", "cells": [1, 1, 1], "size": [1, 1, 1]}},
      {"shape": {"type": "tet_box", "cells": [1, 1, 1], "size": [1, 1, 1]}, "transform": {"translation": [3, 0, 0]}}])";
  EXPECT_EQ(build_scene<double>(parse_scene(two + "}", "s.json")).contacts, nullptr);
  const auto with = build_scene<double>(parse_scene(two + R"(, "contact": {"k_c": 1e4, "ccd_interval": 2}})", "s.json"));
  ASSERT_NE(with.contacts, nullptr);
  EXPECT_EQ(with.contacts->params().k_c, 1e4);
  EXPECT_FALSE(with.contacts->params().self_contact);
  EXPECT_EQ(with.ccd_interval, 2);
  EXPECT_EQ(with.contacts->params().candidate_margin, ContactParams{}.candidate_margin);
  const auto margin = build_scene<double>(
      parse_scene(two + R"(, "contact": {"candidate_margin": 2.5}})", "s.json"));
  ASSERT_NE(margin.contacts, nullptr);
  EXPECT_EQ(margin.contacts->params().candidate_margin, 2.5);
  EXPECT_ERROR(two + R"(, "contact": {"candidate_margin": -1}})", "contact.candidate_margin");
  EXPECT_ERROR(two + R"(, "contact": {"candidate_margin": 11}})", "contact.candidate_margin");
  EXPECT_EQ(build_scene<double>(parse_scene(two + R"(, "contact": {"body_contact": false}})", "s.json")).contacts,
            nullptr);
  const auto sphere = build_scene<double>(parse_scene(
      one_object("", R"(, "colliders": [{"type": "sphere", "center": [0, -3, 0], "radius": 1, "subdivisions": 1}])"),
      "s.json"));
  ASSERT_NE(sphere.contacts, nullptr);
  ASSERT_EQ(sphere.collider_meshes.size(), 1u);
  EXPECT_EQ(sphere.collider_meshes[0].tris.size(), 80u);
  for (const auto& x : sphere.collider_meshes[0].X) EXPECT_NEAR(norm(x - Vec3d{{0.0, -3.0, 0.0}}), 1.0, 1e-12);
  // Tearing and contacts do not combine: a clear error, not a failure later.
  EXPECT_ERROR(R"({"objects": [{"shape": {"type": "cloth_grid", "cells": [2, 2]}, "material": {"tear_stretch": 1.5}}],
                  "colliders": [{"type": "box", "min": [-1, -2, -1], "max": [1, -1, 1]}]})",
               "contacts and tearing cannot be combined");
}

TEST(SceneFile, EveryDemoSceneParsesAndBuilds) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(scenes_dir())) {
    if (entry.path().extension() != ".json") continue;
    ++count;
    SCOPED_TRACE(entry.path().string());
    const SceneDescription d = read_scene(entry.path());
    const BuiltScene<double> s = build_scene<double>(d);
    EXPECT_GT(s.model.num_vertices(), 0);
    EXPECT_EQ(s.initial_positions.size(), std::size_t(s.model.num_vertices()));
    EXPECT_FALSE(d.description.empty());
  }
  EXPECT_GE(count, 11);
}

TEST(SceneFile, CoarseCorrectionKeys) {
  const std::string text = one_object(
      "", R"(, "solver": {"coarse_correction": true, "coarse_cells": 6,
                         "coarse_correction_interval": 5, "coarse_reassembly_interval": 3})");
  const auto s = build_scene<double>(parse_scene(text, "scene.json"));
  EXPECT_TRUE(s.settings.coarse_correction);
  EXPECT_EQ(s.settings.coarse_cells, 6);
  EXPECT_EQ(s.settings.coarse_correction_interval, 5);
  EXPECT_EQ(s.settings.coarse_reassembly_interval, 3);
  EXPECT_ERROR(one_object("", R"(, "solver": {"coarse_cells": 0})"), "solver.coarse_cells");
  EXPECT_ERROR(one_object("", R"(, "solver": {"coarse_cells": 17})"), "solver.coarse_cells");
  EXPECT_ERROR(one_object("", R"(, "solver": {"coarse_reassembly_interval": 0})"),
               "solver.coarse_reassembly_interval");
  EXPECT_ERROR(one_object("", R"(, "solver": {"coarse_correction": 1})"),
               "solver.coarse_correction");
}

TEST(SceneFile, ChunkKey) {
  const auto s = build_scene<double>(
      parse_scene(one_object("", R"(, "solver": {"min_chunk_vertices": 8})"), "scene.json"));
  EXPECT_EQ(s.settings.min_chunk_vertices, 8);
  EXPECT_EQ(build_scene<double>(parse_scene(one_object(""), "scene.json")).settings.min_chunk_vertices,
            SolverSettings{}.min_chunk_vertices);
  EXPECT_ERROR(one_object("", R"(, "solver": {"min_chunk_vertices": 0})"),
               "solver.min_chunk_vertices");
  EXPECT_ERROR(one_object("", R"(, "solver": {"min_chunk_vertices": 2.5})"),
               "solver.min_chunk_vertices");
}

TEST(SceneFile, BackendKeyIsOneOfTheSolvers) {
  EXPECT_EQ(parse_scene(one_object(""), "s.json").backend, "");
  EXPECT_EQ(parse_scene(one_object("", R"(, "backend": "cuda")"), "s.json").backend, "cuda");
  EXPECT_EQ(parse_scene(one_object("", R"(, "backend": "omp")"), "s.json").backend, "omp");
  EXPECT_ERROR(one_object("", R"(, "backend": "gpu")"),
               "backend: unknown value \"gpu\"; expected one of \"cpu\", \"cuda\", \"omp\"");
  EXPECT_ERROR(one_object("", R"(, "backend": 1)"), "backend: expected one of");
}

// Per-object contact keys: "contacts": false makes a body a ghost to mesh contacts (it falls
// through the collider floor while the other box lands), "contact_thickness" sets the distance
// its surface keeps (the box rests that far above the floor, not at d_hat).
TEST(SceneFile, PerObjectContactKeys) {
  const std::string text = R"({"fps": 60, "gravity": [0, -9.81, 0],
    "contact": {"k_c": 1e6, "d_hat": 0.002, "body_contact": false},
    "objects": [
      {"shape": {"type": "tet_box", "cells": [2, 2, 2], "size": [0.2, 0.2, 0.2]},
       "transform": {"translation": [-0.3, 0.15, 0]}, "contact_thickness": 0.04},
      {"shape": {"type": "tet_box", "cells": [2, 2, 2], "size": [0.2, 0.2, 0.2]},
       "transform": {"translation": [0.3, 0.15, 0]}, "contacts": false}],
    "colliders": [{"type": "box", "min": [-1, -0.1, -1], "max": [1, 0, 1]}]})";
  BuiltScene<double> b = build_scene<double>(parse_scene(text, "s.json"));
  ASSERT_NE(b.contacts, nullptr);
  EXPECT_TRUE(b.contacts->body_contacts(0));
  EXPECT_FALSE(b.contacts->body_contacts(1));
  Solver<double> s(std::make_shared<const Model<double>>(std::move(b.model)), b.settings);
  s.set_contacts(b.contacts, b.ccd_interval);
  for (int k = 0; k < 90; ++k) ASSERT_TRUE(s.step(1.0 / 60.0).ok()) << "step " << k;
  // τ = 0.04 (the box) + 0.001 (the floor, d_hat / 2) above the floor's top at y = 0.
  EXPECT_GT(s.bounds(0).lo[1], 0.035);
  EXPECT_LT(s.bounds(0).lo[1], 0.045);
  EXPECT_LT(s.bounds(1).lo[1], -0.5);  // fell through

  EXPECT_ERROR(one_object(R"(, "contact_thickness": -0.1)"), "objects[0].contact_thickness");
  EXPECT_ERROR(one_object(R"(, "contacts": 1)"), "objects[0].contacts");
  // At most an eighth of the scene's extent (the box's diagonal, 2.45 m here): half of
  // contact.d_hat's cap, as a pair's distance is the sum of two thicknesses.
  EXPECT_ERROR(one_object(R"(, "contact_thickness": 0.4)"),
               "objects[0].contact_thickness: 0.4 m, expected at most 0.125 of the scene's extent");
  EXPECT_EQ(error_of(one_object(R"(, "contact_thickness": 0.3)")), "");
}

// The per-object contact keys reach every connected piece of an object, and only its: an
// object of two separate boxes (one mesh file) has two surface bodies, so the next object's
// surface body is 2, not 1.
TEST(SceneFile, PerObjectContactKeysCoverEveryPieceOfAnObject) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("vbd_test_scene_pieces_" + std::to_string(std::random_device{}()));
  std::filesystem::create_directories(dir);
  TetMesh two = make_tet_box(1, 1, 1, {{0.2, 0.2, 0.2}});
  const TetMesh other = make_tet_box(1, 1, 1, {{0.2, 0.2, 0.2}}, {{0.5, 0.0, 0.0}});
  const Index n = Index(two.X.size());
  two.X.insert(two.X.end(), other.X.begin(), other.X.end());
  for (auto t : other.tets) {
    for (Index& v : t) v += n;
    two.tets.push_back(t);
  }
  write_msh(dir / "two.msh", two);
  for (const bool second_is_ghost : {false, true}) {
    {
      std::ofstream f(dir / "s.json");
      f << R"({"contact": {"body_contact": true},
               "objects": [{"shape": {"type": "tet_file", "path": "two.msh"}, "contacts": )"
        << (second_is_ghost ? "true" : "false") << R"(},
                           {"shape": {"type": "tet_box", "cells": [1, 1, 1], "size": [0.2, 0.2, 0.2]},
                            "transform": {"translation": [0, 1, 0]}, "contacts": )"
        << (second_is_ghost ? "false" : "true") << "}]}";
    }
    const auto s = build_scene<double>(read_scene(dir / "s.json"));
    ASSERT_NE(s.contacts, nullptr);
    const auto& bodies = s.model.bodies();
    ASSERT_EQ(bodies.size(), 2U);
    for (std::size_t b = 0; b < 2; ++b)
      for (Index v = bodies[b].first_vertex; v < bodies[b].first_vertex + bodies[b].num_vertices; ++v)
        EXPECT_EQ(s.contacts->body_contacts(s.contacts->surface_body(v)), (b == 1) != second_is_ghost)
            << "object " << b << ", vertex " << v << (second_is_ghost ? " (second a ghost)" : "");
    EXPECT_EQ(s.contacts->surface_body(bodies[1].first_vertex), 2);  // pieces 0 and 1 are object 0's
  }
  std::filesystem::remove_all(dir);
}
