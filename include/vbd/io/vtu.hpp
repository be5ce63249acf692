/// \file
/// VTK XML UnstructuredGrid (.vtu) frames with mixed cells: tetrahedra, triangles and line
/// segments in one file (a tet body, a cloth sheet and springs of one scene), with per-vertex
/// velocity and the frame time. ASCII; every double in its shortest form that reads back exactly.
/// (tet_io.hpp's write_vtu writes tet-only frames; this one also carries surfaces and lines.)
///
/// File layout (VTK file formats, "XML File Formats", UnstructuredGrid):
///   FieldData   "TimeValue" (1 tuple)                    when time is finite; ParaView reads it
///   PointData   "velocity"  (3 components)               when velocities are given
///   CellData    "cell_kind" (Int32: 3 tet, 2 triangle, 1 line)
///   Points, Cells (connectivity, offsets, types: VTK_TETRA 10, VTK_TRIANGLE 5, VTK_LINE 3),
/// cells in the order: all tets, then all triangles, then all lines.
#pragma once

#include <array>
#include <filesystem>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "vbd/core/types.hpp"

namespace vbd::io {

/// One frame to write: non-owning views, which must stay valid during the call. Any of the
/// three cell lists may be empty.
struct VtuCells {
  std::span<const Vec3d> x;                          ///< #V positions
  std::span<const std::array<Index, 4>> tets;        ///< into x
  std::span<const std::array<Index, 3>> triangles;   ///< into x
  std::span<const std::array<Index, 2>> lines;       ///< into x
  std::span<const Vec3d> velocity;                   ///< empty, or #V velocities
  double time = std::numeric_limits<double>::quiet_NaN();  ///< written when finite
};

/// The .vtu text. InvalidInput when an index is out of range, velocity has neither 0 nor #V
/// entries, or a position or velocity is not finite (naming the element or vertex; `name`
/// starts the message).
std::string vtu_cells_text(const VtuCells& frame, const std::string& name = "vtu");

/// Writes vtu_cells_text(frame, path) to path; InvalidInput naming the path when the file
/// cannot be written.
void write_vtu_cells(const std::string& path, const VtuCells& frame);

/// A frame read back from a .vtu file: what vtu_cells_text (or tet_io.hpp's write_vtu) wrote,
/// cells in file order by kind.
struct VtuFrame {
  std::vector<Vec3d> x;                          ///< #V positions
  std::vector<std::array<Index, 4>> tets;        ///< VTK_TETRA cells
  std::vector<std::array<Index, 3>> triangles;   ///< VTK_TRIANGLE cells
  std::vector<std::array<Index, 2>> lines;       ///< VTK_LINE cells
  std::vector<Vec3d> velocity;                   ///< the "velocity" point data, or empty
  double time = std::numeric_limits<double>::quiet_NaN();  ///< "TimeValue", NaN when absent
};

/// Reads an ASCII VTK XML UnstructuredGrid of one Piece: the Points array, the Cells arrays
/// (connectivity, offsets, types; only VTK_TETRA 10, VTK_TRIANGLE 5 and VTK_LINE 3 cells),
/// and, when present, the "velocity" point data and the "TimeValue" field; other arrays are
/// skipped. InvalidInput "<name>:<line>: <what was expected>" for anything else (binary or
/// appended data, a count that does not match, an index out of range, a non-finite value).
VtuFrame parse_vtu_cells(std::string_view text, std::string_view name = "vtu");

/// Reads the file (regular files up to max_mesh_file_bytes, vbd/io/input_file.hpp) and
/// parses it as parse_vtu_cells does, naming the path in errors.
VtuFrame read_vtu_cells(const std::filesystem::path& path);

}  // namespace vbd::io
