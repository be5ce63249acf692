// Per-frame mesh files for the `vbd` app: OBJ, ASCII PLY or VTK XML .vtu, one file per frame.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "vbd/core/types.hpp"
#include "vbd/mesh/mesh.hpp"

namespace vbd::app {

// A file or directory could not be created or written; the message names the path.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Writes `path` without ever leaving a partial file there: `write` writes a temporary file
// in the same folder (".NAME.PID.tmp", the name it is given), which is then renamed over
// `path`. On any failure the temporary file is removed and OutputError names `path`.
void write_atomically(const std::filesystem::path& path,
                      const std::function<void(const std::filesystem::path& tmp)>& write);
// The same for text.
void write_text_atomically(const std::filesystem::path& path, std::string_view text);
// Checks now that `path` can be written later (its folder exists and takes a new file; it is
// not a directory): OutputError naming the path otherwise. Leaves no file behind.
void check_writable(const std::filesystem::path& path, const char* what);

// vtu: all cells (tets, triangles, lines) with point data "velocity" (vbd/io/vtu.hpp).
enum class MeshFormat { obj, ply, vtu };

std::string_view extension(MeshFormat f);  // "obj" / "ply" / "vtu"
std::optional<MeshFormat> parse_mesh_format(std::string_view s);

// What of a model goes into a frame file: a subset of its vertices and triangles (the boundary
// of a tet mesh, membranes), line segments (springs) and, for .vtu only, tets, indexing that
// subset. OBJ and PLY files ignore `tets`.
struct OutputTopology {
  std::vector<Index> vertices;                 // model vertex of each output vertex
  std::vector<std::array<Index, 4>> tets;       // into `vertices` (.vtu)
  std::vector<std::array<Index, 3>> triangles;  // into `vertices`, counter-clockwise outside
  std::vector<std::array<Index, 2>> lines;      // into `vertices`
};

// The boundary surface of a tet mesh whose vertex 0 is model vertex `first`; interior vertices
// are left out.
OutputTopology surface_topology(const TetMesh& mesh, Index first);
// All vertices and edges of a spring mesh whose vertex 0 is model vertex `first`.
OutputTopology line_topology(const SpringMesh& mesh, Index first);

// Writes DIR/frame_0000.EXT, DIR/frame_0001.EXT, ... (more digits when `frame_count` needs
// them, so names sort in frame order). Creating the writer creates DIR.
class FrameWriter {
 public:
  // Throws OutputError when DIR cannot be created (or exists and is not a directory), and
  // when DIR holds files of an earlier run (frame_*, collider_*, frames.pvd): unless
  // `overwrite`, which removes them first (only those).
  FrameWriter(std::filesystem::path dir, MeshFormat format, OutputTopology topology,
              int frame_count, bool overwrite = false);

  std::filesystem::path frame_path(int frame) const;
  const std::filesystem::path& directory() const { return m_dir; }
  MeshFormat format() const { return m_format; }
  const OutputTopology& topology() const { return m_topology; }

  // Writes frame `frame` from the model positions `x` (all model vertices); `time` goes into
  // a comment. Throws OutputError when the file cannot be written.
  template <typename Real>
  void write(int frame, std::span<const Vec3T<Real>> x, double time) const {
    write(frame, x, time, m_topology);
  }
  // The same with the topology of this frame (for meshes that change during the run) and,
  // for .vtu, the model velocities `v` (all model vertices, or empty: no velocity field).
  template <typename Real>
  void write(int frame, std::span<const Vec3T<Real>> x, double time,
             const OutputTopology& topology, std::span<const Vec3T<Real>> v = {}) const;

 private:
  std::filesystem::path m_dir;
  MeshFormat m_format;
  OutputTopology m_topology;
  int m_digits;
};

}  // namespace vbd::app
