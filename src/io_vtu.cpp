// Mixed-cell VTK XML UnstructuredGrid frames (see include/vbd/io/vtu.hpp).
#include "vbd/io/vtu.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <optional>

#include "io_text.hpp"
#include "vbd/core/error.hpp"

namespace vbd::io {
namespace {

void append_double(std::string& s, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  s.append(buf, r.ptr);
}

void append_int(std::string& s, std::int64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, r.ptr);
}

void append_points(std::string& s, std::span<const Vec3d> p) {
  for (const Vec3d& q : p) {
    s += "          ";
    for (int k = 0; k < 3; ++k) {
      if (k) s += ' ';
      append_double(s, q[k]);
    }
    s += '\n';
  }
}

template <std::size_t N>
void check_cells(const std::string& name, const char* kind,
                 std::span<const std::array<Index, N>> cells, std::size_t vertices) {
  for (std::size_t c = 0; c < cells.size(); ++c)
    for (const Index v : cells[c])
      if (v < 0 || std::size_t(v) >= vertices)
        throw InvalidInput(name + ": " + kind + " " + std::to_string(c) + ": vertex index " +
                           std::to_string(v) + " out of range [0, " + std::to_string(vertices) +
                           ")");
}

void check_finite(const std::string& name, const char* what, std::span<const Vec3d> p) {
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(p[i][k]))
        throw InvalidInput(name + ": vertex " + std::to_string(i) + ": non-finite " + what);
}

template <std::size_t N>
void append_connectivity(std::string& s, std::span<const std::array<Index, N>> cells) {
  for (const auto& c : cells) {
    s += "          ";
    for (std::size_t k = 0; k < N; ++k) {
      if (k) s += ' ';
      append_int(s, c[k]);
    }
    s += '\n';
  }
}

}  // namespace

std::string vtu_cells_text(const VtuCells& f, const std::string& name) {
  const std::size_t nv = f.x.size();
  if (!f.velocity.empty() && f.velocity.size() != nv)
    throw InvalidInput(name + ": " + std::to_string(f.velocity.size()) + " velocities for " +
                       std::to_string(nv) + " vertices");
  check_finite(name, "position", f.x);
  check_finite(name, "velocity", f.velocity);
  check_cells(name, "tet", f.tets, nv);
  check_cells(name, "triangle", f.triangles, nv);
  check_cells(name, "line", f.lines, nv);
  const std::size_t nc = f.tets.size() + f.triangles.size() + f.lines.size();

  std::string s;
  s.reserve(1024 + nv * (f.velocity.empty() ? 70 : 140) + nc * 50);
  s += "<?xml version=\"1.0\"?>\n"
       "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
       "header_type=\"UInt64\">\n"
       "  <UnstructuredGrid>\n";
  if (std::isfinite(f.time)) {
    s += "    <FieldData>\n"
         "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
         "format=\"ascii\">";
    append_double(s, f.time);
    s += "</DataArray>\n    </FieldData>\n";
  }
  s += "    <Piece NumberOfPoints=\"";
  append_int(s, std::int64_t(nv));
  s += "\" NumberOfCells=\"";
  append_int(s, std::int64_t(nc));
  s += "\">\n";
  if (!f.velocity.empty()) {
    s += "      <PointData Vectors=\"velocity\">\n"
         "        <DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" "
         "format=\"ascii\">\n";
    append_points(s, f.velocity);
    s += "        </DataArray>\n      </PointData>\n";
  }
  s += "      <CellData Scalars=\"cell_kind\">\n"
       "        <DataArray type=\"Int32\" Name=\"cell_kind\" format=\"ascii\">\n";
  auto repeat = [&](std::size_t n, const char* value) {
    for (std::size_t i = 0; i < n; ++i) {
      s += value;
      s += (i + 1) % 20 == 0 || i + 1 == n ? '\n' : ' ';
    }
  };
  repeat(f.tets.size(), "3");
  repeat(f.triangles.size(), "2");
  repeat(f.lines.size(), "1");
  s += "        </DataArray>\n      </CellData>\n"
       "      <Points>\n"
       "        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" "
       "format=\"ascii\">\n";
  append_points(s, f.x);
  s += "        </DataArray>\n      </Points>\n"
       "      <Cells>\n"
       "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  append_connectivity(s, f.tets);
  append_connectivity(s, f.triangles);
  append_connectivity(s, f.lines);
  s += "        </DataArray>\n"
       "        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  std::int64_t offset = 0;
  std::size_t written = 0;
  auto offsets = [&](std::size_t n, int size) {
    for (std::size_t i = 0; i < n; ++i) {
      offset += size;
      append_int(s, offset);
      ++written;
      s += written % 20 == 0 || written == nc ? '\n' : ' ';
    }
  };
  offsets(f.tets.size(), 4);
  offsets(f.triangles.size(), 3);
  offsets(f.lines.size(), 2);
  s += "        </DataArray>\n"
       "        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  repeat(f.tets.size(), "10");
  repeat(f.triangles.size(), "5");
  repeat(f.lines.size(), "3");
  s += "        </DataArray>\n      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
  return s;
}

