// A user of vbd::io: writes a tet box (Gmsh .msh) and a cloth grid (OBJ, and PLY read back
// through load_surface_mesh, assimp's reader where vbd has it) into the working directory and
// reads them back. Exits non-zero when what is read differs from what was written.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <vbd/io/surface_io.hpp>
#include <vbd/io/tet_io.hpp>
#include <vbd/mesh/builders.hpp>

namespace {

bool near(const vbd::Vec3d& a, const vbd::Vec3d& b) {
  return std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2]) < 1e-9;
}

}  // namespace

int main() {
  using namespace vbd;
  const std::filesystem::path dir = std::filesystem::current_path() / "consumer_io_files";
  std::filesystem::create_directories(dir);

  const TetMesh box = make_tet_box(2, 2, 3, {{0.2, 0.2, 0.3}});
  write_msh(dir / "box.msh", box);
  const TetMesh box_read = load_tet_mesh(dir / "box.msh");
  if (box_read.X.size() != box.X.size() || box_read.tets != box.tets) return 1;
  for (std::size_t i = 0; i < box.X.size(); ++i)
    if (!near(box_read.X[i], box.X[i])) return 2;

  const TriMesh cloth = make_cloth_grid(3, 4, 0.3, 0.4);
  write_obj(dir / "cloth.obj", cloth);
  const TriMesh cloth_read = read_obj(dir / "cloth.obj");
  if (cloth_read.X.size() != cloth.X.size() || cloth_read.tris.size() != cloth.tris.size()) return 3;

  write_ply(dir / "cloth.ply", cloth);
  // assimp's reader where the build has it, else only the library's own ASCII PLY reader.
  std::size_t ply_vertices = 0, ply_tris = 0;
  if (surface_io_uses_assimp()) {
    const TriMesh m = load_surface_mesh(dir / "cloth.ply");
    ply_vertices = m.X.size();
    ply_tris = m.tris.size();
  }
  const FrameMesh own = read_ply(dir / "cloth.ply");
  if (surface_io_uses_assimp() && (ply_vertices != own.X.size() || ply_tris != own.tris.size()))
    return 4;
  if (own.X.size() != cloth.X.size() || own.tris.size() != cloth.tris.size()) return 4;

  std::printf("io: %zu tets and %zu + %zu triangles back (surface reader: %s)\n",
              box_read.tets.size(), cloth_read.tris.size(), own.tris.size(),
              surface_io_uses_assimp() ? "assimp" : "built-in");
  return 0;
}
