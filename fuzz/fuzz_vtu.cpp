// libFuzzer target: the VTU reader (io::parse_vtu_cells) that read_frame_mesh and `vbd render`
// use for .vtu frames. Every index read is in range, every value finite, the velocity has 0 or
// #V entries; the tets' boundary (what read_frame_mesh draws) indexes the points; and
// vtu_cells_text → parse_vtu_cells reads the frame back bit for bit.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fuzz_common.hpp"
#include "vbd/core/error.hpp"
#include "vbd/io/vtu.hpp"
#include "vbd/mesh/mesh.hpp"

namespace {

template <typename Cells>
void check_cells(const Cells& cells, std::size_t n, const char* what) {
  for (const auto& c : cells)
    for (const vbd::Index i : c)
      vbd::fuzz::check(i >= 0 && static_cast<std::size_t>(i) < n, what);
}

bool same_points(const std::vector<vbd::Vec3d>& a, const std::vector<vbd::Vec3d>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int d = 0; d < 3; ++d)
      if (!(a[i][d] == b[i][d])) return false;
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace vbd;
  io::VtuFrame f;
  try {
    f = io::parse_vtu_cells(fuzz::as_text(data, size), "fuzz.vtu");
  } catch (const InvalidInput&) {
    return 0;
  }
  const std::size_t n = f.x.size();
  for (const auto* points : {&f.x, &f.velocity})
    for (const Vec3d& p : *points)
      for (int d = 0; d < 3; ++d) fuzz::check(std::isfinite(p[d]), "non-finite value");
  fuzz::check(f.velocity.empty() || f.velocity.size() == n, "velocity count");
  fuzz::check(std::isnan(f.time) || std::isfinite(f.time), "time");
  check_cells(f.tets, n, "tet index out of range");
  check_cells(f.triangles, n, "triangle index out of range");
  check_cells(f.lines, n, "line index out of range");
  TetMesh t;
  t.X = f.x;
  t.tets = f.tets;
  check_cells(boundary_triangles(t), n, "boundary triangle index out of range");

  io::VtuCells cells;
  cells.x = f.x;
  cells.tets = f.tets;
  cells.triangles = f.triangles;
  cells.lines = f.lines;
  cells.velocity = f.velocity;
  cells.time = f.time;
  const io::VtuFrame r = io::parse_vtu_cells(io::vtu_cells_text(cells, "roundtrip.vtu"), "roundtrip.vtu");
  fuzz::check(same_points(f.x, r.x) && same_points(f.velocity, r.velocity), "points round trip");
  fuzz::check(f.tets == r.tets && f.triangles == r.triangles && f.lines == r.lines,
              "cells round trip");
  fuzz::check(std::isnan(f.time) ? std::isnan(r.time) : f.time == r.time, "time round trip");
  return 0;
}
