/// \file
/// Tetrahedral mesh input and output: Gmsh .msh (ASCII 2.x and 4.1), TetGen .node/.ele, legacy
/// VTK .vtk (UNSTRUCTURED_GRID, ASCII), and VTK XML .vtu (output only, for simulation frames).
///
/// Readers return a TetMesh that passes validate(): finite coordinates, indices in range, no
/// repeated vertex in a tet, positive rest volume. Elements that are not 4-node tetrahedra
/// (points, lines, triangles, hexahedra, 10-node tets, ...) are skipped and counted; tets listed
/// with negative orientation are reoriented (last two vertices swapped) and counted; a
/// degenerate tet is an error naming the element. Vertices keep the file's order, so per-vertex
/// data of the file maps one to one (unreferenced vertices are kept and counted).
///
/// Every reader error is a vbd::InvalidInput whose message starts with the file name and the
/// line number, then says what was expected:
///   "beam.msh:17: expected 4 node indices for element 12, got 3"
///   "ball.node:3: coordinate 'abc' is not a number"
/// The parse_* functions read from memory (`name` is only used in messages); read_* and
/// load_tet_mesh read the file, then parse it.
///
/// Writers write every double in its shortest form that reads back exactly, so write → read
/// reproduces the mesh bit for bit. They throw InvalidInput for a mesh with out-of-range indices
/// or mismatched span sizes, or an output path that cannot be opened; std::runtime_error when
/// writing fails.
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <iosfwd>
#include <span>
#include <string_view>

#include "vbd/core/types.hpp"
#include "vbd/mesh/mesh.hpp"

namespace vbd {

/// What a reader did besides returning the mesh.
struct TetReadInfo {
  std::size_t skipped_elements = 0;       ///< elements or cells that are not 4-node tets
  std::size_t reoriented_tets = 0;        ///< negatively oriented tets, fixed by a swap
  std::size_t unreferenced_vertices = 0;  ///< vertices no tet uses (kept)
};

// ---- Gmsh .msh, ASCII, format versions 2.0–2.2 and 4.1 -----------------------------------
/// Nodes may carry any positive tags, in any order and not contiguous (remapped to 0..#V-1 in
/// file order; duplicate tags are an error). Only element type 4 (4-node tetrahedron) is kept.
/// Sections other than $MeshFormat, $Nodes and $Elements ($PhysicalNames, $Entities,
/// $NodeData, ...) are skipped. Binary .msh files are rejected with a message saying so.
TetMesh parse_msh(std::string_view content, std::string_view name, TetReadInfo* info = nullptr);
/// Reads the file (regular files up to max_mesh_file_bytes) and parses it as parse_msh does.
TetMesh read_msh(const std::filesystem::path& path, TetReadInfo* info = nullptr);

// ---- TetGen .node + .ele -------------------------------------------------------------------
/// .node: "<#points> 3 <#attributes> <0|1 boundary markers>", then "<i> <x> <y> <z> [attributes]
/// [marker]"; .ele: "<#tets> <4|10 nodes per tet> <#attributes>", then "<j> <n0> ... [attributes]"
/// (of a 10-node tet the four corners are kept). Numbering starts at the first point's number
/// (0 or 1) and is consecutive; '#' starts a comment.
TetMesh parse_tetgen(std::string_view node_content, std::string_view node_name,
                     std::string_view ele_content, std::string_view ele_name,
                     TetReadInfo* info = nullptr);
/// `path` is the .node file, the .ele file, or their common stem; the other one is found by
/// replacing the extension.
TetMesh read_tetgen(const std::filesystem::path& path, TetReadInfo* info = nullptr);

// ---- Legacy VTK .vtk, ASCII, DATASET UNSTRUCTURED_GRID -----------------------------------
/// POINTS, CELLS (both the classic "<n> i0 ... i(n-1)" layout and the 5.1 OFFSETS /
/// CONNECTIVITY layout) and CELL_TYPES; cells of type 10 (VTK_TETRA) are kept, others skipped.
/// FIELD and METADATA blocks are skipped; reading stops at POINT_DATA / CELL_DATA.
TetMesh parse_vtk(std::string_view content, std::string_view name, TetReadInfo* info = nullptr);
/// Reads the file (regular files up to max_mesh_file_bytes) and parses it as parse_vtk does.
TetMesh read_vtk(const std::filesystem::path& path, TetReadInfo* info = nullptr);

/// Reads a tet mesh choosing the reader from the extension (case-insensitive): .msh, .node or
/// .ele (TetGen: the other file next to it), .vtk. Any other extension is an InvalidInput
/// listing the supported ones.
TetMesh load_tet_mesh(const std::filesystem::path& path, TetReadInfo* info = nullptr);

// ---- Writers -------------------------------------------------------------------------------
/// Gmsh 4.1 ASCII: one volume entity, node tags 1..#V, element tags 1..#T of type 4.
void write_msh(std::ostream& out, const TetMesh& mesh);
/// Writes the file at `path` (created or truncated); the same text as the stream overload.
void write_msh(const std::filesystem::path& path, const TetMesh& mesh);

/// TetGen, 1-based numbering, no attributes or markers.
void write_tetgen(std::ostream& node_out, std::ostream& ele_out, const TetMesh& mesh);
/// Writes `<path without extension>.node` and `<path without extension>.ele`.
void write_tetgen(const std::filesystem::path& path, const TetMesh& mesh);

/// Legacy VTK 3.0 ASCII UNSTRUCTURED_GRID with VTK_TETRA cells.
void write_vtk(std::ostream& out, const TetMesh& mesh);
/// Writes the file at `path` (created or truncated); the same text as the stream overload.
void write_vtk(const std::filesystem::path& path, const TetMesh& mesh);

/// VTK XML UnstructuredGrid (.vtu), ASCII, one frame of a simulation.
///   x    #V positions
///   tets #T vertex indices into x
///   v    empty, or #V velocities written as the point data vector "velocity"
void write_vtu(std::ostream& out, std::span<const Vec3d> x,
               std::span<const std::array<Index, 4>> tets, std::span<const Vec3d> v = {});
/// Writes the file at `path` (created or truncated); the same text as the stream overload.
void write_vtu(const std::filesystem::path& path, std::span<const Vec3d> x,
               std::span<const std::array<Index, 4>> tets, std::span<const Vec3d> v = {});
/// The rest mesh (mesh.X, mesh.tets) as one frame, without velocities.
inline void write_vtu(const std::filesystem::path& path, const TetMesh& mesh) {
  write_vtu(path, mesh.X, mesh.tets);
}

/// A ParaView collection (.pvd) listing frames written with write_vtu, so that a simulation
/// opens as one time series. Each entry's `file` is written as given (relative to the .pvd is usual).
struct PvdEntry {
  double time = 0.0;           ///< the frame's simulation time, s
  std::filesystem::path file;  ///< the frame's .vtu file, written with '/' separators
};
/// Writes the collection of `frames`, in the given order, to `path` (created or truncated).
void write_pvd(const std::filesystem::path& path, std::span<const PvdEntry> frames);

}  // namespace vbd
