// Frame readers (read_frame_mesh, and the library readers it uses: parse_obj with
// ObjReadOptions, parse_ply, in include/vbd/io/surface_io.hpp): a frame is read as written,
// line segments included, vertex order kept, nothing welded or removed; bad frames give an
// error naming the file and line.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>

#include "vbd/core/error.hpp"
#include "vbd/io/surface_io.hpp"
#include "vbd/io/vtu.hpp"
#include "vbd/mesh/builders.hpp"
#include "vbd/mesh/mesh.hpp"

namespace vbd {
namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "(no error)";
}

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("vbd_frame_" + std::to_string(std::random_device{}()) + "_" + name);
}

bool same_points(const std::vector<Vec3d>& a, const std::vector<Vec3d>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 3; ++k)
      if (a[i][k] != b[i][k]) return false;
  return true;
}

// What `vbd run` writes for a cloth strip with a spring: vertex normals, "f i//i", "l i j",
// and a vertex only a line uses.
constexpr const char* OBJ_FRAME =
    "# vbd frame 3, t = 0.05 s\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 2 2\n"
    "vn 0 0 1\nvn 0 0 1\nvn 0 0 1\nvn 0 0 1\n"
    "f 1//1 2//2 3//3\nf 1//1 3//3 4//4\n"
    "l 3 5\n";

TEST(FrameIo, ObjKeepsLinesOrderAndUnusedVertices) {
  const FrameMesh m = parse_obj(OBJ_FRAME, "a.obj", ObjReadOptions{});
  ASSERT_EQ(m.X.size(), 5U);
  EXPECT_EQ(m.X[4][0], 2.0);  // used by the line only: kept, in place
  ASSERT_EQ(m.tris.size(), 2U);
  EXPECT_EQ(m.tris[1], (std::array<Index, 3>{0, 2, 3}));
  ASSERT_EQ(m.lines.size(), 1U);
  EXPECT_EQ(m.lines[0], (std::array<Index, 2>{2, 4}));
}