void write_vtu_cells(const std::string& path, const VtuCells& frame) {
  const std::string text = vtu_cells_text(frame, path);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InvalidInput(path + ": cannot open for writing");
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) throw InvalidInput(path + ": write failed");
}

// ---- reading ------------------------------------------------------------------------------

namespace {

// The text of a .vtu file with what the reader needs: line numbers of byte offsets, tags and
// attribute values, the tokens of a DataArray.
struct VtuText {
  std::string_view text;
  std::string_view name;

  std::size_t line_of(std::size_t pos) const {
    pos = std::min(pos, text.size());
    return 1 + static_cast<std::size_t>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(pos), '\n'));
  }
  [[noreturn]] void fail(std::size_t pos, const std::string& what) const {
    detail::io::fail_at(name, line_of(pos), what);
  }
};

// The value of attribute `key` in a start tag ("<DataArray type=\"Int64\" ...>"), if any.
std::optional<std::string_view> attribute(std::string_view tag, std::string_view key) {
  std::size_t at = 0;
  while ((at = tag.find(key, at)) != std::string_view::npos) {
    const bool starts = at > 0 && (tag[at - 1] == ' ' || tag[at - 1] == '\t' || tag[at - 1] == '\n' ||
                                   tag[at - 1] == '\r');
    std::size_t k = at + key.size();
    if (starts && k + 1 < tag.size() && tag[k] == '=' && (tag[k + 1] == '"' || tag[k + 1] == '\'')) {
      const char q = tag[k + 1];
      const std::size_t end = tag.find(q, k + 2);
      if (end == std::string_view::npos) return std::nullopt;
      return tag.substr(k + 2, end - (k + 2));
    }
    at = k;
  }
  return std::nullopt;
}

// One DataArray the reader uses: where its start tag and its content are.
struct Array {
  std::size_t tag = 0;  // offset of '<'
  std::size_t begin = 0, end = 0;  // the content
  bool found = false;
};

// The numbers of a DataArray's content: every token an integer (or a finite double).
template <typename F>
void for_each_token(const VtuText& in, const Array& a, F&& f) {
  std::size_t i = a.begin;
  const std::string_view t = in.text;
  auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; };
  std::size_t k = 0;
  while (i < a.end) {
    while (i < a.end && blank(t[i])) ++i;
    if (i >= a.end) break;
    std::size_t j = i;
    while (j < a.end && !blank(t[j])) ++j;
    f(t.substr(i, j - i), i, k++);
    i = j;
  }
}

std::vector<std::int64_t> integers(const VtuText& in, const Array& a, const char* what) {
  std::vector<std::int64_t> out;
  for_each_token(in, a, [&](std::string_view tok, std::size_t pos, std::size_t) {
    std::int64_t v = 0;
    if (!detail::io::parse_int(tok, v))
      in.fail(pos, std::string(what) + " value " + detail::io::quote(tok) + " is not an integer");
    out.push_back(v);
  });
  return out;
}

std::vector<Vec3d> points(const VtuText& in, const Array& a, const char* what) {
  std::vector<Vec3d> out;
  Vec3d x{};
  for_each_token(in, a, [&](std::string_view tok, std::size_t pos, std::size_t k) {
    double v = 0;
    if (!detail::io::parse_double(tok, v)) in.fail(pos, detail::io::bad_number(what, tok));
    if (!std::isfinite(v))
      in.fail(pos, std::string(what) + " " + detail::io::quote(tok) + " is not finite");
    x[int(k % 3)] = v;
    if (k % 3 == 2) out.push_back(x);
  });
  return out;
}

}  // namespace

