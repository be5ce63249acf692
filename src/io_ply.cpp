// The library's PLY reader (parse_ply / read_ply, vbd/io/surface_io.hpp): the ASCII PLY that
// write_ply writes and that `vbd run` writes for its frames: a `vertex` element with x, y, z
// (other vertex properties such as normals skipped), a `face` element with a `vertex_indices`
// (or `vertex_index`) list and an `edge` element with vertex1, vertex2 (springs). Read as
// written: nothing is welded, transformed or removed, so vertex i of the file is vertex i of
// the FrameMesh. Other elements and properties are checked to be numbers and skipped. Errors
// name the file, the line and what was expected.
#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "io_text.hpp"
#include "vbd/core/error.hpp"
#include "vbd/io/surface_io.hpp"

namespace vbd {

namespace {

using namespace detail::io;

constexpr auto MAX_INDEX = static_cast<std::int64_t>(std::numeric_limits<Index>::max());

// Every index below the vertex count; `what` names the element that holds it, `lines` the
// line of each item (empty: no line in the message).
template <std::size_t N>
void check_range(std::string_view name, const std::vector<std::array<Index, N>>& items,
                 std::size_t vertices, const std::vector<std::size_t>& lines, const char* what) {
  for (std::size_t k = 0; k < items.size(); ++k)
    for (const Index v : items[k])
      if (static_cast<std::size_t>(v) >= vertices)
        fail_at(name, lines.empty() ? 0 : lines[k],
                std::string(what) + " " + std::to_string(k) + ": vertex index " +
                    std::to_string(v) + " out of range [0, " + std::to_string(vertices) +
                    ") (0-based)");
}

bool is_ply_scalar(std::string_view t) {
  for (const char* s : {"char", "uchar", "short", "ushort", "int", "uint", "float", "double", "int8",
                        "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"})
    if (t == s) return true;
  return false;
}

bool is_ply_integer(std::string_view t) { return t != "float" && t != "double" && t != "float32" && t != "float64"; }

}  // namespace

FrameMesh parse_ply(std::string_view content, std::string_view name) {
  // The magic is the whole first line.
  const std::string_view first = content.substr(0, content.find('\n'));
  if (first != "ply" && first != "ply\r")
    fail_at(name, 1, "not a PLY file (expected 'ply' on the first line)");
  TokenLines in(content, name);
  in.next();
  struct Property {
    std::string name;
    bool list = false, integer = false;
  };
  struct Element {
    std::string name;
    std::size_t count = 0;
    std::size_t line = 0;
    std::vector<Property> props;
  };
  std::vector<Element> elements;
  bool header_done = false, format_seen = false;
  while (in.next()) {
    const auto& tok = in.tokens();
    if (tok[0] == "comment" || tok[0] == "obj_info") continue;
    if (tok[0] == "format") {
      if (tok.size() != 3) in.fail("expected 'format ascii 1.0'");
      if (tok[1] == "binary_little_endian" || tok[1] == "binary_big_endian")
        in.fail("binary PLY: parse_ply reads ASCII PLY only (load_surface_mesh reads binary PLY "
                "through assimp, triangles only)");
      if (tok[1] != "ascii" || tok[2] != "1.0")
        in.fail("format " + quote(tok[1]) + " " + quote(tok[2]) + ", expected 'ascii 1.0'");
      format_seen = true;
    } else if (tok[0] == "element") {
      if (tok.size() != 3) in.fail("expected 'element <name> <count>'");
      elements.push_back({std::string(tok[1]), in.count(2, "element count"), in.line_number(), {}});
    } else if (tok[0] == "property") {
      if (elements.empty()) in.fail("property before any element");
      Property p;
      p.list = tok.size() >= 2 && tok[1] == "list";
      if (tok.size() != (p.list ? 5U : 3U))
        in.fail(p.list ? "expected 'property list <count type> <index type> <name>'"
                       : "expected 'property <type> <name>'");
      for (std::size_t k = 1 + (p.list ? 1 : 0); k + 1 < tok.size(); ++k)
        if (!is_ply_scalar(tok[k])) in.fail("unknown PLY type " + quote(tok[k]));
      if (p.list && (!is_ply_integer(tok[2]) || !is_ply_integer(tok[3])))
        in.fail("a list's count and index types must be integers");
      p.integer = is_ply_integer(tok[tok.size() - 2]);
      p.name = std::string(tok.back());
      const bool scalar_role = p.name == "x" || p.name == "y" || p.name == "z" ||
                               p.name == "vertex1" || p.name == "vertex2";
      if (p.list && scalar_role) in.fail("property '" + p.name + "' must be a scalar, not a list");
      elements.back().props.push_back(p);
    } else if (tok[0] == "end_header") {
      header_done = true;
      break;
    } else {
      in.fail("unknown header line " + quote(tok[0]));
    }
  }
  if (!format_seen) fail_at(name, in.line_number(), "no 'format' line in the header");
  if (!header_done) fail_at(name, in.line_number(), "the header has no 'end_header'");

  FrameMesh m;
  std::vector<std::size_t> tri_lines, seg_lines;
  bool vertices_seen = false;
  for (const Element& e : elements) {
    auto find = [&](const char* n) {
      for (std::size_t k = 0; k < e.props.size(); ++k)
        if (e.props[k].name == n) return static_cast<int>(k);
      return -1;
    };
    const bool is_vertex = e.name == "vertex", is_face = e.name == "face", is_edge = e.name == "edge";
    const int px = find("x"), py = find("y"), pz = find("z");
    const int pf = find("vertex_indices") >= 0 ? find("vertex_indices") : find("vertex_index");
    const int p1 = find("vertex1"), p2 = find("vertex2");
    if (is_vertex) {
      if (px < 0 || py < 0 || pz < 0)
        fail_at(name, e.line, "element 'vertex' has no x, y and z properties");
      if (vertices_seen) fail_at(name, e.line, "a second 'vertex' element");
      vertices_seen = true;
      m.X.reserve(reserve_bound(e.count, in.remaining_bytes(), 6));
    }
    if (is_face && (pf < 0 || !e.props[static_cast<std::size_t>(pf)].list))
      fail_at(name, e.line, "element 'face' has no 'vertex_indices' list");
    if (is_edge && (p1 < 0 || p2 < 0))
      fail_at(name, e.line, "element 'edge' has no 'vertex1' and 'vertex2' properties");
    std::vector<Index> list;
    for (std::size_t r = 0; r < e.count; ++r) {
      in.expect_next(e.name + " " + std::to_string(r) + " of " + std::to_string(e.count));
      const auto& tok = in.tokens();
      std::size_t t = 0;
      Vec3d x{};
      std::int64_t ends[2] = {-1, -1};
      list.clear();
      auto index = [&](std::size_t at, const char* what) {
        const std::int64_t i = in.integer(at, what);
        if (i < 0 || i >= MAX_INDEX)
          in.fail(std::string(what) + " " + std::to_string(i) + " out of range");
        return i;
      };
      for (std::size_t k = 0; k < e.props.size(); ++k) {
        const Property& p = e.props[k];
        if (t >= tok.size())
          in.fail(e.name + " " + std::to_string(r) + ": " + std::to_string(tok.size()) +
                  " values, expected more (property '" + p.name + "')");
        if (p.list) {
          const std::int64_t n = in.integer(t++, "list count");
          if (n < 0 || static_cast<std::uint64_t>(n) > tok.size() - t)
            in.fail("list count " + std::to_string(n) + " for property '" + p.name + "', but " +
                    std::to_string(tok.size() - t) + " values follow");
          for (std::int64_t j = 0; j < n; ++j) {
            if (static_cast<int>(k) == pf && is_face) {
              list.push_back(static_cast<Index>(index(t++, "face vertex index")));
            } else {
              in.real(t++, "list value");
            }
          }
          continue;
        }
        const int kk = static_cast<int>(k);
        if (is_vertex && (kk == px || kk == py || kk == pz)) {
          x[kk == px ? 0 : kk == py ? 1 : 2] = in.real(t++, "coordinate");
        } else if (is_edge && (kk == p1 || kk == p2)) {
          ends[kk == p1 ? 0 : 1] = index(t++, "edge vertex index");
        } else if (p.integer) {
          in.integer(t++, "integer value");
        } else {
          in.real(t++, "value");
        }
      }
      if (t != tok.size())
        in.fail(e.name + " " + std::to_string(r) + ": " + std::to_string(tok.size()) +
                " values, expected " + std::to_string(t));
      if (is_vertex) {
        m.X.push_back(x);
      } else if (is_face) {
        if (list.size() < 3)
          in.fail("face " + std::to_string(r) + " has " + std::to_string(list.size()) +
                  " vertices, expected at least 3");
        for (std::size_t k = 1; k + 1 < list.size(); ++k) {
          m.tris.push_back({list[0], list[k], list[k + 1]});
          tri_lines.push_back(in.line_number());
        }
      } else if (is_edge) {
        m.lines.push_back({static_cast<Index>(ends[0]), static_cast<Index>(ends[1])});
        seg_lines.push_back(in.line_number());
      }
    }
  }
  check_range(name, m.tris, m.X.size(), tri_lines, "face triangle");
  check_range(name, m.lines, m.X.size(), seg_lines, "edge");
  return m;
}

FrameMesh read_ply(const std::filesystem::path& path) {
  const std::string content = read_file(path);
  return parse_ply(content, path.string());
}

}  // namespace vbd
