// libFuzzer target: the readers read_frame_mesh uses for OBJ and ASCII PLY frames (parse_obj
// with ObjReadOptions, parse_ply) on the same input; fuzz_vtu covers .vtu frames. Every index
// read is in range and every coordinate finite; a frame's triangles written with write_obj read
// back bit for bit (write_ply likewise through parse_ply).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>

#include "fuzz_common.hpp"
#include "vbd/core/error.hpp"
#include "vbd/io/surface_io.hpp"

namespace {

void check_frame(const vbd::FrameMesh& m) {
  for (const auto& p : m.X)
    for (int k = 0; k < 3; ++k) vbd::fuzz::check(std::isfinite(p[k]), "non-finite coordinate");
  for (const auto& t : m.tris)
    for (const vbd::Index i : t)
      vbd::fuzz::check(i >= 0 && static_cast<std::size_t>(i) < m.X.size(), "triangle index out of range");
  for (const auto& l : m.lines)
    for (const vbd::Index i : l)
      vbd::fuzz::check(i >= 0 && static_cast<std::size_t>(i) < m.X.size(), "line index out of range");
}

void round_trip(const vbd::FrameMesh& m) {
  vbd::TriMesh t;
  t.X = m.X;
  t.tris = m.tris;
  std::ostringstream obj, ply;
  vbd::write_obj(obj, t);
  const vbd::FrameMesh a = vbd::parse_obj(obj.str(), "roundtrip.obj", vbd::ObjReadOptions{});
  vbd::fuzz::check(vbd::fuzz::same(m, a, &vbd::FrameMesh::tris), "write_obj -> parse_obj");
  vbd::write_ply(ply, t);
  const vbd::FrameMesh b = vbd::parse_ply(ply.str(), "roundtrip.ply");
  vbd::fuzz::check(vbd::fuzz::same(m, b, &vbd::FrameMesh::tris), "write_ply -> parse_ply");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace vbd;
  const std::string_view text = fuzz::as_text(data, size);
  for (const bool ply : {false, true}) {
    FrameMesh m;
    try {
      m = ply ? parse_ply(text, "fuzz.ply") : parse_obj(text, "fuzz.obj", ObjReadOptions{});
    } catch (const InvalidInput&) {
      continue;
    }
    check_frame(m);
    round_trip(m);
  }
  return 0;
}