VtuFrame parse_vtu_cells(std::string_view text, std::string_view name) {
  const VtuText in{text, name};
  Array pts, conn, offs, types, vel, time;
  std::optional<std::size_t> piece;
  std::int64_t n_points = -1, n_cells = -1;
  bool root = false;
  std::vector<std::string_view> open;  // element names from the root down
  std::size_t pos = 0;
  while ((pos = text.find('<', pos)) != std::string_view::npos) {
    if (text.substr(pos, 4) == "<!--") {
      const std::size_t e = text.find("-->", pos);
      if (e == std::string_view::npos) in.fail(pos, "a comment without its end '-->'");
      pos = e + 3;
      continue;
    }
    const std::size_t close = text.find('>', pos);
    if (close == std::string_view::npos) in.fail(pos, "a tag without its closing '>'");
    const std::string_view tag = text.substr(pos, close + 1 - pos);
    if (tag[1] == '?' || tag[1] == '!') {
      pos = close + 1;
      continue;
    }
    if (tag[1] == '/') {
      if (!open.empty()) open.pop_back();
      pos = close + 1;
      continue;
    }
    std::size_t ne = 1;
    while (ne < tag.size() && tag[ne] != ' ' && tag[ne] != '\t' && tag[ne] != '\n' &&
           tag[ne] != '\r' && tag[ne] != '>' && tag[ne] != '/')
      ++ne;
    const std::string_view el = tag.substr(1, ne - 1);
    const bool empty = tag.size() >= 2 && tag[tag.size() - 2] == '/';
    if (!root) {
      if (el != "VTKFile" || attribute(tag, "type") != std::optional<std::string_view>("UnstructuredGrid"))
        in.fail(pos, "not a VTK UnstructuredGrid file (expected <VTKFile type=\"UnstructuredGrid\">)");
      root = true;
    }
    const std::string_view parent = open.empty() ? std::string_view() : open.back();
    if (el == "AppendedData") in.fail(pos, "appended data is not read (expected format=\"ascii\" arrays)");
    if (el == "Piece") {
      if (piece) in.fail(pos, "a second <Piece> (one Piece per frame is read)");
      piece = pos;
      auto count = [&](const char* key) {
        const auto v = attribute(tag, key);
        std::int64_t n = -1;
        if (!v || !detail::io::parse_int(*v, n) || n < 0)
          in.fail(pos, std::string("<Piece> needs ") + key + "=\"<count >= 0>\"");
        return n;
      };
      n_points = count("NumberOfPoints");
      n_cells = count("NumberOfCells");
    }
    if (el == "DataArray" && !empty) {
      const std::size_t end = text.find("</DataArray>", close);
      if (end == std::string_view::npos) in.fail(pos, "a <DataArray> without its </DataArray>");
      const auto dname = attribute(tag, "Name").value_or("");
      Array* use = nullptr;
      if (parent == "Points") use = &pts;
      else if (parent == "Cells" && dname == "connectivity") use = &conn;
      else if (parent == "Cells" && dname == "offsets") use = &offs;
      else if (parent == "Cells" && dname == "types") use = &types;
      else if (parent == "PointData" && dname == "velocity") use = &vel;
      else if (parent == "FieldData" && dname == "TimeValue") use = &time;
      if (use) {
        const auto format = attribute(tag, "format");
        if (format != std::optional<std::string_view>("ascii"))
          in.fail(pos, "DataArray " + detail::io::quote(dname.empty() ? parent : dname) + ": format " +
                           detail::io::quote(format.value_or("")) + ", expected \"ascii\"");
        if (use->found)
          in.fail(pos, "a second DataArray " + detail::io::quote(dname.empty() ? parent : dname));
        if ((use == &pts || use == &vel) && attribute(tag, "NumberOfComponents") != std::optional<std::string_view>("3"))
          in.fail(pos, "DataArray " + detail::io::quote(dname.empty() ? parent : dname) +
                           ": expected NumberOfComponents=\"3\"");
        *use = {pos, close + 1, end, true};
      }
      pos = end + 12;
      continue;
    }
    if (!empty) open.push_back(el);
    pos = close + 1;
  }
  if (!root) in.fail(0, "not a VTK UnstructuredGrid file (no <VTKFile> element)");
  const std::size_t eof = text.size();
  if (!piece) in.fail(eof, "no <Piece> element");
  for (const auto& [a, what] : {std::pair<const Array*, const char*>{&pts, "<Points> DataArray"},
                               {&conn, "<Cells> DataArray \"connectivity\""},
                               {&offs, "<Cells> DataArray \"offsets\""},
                               {&types, "<Cells> DataArray \"types\""}})
    if (!a->found) in.fail(eof, std::string("no ") + what);

  VtuFrame f;
  f.x = points(in, pts, "coordinate");
  if (static_cast<std::int64_t>(f.x.size()) != n_points ||
      [&] { std::size_t n = 0; for_each_token(in, pts, [&](auto, auto, auto) { ++n; }); return n; }() != 3 * f.x.size())
    in.fail(pts.tag, "<Points>: expected " + std::to_string(n_points) + " points (3 values each) for NumberOfPoints");
  if (vel.found) {
    f.velocity = points(in, vel, "velocity");
    if (f.velocity.size() != f.x.size())
      in.fail(vel.tag, "velocity: " + std::to_string(f.velocity.size()) + " vectors for " +
                           std::to_string(f.x.size()) + " points");
  }
  if (time.found) {
    std::vector<double> t;
    for_each_token(in, time, [&](std::string_view tok, std::size_t p, std::size_t) {
      double v = 0;
      if (!detail::io::parse_double(tok, v) || !std::isfinite(v)) in.fail(p, detail::io::bad_number("TimeValue", tok));
      t.push_back(v);
    });
    if (t.size() != 1) in.fail(time.tag, "TimeValue: " + std::to_string(t.size()) + " values, expected 1");
    f.time = t[0];
  }
  const std::vector<std::int64_t> c = integers(in, conn, "connectivity");
  const std::vector<std::int64_t> o = integers(in, offs, "offsets");
  const std::vector<std::int64_t> ty = integers(in, types, "types");
  if (static_cast<std::int64_t>(o.size()) != n_cells || static_cast<std::int64_t>(ty.size()) != n_cells)
    in.fail(static_cast<std::int64_t>(o.size()) != n_cells ? offs.tag : types.tag,
            "offsets and types: " + std::to_string(o.size()) + " and " + std::to_string(ty.size()) +
                " values, expected NumberOfCells = " + std::to_string(n_cells));
  std::int64_t start = 0;
  for (std::size_t k = 0; k < o.size(); ++k) {
    const int size = ty[k] == 10 ? 4 : ty[k] == 5 ? 3 : ty[k] == 3 ? 2 : 0;
    if (size == 0)
      in.fail(types.tag, "cell " + std::to_string(k) + ": VTK cell type " + std::to_string(ty[k]) +
                             " is not read (expected 10 tetra, 5 triangle or 3 line)");
    if (o[k] != start + size || o[k] > static_cast<std::int64_t>(c.size()))
      in.fail(offs.tag, "cell " + std::to_string(k) + ": offset " + std::to_string(o[k]) + ", expected " +
                            std::to_string(start + size) + " (type " + std::to_string(ty[k]) + ", " +
                            std::to_string(c.size()) + " connectivity values)");
    std::array<Index, 4> v{};
    for (int j = 0; j < size; ++j) {
      const std::int64_t i = c[static_cast<std::size_t>(start + j)];
      if (i < 0 || i >= n_points)
        in.fail(conn.tag, "cell " + std::to_string(k) + ": vertex index " + std::to_string(i) +
                              " out of range [0, " + std::to_string(n_points) + ")");
      v[static_cast<std::size_t>(j)] = static_cast<Index>(i);
    }
    if (size == 4) f.tets.push_back(v);
    else if (size == 3) f.triangles.push_back({v[0], v[1], v[2]});
    else f.lines.push_back({v[0], v[1]});
    start = o[k];
  }
  if (start != static_cast<std::int64_t>(c.size()))
    in.fail(conn.tag, "connectivity: " + std::to_string(c.size()) + " values, the cells use " +
                          std::to_string(start));
  return f;
}

VtuFrame read_vtu_cells(const std::filesystem::path& path) {
  const std::string content = detail::io::read_file(path);
  return parse_vtu_cells(content, path.string());
}

}  // namespace vbd::io
