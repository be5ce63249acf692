// Surface mesh readers and writers (include/vbd/io/surface_io.hpp): the built-in OBJ reader
// (always), assimp formats when vbd is built with VBD_WITH_ASSIMP (STL welding, glTF node
// transforms and merging, PLY), the read options, and the writers' round trips.
#include "vbd/io/surface_io.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "vbd/config.hpp"
#include "vbd/core/error.hpp"
#include "vbd/mesh/builders.hpp"
#include "vbd/mesh/mesh.hpp"

namespace vbd {
namespace {

std::filesystem::path data(const std::string& name) {
  return std::filesystem::path(VBD_TEST_DATA_DIR) / name;
}

class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    m_path = std::filesystem::temp_directory_path() /
             (std::string("vbd_io_") + info->test_suite_name() + "_" + info->name() + "_" +
              std::to_string(std::random_device{}()));  // unique across concurrent runs
    std::filesystem::remove_all(m_path);
    std::filesystem::create_directories(m_path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(m_path, ec);
  }
  std::filesystem::path operator/(const std::string& name) const { return m_path / name; }

 private:
  std::filesystem::path m_path;
};

void expect_error(const std::function<void()>& f, const std::vector<std::string>& parts) {
  try {
    f();
  } catch (const InvalidInput& e) {
    const std::string msg = e.what();
    for (const auto& p : parts)
      EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
    return;
  }
  ADD_FAILURE() << "no InvalidInput thrown";
}

Vec3d centroid(const std::vector<Vec3d>& X) {
  Vec3d c{{0, 0, 0}};
  for (const Vec3d& x : X) c += x;
  return c * (1.0 / double(X.size()));
}

// Every triangle of a convex closed surface faces away from the centroid.
void expect_outward(const TriMesh& m) {
  const Vec3d c = centroid(m.X);
  for (std::size_t f = 0; f < m.tris.size(); ++f) {
    const Vec3d& a = m.X[static_cast<std::size_t>(m.tris[f][0])];
    const Vec3d& b = m.X[static_cast<std::size_t>(m.tris[f][1])];
    const Vec3d& d = m.X[static_cast<std::size_t>(m.tris[f][2])];
    const Vec3d n = cross(b - a, d - a);
    EXPECT_GT(dot(n, (a + b + d) * (1.0 / 3.0) - c), 0.0) << "triangle " << f;
  }
}

// ---- built-in OBJ reader ------------------------------------------------------------------

TEST(SurfaceIo, BuiltinObjSampleWithQuadsNegativeIndicesAndSlashForms) {
  SurfaceReadInfo info;
  const TriMesh m = read_obj(data("quad_cube.obj"), {}, &info);
  EXPECT_EQ(m.X.size(), 8u);
  EXPECT_EQ(m.tris.size(), 12u);  // 6 quads, fan-triangulated
  EXPECT_EQ(info.skipped_primitives, 1u);
  EXPECT_EQ(info.welded_vertices, 0u);
  EXPECT_NO_THROW(validate(m));
  expect_outward(m);
  // "f -8 -7 -3 -4" after 8 vertices is "f 1 2 6 5".
  EXPECT_EQ(m.tris[4], (std::array<Index, 3>{0, 1, 5}));
  EXPECT_EQ(m.tris[5], (std::array<Index, 3>{0, 5, 4}));
}

TEST(SurfaceIo, ObjForwardReferencesUnusedVerticesAndTriangulateOff) {
  // Vertex 1 is used by no face: removed, the others keep their order.
  SurfaceReadInfo info;
  const TriMesh m =
      parse_obj("f 2 3 4\nv 5 5 5\nv 0 0 0\nv 1 0 0\nv 0 1 0\n", "fwd.obj", {}, &info);
  ASSERT_EQ(m.X.size(), 3u);
  EXPECT_EQ(m.X[1][0], 1.0);
  EXPECT_EQ(m.tris[0], (std::array<Index, 3>{0, 1, 2}));
  EXPECT_EQ(info.unreferenced_vertices, 1u);
  SurfaceReadOptions o;
  o.triangulate = false;
  expect_error([&] { read_obj(data("quad_cube.obj"), o); },
               {"quad_cube.obj:16: face has 4 vertices and triangulate is off"});
}

TEST(SurfaceIo, ScaleTransformAndMirror) {
  SurfaceReadOptions o;
  o.scale = 0.5;
  o.transform = {1, 0, 0, 10, 0, 1, 0, 20, 0, 0, 1, 30, 0, 0, 0, 1};
  TriMesh m = read_obj(data("quad_cube.obj"), o);
  EXPECT_EQ(m.X[6][0], 10.5);
  EXPECT_EQ(m.X[6][1], 20.5);
  EXPECT_EQ(m.X[6][2], 30.5);
  expect_outward(m);
  // A mirror flips the winding back so the faces still point outwards.
  o = {};
  o.transform = {-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  m = read_obj(data("quad_cube.obj"), o);
  EXPECT_EQ(m.X[6][0], -1.0);
  expect_outward(m);
}

TEST(SurfaceIo, WeldExactAndWithinTolerance) {
  // Two triangles sharing an edge, stored as a soup; vertex 5 is 1e-9 off vertex 1.
  const std::string soup =
      "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
      "v 0 1 0\nv 1 0 0\nv 1.000000001 1 0\n"
      "v 1 1 0\nv 1 0 0\nv 1 0.0000000001 0\n"
      "f 1 2 3\nf 4 5 6\nf 7 8 9\n";
  SurfaceReadInfo info;
  SurfaceReadOptions o;
  o.weld = false;
  TriMesh m = parse_obj(soup, "soup.obj", o, &info);
  EXPECT_EQ(m.X.size(), 9u);
  EXPECT_EQ(m.tris.size(), 3u);
  o.weld = true;
  m = parse_obj(soup, "soup.obj", o, &info);
  EXPECT_EQ(m.X.size(), 6u);  // (0, 1, 0) once and (1, 0, 0) twice more: exact duplicates
  EXPECT_EQ(info.welded_vertices, 3u);
  EXPECT_EQ(m.tris.size(), 3u);
  o.weld_tolerance = 1e-6;
  m = parse_obj(soup, "soup.obj", o, &info);
  // (1.000000001, 1, 0) merges into (1, 1, 0); (1, 1e-10, 0) into (1, 0, 0), which makes the
  // third triangle degenerate.
  EXPECT_EQ(m.X.size(), 4u);
  EXPECT_EQ(info.welded_vertices, 5u);
  EXPECT_EQ(info.dropped_triangles, 1u);
  EXPECT_EQ(m.tris.size(), 2u);
  EXPECT_NO_THROW(validate(m));
}

TEST(SurfaceIo, ObjErrorsNameFileAndLine) {
  const std::string v3 = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  expect_error([&] { parse_obj(v3 + "f 1 2 0\n", "a.obj"); },
               {"a.obj:4: face vertex index 0 (OBJ indices start at 1)"});
  expect_error([&] { parse_obj(v3 + "# c\nf 1 2 9\n", "b.obj"); },
               {"b.obj:5: face vertex index 9 out of range (3 vertices in the file)"});
  expect_error([&] { parse_obj(v3 + "f -1 -2 -4\n", "c.obj"); },
               {"c.obj:4: relative face vertex index -4 refers before the first vertex"});
  expect_error([&] { parse_obj("v 0 0\n", "d.obj"); }, {"d.obj:1: expected 'v x y z'"});
  expect_error([&] { parse_obj("v 0 abc 0\n", "e.obj"); },
               {"e.obj:1: coordinate 'abc' is not a number"});
  expect_error([&] { parse_obj("v 0 0 0\nv 0 nan 0\n", "f.obj"); },
               {"f.obj:2: coordinate 'nan' is not finite"});
  expect_error([&] { parse_obj(v3 + "f 1 2\n", "g.obj"); },
               {"g.obj:4: face has 2 vertices, expected at least 3"});
  expect_error([&] { parse_obj(v3 + "f 1/x 2 3\n", "h.obj"); },
               {"h.obj:4: face item '1/x': 'x' is not an integer"});
  expect_error([&] { parse_obj(v3 + "f 1/1/1/1 2 3\n", "i.obj"); }, {"i.obj:4: face item"});
  expect_error([&] { parse_obj(v3 + "l 1 2\n", "j.obj"); }, {"j.obj:4: no triangles found"});
  expect_error([&] { parse_obj(std::string("\x89PNG\r\n\x1a\n\0\0", 10), "k.obj"); },
               {"k.obj:3: no triangles found"});
}

TEST(SurfaceIo, OptionsAreChecked) {
  SurfaceReadOptions o;
  o.scale = 0;
  expect_error([&] { parse_obj("", "o.obj", o); }, {"o.obj: option scale"});
  o = {};
  o.transform[15] = 2;
  expect_error([&] { parse_obj("", "o.obj", o); }, {"o.obj: option transform: the last row"});
  o = {};
  o.weld = false;
  o.weld_tolerance = 1e-3;
  expect_error([&] { parse_obj("", "o.obj", o); }, {"needs weld = true"});
}

// ---- writers ------------------------------------------------------------------------------

TriMesh awkward_surface() {
  TriMesh m = make_cloth_grid(3, 2, 1.0 / 3.0, 0.7, Vec3d{{0.1, -2e-9, 1e10}});
  m.X[0][2] = 1.0 / 7.0;
  return m;
}

TEST(SurfaceIo, ObjRoundTripIsBitExactAndTakesFramePositions) {
  const TriMesh m = awkward_surface();
  SurfaceReadOptions o;
  o.weld = false;
  std::ostringstream s;
  write_obj(s, m);
  const TriMesh r = parse_obj(s.str(), "rt.obj", o);
  ASSERT_EQ(r.X.size(), m.X.size());
  for (std::size_t i = 0; i < m.X.size(); ++i)
    for (int d = 0; d < 3; ++d) EXPECT_EQ(r.X[i][d], m.X[i][d]);
  EXPECT_EQ(r.tris, m.tris);

  std::vector<Vec3d> x = m.X;
  for (Vec3d& p : x) p[2] += 1.5;
  TempDir dir;
  write_obj(dir / "frame.obj", m, x);
  const TriMesh f = read_obj(dir / "frame.obj", o);
  for (std::size_t i = 0; i < x.size(); ++i) EXPECT_EQ(f.X[i][2], x[i][2]);
  expect_error([&] { write_obj(s, m, std::span<const Vec3d>(x.data(), 2)); },
               {"write_obj", "2 positions"});
}

TEST(SurfaceIo, PlyWriterHeaderAndBody) {
  const TriMesh m = awkward_surface();
  std::ostringstream s;
  write_ply(s, m);
  const std::string text = s.str();
  EXPECT_EQ(text.rfind("ply\nformat ascii 1.0\n", 0), 0u);
  EXPECT_NE(text.find("element vertex " + std::to_string(m.X.size()) + "\n"), std::string::npos);
  EXPECT_NE(text.find("element face " + std::to_string(m.tris.size()) + "\n"), std::string::npos);
  EXPECT_NE(text.find("property list uchar int vertex_indices\nend_header\n"), std::string::npos);
  TriMesh bad = m;
  bad.tris[1][0] = -1;
  expect_error([&] { write_ply(s, bad); }, {"write_ply: triangle 1", "out of range"});
}

// parse_ply / read_ply read back what write_ply writes, bit for bit, with the frame
// positions, and keep a vertex no triangle uses (the assimp reader removes it).
TEST(SurfaceIo, PlyRoundTripIsBitExactAndTakesFramePositions) {
  TriMesh m = awkward_surface();
  m.X.push_back(Vec3d{{-0.0, 1e-300, 3.0 / 11.0}});  // used by no triangle
  std::ostringstream s;
  write_ply(s, m);
  const FrameMesh r = parse_ply(s.str(), "rt.ply");
  ASSERT_EQ(r.X.size(), m.X.size());
  for (std::size_t i = 0; i < m.X.size(); ++i)
    for (int d = 0; d < 3; ++d) EXPECT_EQ(r.X[i][d], m.X[i][d]);
  EXPECT_TRUE(std::signbit(r.X.back()[0]));
  EXPECT_EQ(r.tris, m.tris);
  EXPECT_TRUE(r.lines.empty());

  std::vector<Vec3d> x = m.X;
  for (Vec3d& p : x) p[2] += 1.5;
  TempDir dir;
  write_ply(dir / "frame.ply", m, x);
  const FrameMesh f = read_ply(dir / "frame.ply");
  ASSERT_EQ(f.X.size(), x.size());
  for (std::size_t i = 0; i < x.size(); ++i) EXPECT_EQ(f.X[i][2], x[i][2]);
  EXPECT_EQ(f.tris, m.tris);
  expect_error([&] { read_ply(dir / "missing.ply"); }, {"missing.ply", "cannot open"});
  std::string text = s.str();
  text.replace(text.find("format ascii"), 12, "format binary_little_endian");
  expect_error([&] { parse_ply(text, "b.ply"); }, {"b.ply:2: binary PLY"});
}

// ---- load_surface_mesh --------------------------------------------------------------------

TEST(SurfaceIo, LoadSurfaceMeshReadsObj) {
  SurfaceReadInfo info;
  const TriMesh m = load_surface_mesh(data("quad_cube.obj"), {}, &info);
  EXPECT_EQ(m.X.size(), 8u);
  EXPECT_EQ(m.tris.size(), 12u);
  EXPECT_NO_THROW(validate(m));
  expect_outward(m);
  expect_error([] { load_surface_mesh(data("missing.obj")); }, {"missing.obj", "cannot open"});
}

#if VBD_WITH_ASSIMP

TEST(SurfaceIoAssimp, StlIsWeldedIntoAClosedSurface) {
  EXPECT_TRUE(surface_io_uses_assimp());
  SurfaceReadInfo info;
  TriMesh m = load_surface_mesh(data("tet_surface.stl"), {}, &info);
  EXPECT_EQ(m.X.size(), 4u);
  EXPECT_EQ(m.tris.size(), 4u);
  EXPECT_NO_THROW(validate(m));
  expect_outward(m);
  SurfaceReadOptions o;
  o.weld = false;
  m = load_surface_mesh(data("tet_surface.stl"), o);
  EXPECT_EQ(m.X.size(), 12u);  // a triangle soup
  EXPECT_EQ(m.tris.size(), 4u);
}

TEST(SurfaceIoAssimp, PlyRoundTripToFloatPrecision) {
  const TriMesh m = awkward_surface();
  TempDir dir;
  write_ply(dir / "m.ply", m);
  SurfaceReadOptions o;
  o.weld = false;
  const TriMesh r = load_surface_mesh(dir / "m.ply", o);
  ASSERT_EQ(r.X.size(), m.X.size());
  EXPECT_EQ(r.tris, m.tris);
  for (std::size_t i = 0; i < m.X.size(); ++i)
    for (int d = 0; d < 3; ++d)  // assimp stores floats
      EXPECT_NEAR(r.X[i][d], m.X[i][d], 1e-6 * (1.0 + std::abs(m.X[i][d])));
}

std::string base64(const std::vector<unsigned char>& bytes) {
  static const char* A = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t b0 = bytes[i];
    const std::uint32_t b1 = i + 1 < bytes.size() ? bytes[i + 1] : 0;
    const std::uint32_t b2 = i + 2 < bytes.size() ? bytes[i + 2] : 0;
    const std::uint32_t v = (b0 << 16) | (b1 << 8) | b2;
    out += A[(v >> 18) & 63];
    out += A[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? A[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? A[v & 63] : '=';
  }
  return out;
}

// A glTF scene: a root node scaling by 2 with two children instancing one tet-surface mesh,
// translated by (10, 0, 0) and (0, 0, -5).
std::string gltf_two_instances() {
  const float pos[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  const std::uint16_t idx[12] = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  std::vector<unsigned char> buf(sizeof pos + sizeof idx);
  std::memcpy(buf.data(), pos, sizeof pos);
  std::memcpy(buf.data() + sizeof pos, idx, sizeof idx);
  return R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],
"nodes":[{"children":[1,2],"scale":[2,2,2]},{"mesh":0,"translation":[10,0,0]},
         {"mesh":0,"translation":[0,0,-5]}],
"meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1,"mode":4}]}],
"buffers":[{"byteLength":72,"uri":"data:application/octet-stream;base64,)" +
         base64(buf) + R"("}],
"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":48,"target":34962},
               {"buffer":0,"byteOffset":48,"byteLength":24,"target":34963}],
"accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,1]},
             {"bufferView":1,"componentType":5123,"count":12,"type":"SCALAR"}]})";
}

