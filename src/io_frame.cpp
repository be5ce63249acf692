// Frame readers: a simulation frame as `vbd run` writes it, kept as written (vertex i of the
// file is vertex i of the FrameMesh, line segments kept), through the library's readers: OBJ
// through parse_obj with ObjReadOptions (src/io_obj.cpp), ASCII PLY through parse_ply
// (src/io_ply.cpp), .vtu through io::read_vtu_cells (src/io_vtu.cpp). Binary PLY goes through
// load_surface_mesh (assimp), triangles only.
#include <string>
#include <vector>

#include "io_text.hpp"
#include "vbd/core/error.hpp"
#include "vbd/io/surface_io.hpp"
#include "vbd/io/vtu.hpp"
#include "vbd/mesh/mesh.hpp"

namespace vbd {

namespace {
using namespace detail::io;
}  // namespace

FrameMesh read_frame_mesh(const std::filesystem::path& path) {
  const std::string ext = lower(path.extension().string());
  if (ext != ".obj" && ext != ".ply" && ext != ".vtu")
    fail(path.string(), "unsupported frame file extension " + quote(path.extension().string()) +
                            " (expected .obj, .ply or .vtu)");
  if (ext == ".vtu") {
    // The library's VTU reader (vbd/io/vtu.hpp); a tet body is drawn by its boundary.
    io::VtuFrame v = io::read_vtu_cells(path);
    FrameMesh m;
    m.tris = std::move(v.triangles);
    if (!v.tets.empty()) {
      TetMesh t;
      t.X = v.x;
      t.tets = std::move(v.tets);
      const auto boundary = boundary_triangles(t);
      m.tris.insert(m.tris.end(), boundary.begin(), boundary.end());
    }
    m.X = std::move(v.x);
    m.lines = std::move(v.lines);
    return m;
  }
  if (ext == ".obj") return read_obj(path, ObjReadOptions{});  // as written, `l` lines kept
  const std::string content = read_file(path);
  // Binary PLY (the header's format line says so): the surface reader (assimp), without
  // welding.
  bool binary = false;
  {
    TokenLines header(content, path.string());
    while (header.next()) {
      const auto& tok = header.tokens();
      if (tok[0] == "end_header") break;
      if (tok[0] == "format" && tok.size() >= 2 && tok[1].substr(0, 6) == "binary") binary = true;
    }
  }
  if (binary) {
    SurfaceReadOptions o;
    o.weld = false;
    TriMesh t = load_surface_mesh(path, o);
    FrameMesh m;
    m.X = std::move(t.X);
    m.tris = std::move(t.tris);
    return m;
  }
  return parse_ply(content, path.string());
}

}  // namespace vbd
