/// \file
/// Surface (triangle) mesh input and output.
///
/// load_surface_mesh reads OBJ, PLY, STL, glTF / GLB, FBX and every other format assimp knows
/// when vbd is built with VBD_WITH_ASSIMP (see <vbd/config.hpp>); without assimp it reads OBJ
/// with the built-in reader and rejects other formats with a message saying so. The built-in
/// OBJ reader (parse_obj / read_obj) and the PLY reader for the ASCII PLY the library writes
/// (parse_ply / read_ply) are always available.
///
/// Every surface mesh read (a TriMesh result) goes through the same steps, in this order:
///   1. each mesh instance of the scene is placed by its node transform (assimp) and all are
///      merged into one TriMesh (merge_meshes), polygons fan-triangulated (triangulate);
///   2. positions are mapped x' = transform · (scale · x) (homogeneous, row-major 4×4); a
///      transform that mirrors (negative determinant) also flips the winding, so faces that
///      were counter-clockwise seen from outside stay so;
///   3. weld: vertices at identical positions are merged, then (weld_tolerance > 0) vertices
///      closer than weld_tolerance; triangles that lose a vertex to welding are dropped;
///   4. vertices no triangle uses are removed (the others keep their order).
/// The as-written readers (FrameMesh results: parse_obj with ObjReadOptions, parse_ply,
/// read_frame_mesh) skip steps 2 to 4. Errors are vbd::InvalidInput naming the file (and the
/// line, for the built-in OBJ and PLY readers):
///   "cube.obj:12: face vertex index 9 out of range (8 vertices in the file)".
/// No assimp type appears in this header.
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <iosfwd>
#include <span>
#include <string_view>
#include <vector>

#include "vbd/core/types.hpp"
#include "vbd/mesh/mesh.hpp"