TEST(SurfaceIoAssimp, GltfMeshInstancesAreMergedWithTheirNodeTransforms) {
  TempDir dir;
  {
    std::ofstream out(dir / "scene.gltf");
    out << gltf_two_instances();
  }
  SurfaceReadInfo info;
  TriMesh m = load_surface_mesh(dir / "scene.gltf", {}, &info);
  EXPECT_EQ(info.meshes, 2u);
  ASSERT_EQ(m.X.size(), 8u);
  ASSERT_EQ(m.tris.size(), 8u);
  EXPECT_NO_THROW(validate(m));
  // First instance: 2 * (x + (10, 0, 0)); second: 2 * (x + (0, 0, -5)).
  EXPECT_DOUBLE_EQ(m.X[1][0], 22.0);
  EXPECT_DOUBLE_EQ(m.X[4][2], -10.0);
  EXPECT_DOUBLE_EQ(m.X[7][2], -8.0);
  // The user transform comes after the node transforms.
  SurfaceReadOptions o;
  o.scale = 0.5;
  o.merge_meshes = false;
  m = load_surface_mesh(dir / "scene.gltf", o, &info);
  EXPECT_EQ(info.meshes, 1u);
  ASSERT_EQ(m.X.size(), 4u);
  EXPECT_DOUBLE_EQ(m.X[1][0], 11.0);
}

TEST(SurfaceIoAssimp, UnreadableFilesAreInvalidInput) {
  // (Not a truncated ASCII STL: assimp 5.2's STL importer leaks when it throws, which would
  // fail the LeakSanitizer CI run.)
  TempDir dir;
  std::ofstream(dir / "empty.stl").flush();
  std::ofstream(dir / "no_faces.ply")
      << "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n";
  std::ofstream(dir / "scene.xyz") << "garbage\n";
  expect_error([&] { load_surface_mesh(dir / "empty.stl"); },
               {"empty.stl: assimp could not read the file"});
  expect_error([&] { load_surface_mesh(dir / "no_faces.ply"); },
               {"no_faces.ply: assimp could not read the file"});
  expect_error([&] { load_surface_mesh(dir / "scene.xyz"); },
               {"scene.xyz: assimp could not read the file"});
}

#else

TEST(SurfaceIo, WithoutAssimpOtherFormatsAreRejected) {
  EXPECT_FALSE(surface_io_uses_assimp());
  expect_error([] { load_surface_mesh(data("tet_surface.stl")); },
               {"tet_surface.stl", "VBD_WITH_ASSIMP=OFF", ".obj"});
}

#endif

}  // namespace
}  // namespace vbd
