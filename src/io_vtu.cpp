// Mixed-cell VTK XML UnstructuredGrid frames (see include/vbd/io/vtu.hpp).
#include "vbd/io/vtu.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>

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

}  // namespace vbd::io
