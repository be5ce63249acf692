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
#include <limits>
#include <span>
#include <string>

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

}  // namespace vbd::io