TEST(FrameIo, ObjPolygonsPolylinesAndRelativeIndices) {
  const FrameMesh m = parse_obj(
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf -4 -3 -2 -1\nl 1/1 2 3 4\n", "b.obj", ObjReadOptions{});
  ASSERT_EQ(m.tris.size(), 2U);  // the quad, fan-triangulated
  EXPECT_EQ(m.tris[0], (std::array<Index, 3>{0, 1, 2}));
  EXPECT_EQ(m.tris[1], (std::array<Index, 3>{0, 2, 3}));
  ASSERT_EQ(m.lines.size(), 3U);  // the polyline, one segment per consecutive pair
  EXPECT_EQ(m.lines[2], (std::array<Index, 2>{2, 3}));
}

// The OBJ reader's options: `l` kept or ignored, polygons split or refused, and a file of
// lines only (springs) is a frame, not an error as it is for the surface reader.
TEST(FrameIo, ObjReadOptions) {
  const std::string text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\nl 1 3\n";
  ObjReadOptions o;
  o.lines = false;
  FrameMesh m = parse_obj(text, "c.obj", o);
  EXPECT_EQ(m.tris.size(), 2U);
  EXPECT_TRUE(m.lines.empty());
  o = {};
  o.triangulate = false;
  EXPECT_NE(error_of([&] { parse_obj(text, "c.obj", o); })
                .find("c.obj:5: face has 4 vertices and triangulate is off"),
            std::string::npos);
  m = parse_obj("v 0 0 0\nv 1 0 0\nl 1 2\n", "springs.obj", ObjReadOptions{});
  EXPECT_EQ(m.X.size(), 2U);
  EXPECT_TRUE(m.tris.empty());
  ASSERT_EQ(m.lines.size(), 1U);
  EXPECT_EQ(m.lines[0], (std::array<Index, 2>{0, 1}));
  // A triangle repeating a vertex is kept as written (the surface reader drops it).
  m = parse_obj("v 0 0 0\nv 1 0 0\nf 1 2 2\n", "d.obj", ObjReadOptions{});
  ASSERT_EQ(m.tris.size(), 1U);
  EXPECT_EQ(m.tris[0], (std::array<Index, 3>{0, 1, 1}));
  // The same file through the TriMesh overload (default options): unchanged behaviour.
  EXPECT_NE(error_of([] { parse_obj("v 0 0 0\nv 1 0 0\nl 1 2\n", "springs.obj"); })
                .find("springs.obj:3: no triangles found"),
            std::string::npos);
}

TEST(FrameIo, ObjErrorsNameTheFileAndLine) {
  auto err = [](const char* text) {
    return error_of([&] { parse_obj(text, "bad.obj", ObjReadOptions{}); });
  };
  EXPECT_NE(err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").find("bad.obj:4: face vertex index 9 out of range (3 vertices in the file)"),
            std::string::npos)
      << err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  EXPECT_NE(err("v 0 0 0\nv 1 0 0\nl 1 2\nl 2 7\nv 0 1 0\n").find("bad.obj:4: line vertex index 7 out of range (3 vertices in the file)"),
            std::string::npos)
      << err("v 0 0 0\nv 1 0 0\nl 1 2\nl 2 7\nv 0 1 0\n");
  EXPECT_NE(err("v 0 0 0\nv 1 0 0\nl 1 2/1/1/1\n").find("bad.obj:3: line item '2/1/1/1'"),
            std::string::npos);
  EXPECT_NE(err("v 0 0 0\nl 1\n").find("bad.obj:2: line has 1 vertices, expected at least 2"),
            std::string::npos);
  EXPECT_NE(err("v 0 0 0\nv 0 0 1\nl 0 1\n").find("bad.obj:3: line vertex index 0"),
            std::string::npos);
  EXPECT_NE(err("v 0 0 0\nv 0 0 1\nl 1 -3\n").find("bad.obj:3: relative line vertex index -3"),
            std::string::npos);
  EXPECT_NE(err("v 0 nan 0\n").find("bad.obj:1:"), std::string::npos);
  EXPECT_NE(err("v 0 0\n").find("bad.obj:1: expected 'v x y z'"), std::string::npos);
  EXPECT_NE(err("v 0 0 0\nv 0 0 1\nl 1 x\n").find("bad.obj:3: line vertex index 'x' is not an integer"),
            std::string::npos);
}

// What `vbd run` writes as PLY: float or double positions and normals, a uchar/int face list,
// an edge element.
constexpr const char* PLY_FRAME =
    "ply\nformat ascii 1.0\ncomment vbd frame 3, t = 0.05 s\nelement vertex 5\n"
    "property double x\nproperty double y\nproperty double z\n"
    "property double nx\nproperty double ny\nproperty double nz\n"
    "element face 2\nproperty list uchar int vertex_indices\n"
    "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n"
    "0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n0 1 0 0 0 1\n2 2 2 0 0 0\n"
    "3 0 1 2\n3 0 2 3\n"
    "2 4\n";

TEST(FrameIo, PlyKeepsEdgesAndOrder) {
  const FrameMesh m = parse_ply(PLY_FRAME, "a.ply");
  const FrameMesh o = parse_obj(OBJ_FRAME, "a.obj", ObjReadOptions{});
  EXPECT_TRUE(same_points(m.X, o.X));
  EXPECT_EQ(m.tris, o.tris);
  EXPECT_EQ(m.lines, o.lines);
}

TEST(FrameIo, PlyErrorsNameTheFileAndLine) {
  auto err = [](const std::string& text) {
    return error_of([&] { parse_ply(text, "bad.ply"); });
  };
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\nelement edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n";
  EXPECT_NE(err(head + "0 0 0\n1 0 0\n0 7\n").find("bad.ply:13: edge 0: vertex index 7 out of range [0, 2)"),
            std::string::npos)
      << err(head + "0 0 0\n1 0 0\n0 7\n");
  EXPECT_NE(err(head + "0 0 0\n1 0 0\n").find("bad.ply:12: unexpected end of file"),
            std::string::npos)
      << err(head + "0 0 0\n1 0 0\n");
  EXPECT_NE(err(head + "0 0 0\n1 0\n0 1\n").find("bad.ply:12:"), std::string::npos);
  EXPECT_NE(err(head + "0 0 0 5\n1 0 0\n0 1\n").find("bad.ply:11: vertex 0: 4 values, expected 3"),
            std::string::npos)
      << err(head + "0 0 0 5\n1 0 0\n0 1\n");
  EXPECT_NE(err("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\n")
                .find("no 'end_header'"),
            std::string::npos);
  EXPECT_NE(err("ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n")
                .find("bad.ply:4: unknown PLY type 'quad'"),
            std::string::npos);
  EXPECT_NE(err("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n")
                .find("bad.ply:3: element 'vertex' has no x, y and z"),
            std::string::npos);
  EXPECT_NE(err("solid x\n").find("bad.ply:1: not a PLY file"), std::string::npos);
  EXPECT_NE(err("\nply\nformat ascii 1.0\nend_header\n").find("bad.ply:1: not a PLY file"),
            std::string::npos);
  EXPECT_NE(err("ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar int x\n"
                "property float y\nproperty float z\nend_header\n1 0 0 0\n")
                .find("bad.ply:4: property 'x' must be a scalar, not a list"),
            std::string::npos);
  EXPECT_NE(err("ply\nformat binary_little_endian 1.0\nend_header\n").find("binary PLY"),
            std::string::npos);
  // A list count larger than what the line holds.
  EXPECT_NE(err("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                "end_header\n0 0 0\n1 0 0\n0 1 0\n9 0 1 2\n")
                .find("bad.ply:13: list count 9"),
            std::string::npos);
}

TEST(FrameIo, ReadFrameMeshRoundTripsTheLibraryWriters) {
  const TriMesh sphere = make_icosphere(1.0, 1);
  for (const char* ext : {".obj", ".ply"}) {
    const auto path = temp_file(std::string("sphere") + ext);
    if (std::string(ext) == ".obj") write_obj(path, sphere); else write_ply(path, sphere);
    const FrameMesh m = read_frame_mesh(path);
    std::filesystem::remove(path);
    EXPECT_TRUE(same_points(m.X, sphere.X)) << ext;  // exact: the writers print shortest round-trip doubles
    EXPECT_EQ(m.tris, sphere.tris) << ext;
    EXPECT_TRUE(m.lines.empty());
  }
}

// A .vtu frame as `vbd run --format vtu` writes it (io::write_vtu_cells): a tet, a triangle
// and a line, read back through io::read_vtu_cells; the tet is drawn by its 4 faces.
TEST(FrameIo, ReadFrameMeshReadsTheLibrarysVtuFrames) {
  const std::vector<Vec3d> x = {{{0, 0, 0}}, {{1, 0, 0}}, {{0, 1, 0}}, {{0, 0, 1}},
                                {{2, 0, 0}}, {{2, 1, 0}}, {{3, 0.5, 0.25}}};
  const std::vector<std::array<Index, 4>> tets = {{0, 1, 2, 3}};
  const std::vector<std::array<Index, 3>> tris = {{4, 5, 6}};
  const std::vector<std::array<Index, 2>> lines = {{3, 6}};
  const std::vector<Vec3d> v(x.size(), Vec3d{{0.5, 0, -1}});
  io::VtuCells cells;
  cells.x = x;
  cells.tets = tets;
  cells.triangles = tris;
  cells.lines = lines;
  cells.velocity = v;
  cells.time = 0.125;
  const auto path = temp_file("frame_0003.vtu");
  io::write_vtu_cells(path.string(), cells);
  const FrameMesh m = read_frame_mesh(path);
  const io::VtuFrame f = io::read_vtu_cells(path);
  std::filesystem::remove(path);
  EXPECT_TRUE(same_points(m.X, x));
  ASSERT_EQ(m.tris.size(), 5U);  // the triangle, then the tet's boundary
  EXPECT_EQ(m.tris[0], tris[0]);
  TetMesh t;
  t.X = x;
  t.tets = tets;
  const auto boundary = boundary_triangles(t);
  const std::vector<std::array<Index, 3>> drawn(m.tris.begin() + 1, m.tris.end());
  EXPECT_EQ(drawn, boundary);
  EXPECT_EQ(m.lines, lines);
  EXPECT_EQ(f.tets, tets);
  EXPECT_TRUE(same_points(f.velocity, v));
  EXPECT_EQ(f.time, 0.125);
}

TEST(FrameIo, VtuErrorsNameTheFileAndLine) {
  io::VtuCells cells;
  const std::vector<Vec3d> x = {{{0, 0, 0}}, {{1, 0, 0}}, {{0, 1, 0}}};
  const std::vector<std::array<Index, 3>> tris = {{0, 1, 2}};
  cells.x = x;
  cells.triangles = tris;
  const std::string good = io::vtu_cells_text(cells);
  auto err = [](const std::string& text) {
    return error_of([&] { io::parse_vtu_cells(text, "bad.vtu"); });
  };
  auto line_of = [&](const std::string& what) {
    return std::to_string(1 + std::count(good.begin(), good.begin() + std::ptrdiff_t(good.find(what)), '\n'));
  };
  EXPECT_EQ(err(good), "(no error)");
  std::string s = good;
  s.replace(s.find("0 1 2\n"), 6, "0 1 7\n");  // the connectivity
  EXPECT_NE(err(s).find("bad.vtu:" + line_of("Name=\"connectivity\"") +
                        ": cell 0: vertex index 7 out of range [0, 3)"),
            std::string::npos)
      << err(s);
  s = good;
  s.replace(s.find("NumberOfPoints=\"3\""), 18, "NumberOfPoints=\"4\"");
  EXPECT_NE(err(s).find("bad.vtu:" + line_of("<DataArray type=\"Float64\" Name=\"Points\"") +
                        ": <Points>: expected 4 points"),
            std::string::npos)
      << err(s);
  s = good;
  const std::string types = "Name=\"types\" format=\"ascii\">\n5\n";
  s.replace(s.find(types), types.size(), "Name=\"types\" format=\"ascii\">\n12\n");  // a hexahedron
  EXPECT_NE(err(s).find(": cell 0: VTK cell type 12 is not read"), std::string::npos) << err(s);
  s = good;
  s.replace(s.find("format=\"ascii\"", s.find("Name=\"Points\"")), 14, "format=\"binary\"");
  EXPECT_NE(err(s).find("expected \"ascii\""), std::string::npos) << err(s);
  EXPECT_NE(err("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\">\n").find("bad.vtu:2: not a VTK UnstructuredGrid"),
            std::string::npos)
      << err("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\">\n");
  EXPECT_NE(err(good.substr(0, good.find("<Cells>"))).find("no <Cells> DataArray \"connectivity\""),
            std::string::npos);
}

TEST(FrameIo, ReadFrameMeshRefusesOtherFilesByName) {
  EXPECT_NE(error_of([] { read_frame_mesh("frame_0001.stl"); })
                .find("frame_0001.stl: unsupported frame file extension '.stl' (expected .obj, .ply or .vtu)"),
            std::string::npos);
  EXPECT_NE(error_of([] { read_frame_mesh("/nonexistent/frame.obj"); }).find("/nonexistent/frame.obj"),
            std::string::npos);
}

TEST(FrameIo, BinaryPlyGoesThroughTheSurfaceReader) {
  if (!surface_io_uses_assimp()) GTEST_SKIP() << "built without assimp";
  const auto path = temp_file("binary.ply");
  {
    std::ofstream out(path, std::ios::binary);
    out << "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
           "property float y\nproperty float z\nelement face 1\n"
           "property list uchar int vertex_indices\nend_header\n";
    const float v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    out.write(reinterpret_cast<const char*>(v), sizeof v);
    const unsigned char n = 3;
    const std::int32_t f[3] = {0, 1, 2};
    out.write(reinterpret_cast<const char*>(&n), 1);
    out.write(reinterpret_cast<const char*>(f), sizeof f);
  }
  const FrameMesh m = read_frame_mesh(path);
  std::filesystem::remove(path);
  ASSERT_EQ(m.X.size(), 3U);
  ASSERT_EQ(m.tris.size(), 1U);
  EXPECT_EQ(m.X[1][0], 1.0);
}

}  // namespace
}  // namespace vbd