namespace vbd {

/// How a surface mesh is read: the steps listed at the top of this file.
struct SurfaceReadOptions {
  /// Merge vertices at identical positions (assimp's JoinIdenticalVertices with normals,
  /// texture coordinates and colors removed first, then across meshes). STL files, which
  /// store every triangle with its own three vertices, need it to become a connected surface.
  bool weld = true;
  /// > 0: also merge vertices closer than this distance (in output units, after scale and
  /// transform). Needs weld.
  double weld_tolerance = 0.0;
  /// Fan-triangulate polygons. false: a face with more than 3 vertices is an error.
  bool triangulate = true;
  /// All mesh instances of the scene, each placed by its node transform, in one TriMesh.
  /// false: only the first mesh instance (depth-first in the node graph).
  bool merge_meshes = true;
  /// Unit scale applied to file coordinates first (0.01: centimetres to metres).
  double scale = 1.0;
  /// Row-major 4×4 applied after the scale: x' = T · [scale · x; 1] (last row 0 0 0 1).
  std::array<double, 16> transform = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
};

/// What a reader did besides returning the mesh.
struct SurfaceReadInfo {
  std::size_t meshes = 0;                 ///< mesh instances merged
  std::size_t welded_vertices = 0;        ///< vertices removed by vbd's weld (not assimp's)
  std::size_t dropped_triangles = 0;      ///< triangles repeating a vertex (after welding), removed
  std::size_t skipped_primitives = 0;     ///< points and lines, ignored
  std::size_t unreferenced_vertices = 0;  ///< vertices no triangle uses, removed
};

/// True when load_surface_mesh goes through assimp (VBD_WITH_ASSIMP).
bool surface_io_uses_assimp();

/// A frame of a simulation as `vbd run` writes it: positions, triangles and line segments
/// (springs, edges), in file order. The frame readers keep it as written: nothing is welded,
/// transformed or removed, so vertex i of the file is vertex i here, a vertex only a line uses
/// included.
struct FrameMesh {
  std::vector<Vec3d> X;                     ///< #V positions
  std::vector<std::array<Index, 3>> tris;   ///< triangles (polygons fan-triangulated)
  std::vector<std::array<Index, 2>> lines;  ///< line segments (polylines split into segments)
};

/// Built-in OBJ reader: "v x y z [w]" (extra color values allowed), "f" with "i", "i/t",
/// "i//n" or "i/t/n" items, 1-based or negative (relative) indices, polygons fan-triangulated;
/// other statements (vt, vn, l, p, o, g, s, usemtl, mtllib, ...) are ignored, lines and
/// points counted as skipped primitives. `name` is only used in messages.
TriMesh parse_obj(std::string_view content, std::string_view name,
                  const SurfaceReadOptions& options = {}, SurfaceReadInfo* info = nullptr);
/// Reads the file (regular files up to max_mesh_file_bytes) and parses it as parse_obj does.
TriMesh read_obj(const std::filesystem::path& path, const SurfaceReadOptions& options = {},
                 SurfaceReadInfo* info = nullptr);

/// How the OBJ reader reads a file as written (the FrameMesh overloads of parse_obj and
/// read_obj, which read_frame_mesh uses): no scale or transform, no welding, triangles that
/// repeat a vertex and vertices no element uses kept, a file without faces accepted, so vertex
/// i of the file is vertex i of the FrameMesh. Pass a named ObjReadOptions (a bare `{}` would
/// also match the SurfaceReadOptions overload).
struct ObjReadOptions {
  /// Read `l` statements ("l i j ...", items as for faces) as line segments, a polyline split
  /// into its consecutive pairs. false: ignored, as the TriMesh overload does.
  bool lines = true;
  /// Fan-triangulate polygons. false: a face with more than 3 vertices is an error.
  bool triangulate = true;
};

/// The same OBJ parser as the TriMesh overload, the file read as written (ObjReadOptions).
/// InvalidInput names `name`, the line and what was expected, with the TriMesh overload's
/// messages ("a.obj:7: line vertex index 9 out of range (4 vertices in the file)").
FrameMesh parse_obj(std::string_view content, std::string_view name, const ObjReadOptions& options);
/// Reads the file (regular files up to max_mesh_file_bytes) and parses it as the FrameMesh
/// parse_obj does.
FrameMesh read_obj(const std::filesystem::path& path, const ObjReadOptions& options);

/// Reads any supported surface format (see the top of this file).
TriMesh load_surface_mesh(const std::filesystem::path& path, const SurfaceReadOptions& options = {},
                          SurfaceReadInfo* info = nullptr);

/// The library's PLY reader: reads the ASCII PLY that write_ply writes (vertices, faces,
/// edges; write_ply writes the first two, `vbd run` all three for its frames, springs as
/// edges): a `vertex` element with x, y, z, a `face` element with a `vertex_indices` (or
/// `vertex_index`) list (polygons fan-triangulated) and an `edge` element with vertex1,
/// vertex2, as written (nothing welded or removed, vertex i of the file is vertex i of the
/// FrameMesh); other elements and properties (normals, colors, ...) are checked to be numbers
/// and skipped. ASCII only: binary PLY is an error (load_surface_mesh
/// reads it through assimp). Unlike load_surface_mesh it keeps the edges and the vertices no
/// face uses, and needs no assimp. InvalidInput names `name`, the line and what was expected
/// ("a.ply:13: edge 0: vertex index 7 out of range [0, 2) (0-based)").
FrameMesh parse_ply(std::string_view content, std::string_view name);
/// Reads the file (regular files up to max_mesh_file_bytes) and parses it as parse_ply does.
FrameMesh read_ply(const std::filesystem::path& path);

/// Reads a `.obj`, `.ply` or `.vtu` frame file (by extension, any case): OBJ through read_obj
/// with ObjReadOptions, ASCII PLY through read_ply. Binary PLY goes
/// through load_surface_mesh without welding (assimp builds only): triangles only, and, unlike
/// the text formats, degenerate triangles and vertices no triangle uses are removed. A `.vtu`
/// frame goes through io::read_vtu_cells (vbd/io/vtu.hpp): its triangles, then the boundary
/// triangles of its tets (boundary_triangles), and its lines.
FrameMesh read_frame_mesh(const std::filesystem::path& path);

/// Writers. `x`: empty, or #V positions written instead of mesh.X (a frame of a simulation).
/// Doubles are written in their shortest exact form. InvalidInput for out-of-range indices, a
/// wrong-sized `x` or an output path that cannot be opened; std::runtime_error when writing
/// fails.
void write_obj(std::ostream& out, const TriMesh& mesh, std::span<const Vec3d> x = {});
/// Writes the file at `path` (created or truncated); the same text as the stream overload.
void write_obj(const std::filesystem::path& path, const TriMesh& mesh,
               std::span<const Vec3d> x = {});
/// ASCII PLY with double vertex properties and an int vertex_indices list; parse_ply / read_ply
/// read it back exactly.
void write_ply(std::ostream& out, const TriMesh& mesh, std::span<const Vec3d> x = {});
/// Writes the file at `path` (created or truncated); the same text as the stream overload.
void write_ply(const std::filesystem::path& path, const TriMesh& mesh,
               std::span<const Vec3d> x = {});

}  // namespace vbd
