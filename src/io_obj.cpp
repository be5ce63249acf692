// Built-in Wavefront OBJ reader (geometry only), so that OBJ works without assimp; the one OBJ
// parser of the library, behind both the surface reader (TriMesh) and the as-written reader
// (FrameMesh, which frames of a simulation are read with).
//
//   v x y z [w | r g b [a]]    a vertex (values after z are checked to be numbers, ignored)
//   f i j k ...                a face; items "i", "i/t", "i//n", "i/t/n"; 1-based, or negative
//                              (relative to the vertices defined so far); fan-triangulated
//   l i j ...                  a polyline: its segments (ObjReadOptions::lines), else counted
//                              as a skipped primitive
//   p ...                      points: counted as skipped primitives
//   anything else              (vt, vn, o, g, s, usemtl, mtllib, curves, ...) ignored
// '#' starts a comment. A positive index may refer to a vertex defined later in the file; it
// is checked at the end.
#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "io_text.hpp"
#include "vbd/core/error.hpp"
#include "vbd/io/surface_io.hpp"

namespace vbd {

namespace {

using namespace detail::io;

// The vertex part of a face or line item "i", "i/t", "i//n" or "i/t/n"; `what` ("face",
// "line") starts the messages.
std::int64_t item_index(const TokenLines& in, std::string_view item, const std::string& what) {
  std::size_t parts = 1;
  for (const char c : item) parts += c == '/';
  if (parts > 3)
    in.fail(what + " item " + quote(item) + " is not 'v', 'v/vt', 'v//vn' or 'v/vt/vn'");
  const std::size_t slash = item.find('/');
  const std::string_view v = item.substr(0, slash);
  std::int64_t idx = 0;
  if (!parse_int(v, idx)) in.fail(what + " vertex index " + quote(v) + " is not an integer");
  if (slash != std::string_view::npos) {
    // Texture / normal indices: empty or integers.
    std::string_view rest = item.substr(slash + 1);
    while (true) {
      const std::size_t s = rest.find('/');
      const std::string_view part = rest.substr(0, s);
      std::int64_t unused = 0;
      if (!part.empty() && !parse_int(part, unused))
        in.fail(what + " item " + quote(item) + ": " + quote(part) + " is not an integer");
      if (s == std::string_view::npos) break;
      rest = rest.substr(s + 1);
    }
  }
  return idx;
}

// What the file holds, in file order. `map`: applied to every position (a mirroring map also
// flips the winding); nullptr keeps the coordinates as written. `lines`: read `l` statements
// into segments; false counts them as skipped primitives.
struct ObjElements {
  std::vector<Vec3d> X;
  std::vector<std::array<Index, 3>> tris;
  std::vector<std::array<Index, 2>> lines;
  std::size_t end_line = 0;
};

ObjElements parse_elements(std::string_view content, std::string_view name, const Affine* map,
                           bool triangulate, bool lines, SurfaceReadInfo& out) {
  const bool flip = map && map->det() < 0;
  TokenLines in(content, name, '#');
  ObjElements e;
  struct Forward {
    std::size_t line;
    std::int64_t index;  // 0-based
    const char* what;
  };
  std::vector<Forward> forward;  // positive indices past the vertices defined so far
  std::vector<Index> poly;
  constexpr auto MAX_VERTICES = static_cast<std::int64_t>(std::numeric_limits<Index>::max());
  while (in.next()) {
    const auto& tok = in.tokens();
    const std::string_view kw = tok[0];
    if (kw == "v") {
      if (tok.size() < 4)
        in.fail("expected 'v x y z', got " + std::to_string(tok.size() - 1) + " coordinates");
      if (tok.size() > 8)
        in.fail("expected 'v x y z [w]' or 'v x y z r g b [a]', got " +
                std::to_string(tok.size() - 1) + " values");
      Vec3d x;
      for (int k = 0; k < 3; ++k) x[k] = in.real(static_cast<std::size_t>(1 + k), "coordinate");
      for (std::size_t k = 4; k < tok.size(); ++k) in.real(k, "vertex value");
      if (static_cast<std::int64_t>(e.X.size()) >= MAX_VERTICES)
        in.fail("more vertices than an Index can address");
      e.X.push_back(map ? map->apply(x) : x);
    } else if (kw == "f" || (kw == "l" && lines)) {
      const bool face = kw == "f";
      const std::string what = face ? "face" : "line";
      if (tok.size() < (face ? 4U : 3U))
        in.fail(what + " has " + std::to_string(tok.size() - 1) + " vertices, expected at least " +
                (face ? "3" : "2"));
      if (face && tok.size() > 4 && !triangulate)
        in.fail("face has " + std::to_string(tok.size() - 1) + " vertices and triangulate is off");
      const auto defined = static_cast<std::int64_t>(e.X.size());
      poly.clear();
      for (std::size_t k = 1; k < tok.size(); ++k) {
        const std::int64_t idx = item_index(in, tok[k], what);
        std::int64_t v = 0;
        if (idx > 0) {
          v = idx - 1;
          if (v >= MAX_VERTICES)
            in.fail(what + " vertex index " + std::to_string(idx) + " out of range");
          if (v >= defined) forward.push_back({in.line_number(), v, face ? "face" : "line"});
        } else if (idx < 0) {
          v = defined + idx;
          if (v < 0)
            in.fail("relative " + what + " vertex index " + std::to_string(idx) +
                    " refers before the first vertex (" + std::to_string(defined) +
                    " defined so far)");
        } else {
          in.fail(what + " vertex index 0 (OBJ indices start at 1)");
        }
        poly.push_back(static_cast<Index>(v));
      }
      if (face) {
        for (std::size_t k = 1; k + 1 < poly.size(); ++k) {
          std::array<Index, 3> t = {poly[0], poly[k], poly[k + 1]};
          if (flip) std::swap(t[1], t[2]);
          e.tris.push_back(t);
        }
      } else {
        for (std::size_t k = 0; k + 1 < poly.size(); ++k) e.lines.push_back({poly[k], poly[k + 1]});
      }
    } else if (kw == "l" || kw == "p") {
      ++out.skipped_primitives;
    }
  }
  const auto count = static_cast<std::int64_t>(e.X.size());
  for (const Forward& f : forward)
    if (f.index >= count)
      fail_at(name, f.line,
              std::string(f.what) + " vertex index " + std::to_string(f.index + 1) +
                  " out of range (" + std::to_string(count) + " vertices in the file)");
  e.end_line = std::max<std::size_t>(in.line_number(), 1);
  return e;
}

}  // namespace

TriMesh parse_obj(std::string_view content, std::string_view name,
                  const SurfaceReadOptions& options, SurfaceReadInfo* info) {
  SurfaceReadInfo local;
  SurfaceReadInfo& out = info ? *info : local;
  out = {};
  const Affine map = options_affine(options, name);
  ObjElements e = parse_elements(content, name, &map, options.triangulate, false, out);
  out.meshes = 1;
  return finish_surface(std::move(e.X), std::move(e.tris), options, out, name, e.end_line);
}

FrameMesh parse_obj(std::string_view content, std::string_view name,
                    const ObjReadOptions& options) {
  SurfaceReadInfo unused;
  ObjElements e = parse_elements(content, name, nullptr, options.triangulate, options.lines, unused);
  FrameMesh m;
  m.X = std::move(e.X);
  m.tris = std::move(e.tris);
  m.lines = std::move(e.lines);
  return m;
}

TriMesh read_obj(const std::filesystem::path& path, const SurfaceReadOptions& options,
                 SurfaceReadInfo* info) {
  const std::string content = read_file(path);
  return parse_obj(content, path.string(), options, info);
}

FrameMesh read_obj(const std::filesystem::path& path, const ObjReadOptions& options) {
  const std::string content = read_file(path);
  return parse_obj(content, path.string(), options);
}

}  // namespace vbd
