#include "mesh_output.hpp"

#include "vbd/core/error.hpp"
#include "vbd/io/vtu.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <system_error>
#include <type_traits>
#include <utility>

#if defined(_WIN32)
#include <process.h>
#define getpid _getpid
#else
#include <unistd.h>
#endif

namespace vbd::app {
namespace {

// Appends numbers in their shortest round-trip form (float values as floats).
template <typename T>
void append_number(std::string& s, T v) {
  static_assert(std::is_floating_point_v<T>);
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, r.ptr);
}

std::string format_time(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", t);
  return buf;
}

// Appends " x y z" (or "x y z" without the leading space).
template <typename Real>
void append_vec(std::string& s, const Vec3T<Real>& v, bool leading_space = true) {
  for (int k = 0; k < 3; ++k) {
    if (k > 0 || leading_space) s += ' ';
    append_number(s, v[k]);
  }
}

// Area-weighted vertex normals of the output triangles (unit, zero for isolated vertices).
template <typename Real>
std::vector<Vec3T<Real>> vertex_normals(const OutputTopology& t, std::span<const Vec3T<Real>> x) {
  std::vector<Vec3d> n(t.vertices.size(), Vec3d::zero());
  for (const auto& tri : t.triangles) {
    const Vec3d a = cast<double>(x[t.vertices[tri[0]]]);
    const Vec3d b = cast<double>(x[t.vertices[tri[1]]]);
    const Vec3d c = cast<double>(x[t.vertices[tri[2]]]);
    const Vec3d fn = cross(b - a, c - a);  // |fn| = 2 × area
    for (Index v : tri) n[v] += fn;
  }
  std::vector<Vec3T<Real>> out(n.size());
  for (std::size_t i = 0; i < n.size(); ++i) {
    const double len = norm(n[i]);
    out[i] = cast<Real>(len > 0 ? (1.0 / len) * n[i] : Vec3d::zero());
  }
  return out;
}

template <typename Real>
std::string obj_text(const OutputTopology& t, std::span<const Vec3T<Real>> x, int frame,
                     double time) {
  std::string s = "# vbd frame " + std::to_string(frame) + ", t = " + format_time(time) + " s\n";
  for (Index v : t.vertices) {
    s += 'v';
    append_vec(s, x[v]);
    s += '\n';
  }
  if (!t.triangles.empty()) {
    for (const auto& n : vertex_normals(t, x)) {
      s += "vn";
      append_vec(s, n);
      s += '\n';
    }
    for (const auto& tri : t.triangles) {
      s += 'f';
      for (Index v : tri) {
        const std::string i = std::to_string(v + 1);  // OBJ indices are 1-based
        s += ' ' + i + "//" + i;
      }
      s += '\n';
    }
  }
  for (const auto& l : t.lines)
    s += "l " + std::to_string(l[0] + 1) + ' ' + std::to_string(l[1] + 1) + '\n';
  return s;
}

template <typename Real>
std::string ply_text(const OutputTopology& t, std::span<const Vec3T<Real>> x, int frame,
                     double time) {
  const char* type = sizeof(Real) == sizeof(float) ? "float" : "double";
  const bool normals = !t.triangles.empty();
  std::string s = "ply\nformat ascii 1.0\ncomment vbd frame " + std::to_string(frame) +
                  ", t = " + format_time(time) + " s\nelement vertex " +
                  std::to_string(t.vertices.size()) + '\n';
  for (const char* p : {"x", "y", "z"}) s += std::string("property ") + type + ' ' + p + '\n';
  if (normals)
    for (const char* p : {"nx", "ny", "nz"}) s += std::string("property ") + type + ' ' + p + '\n';
  if (!t.triangles.empty())
    s += "element face " + std::to_string(t.triangles.size()) +
         "\nproperty list uchar int vertex_indices\n";
  if (!t.lines.empty())
    s += "element edge " + std::to_string(t.lines.size()) +
         "\nproperty int vertex1\nproperty int vertex2\n";
  s += "end_header\n";
  std::vector<Vec3T<Real>> n;
  if (normals) n = vertex_normals(t, x);
  for (std::size_t i = 0; i < t.vertices.size(); ++i) {
    append_vec(s, x[t.vertices[i]], false);
    if (normals) append_vec(s, n[i]);
    s += '\n';
  }
  for (const auto& tri : t.triangles)
    s += "3 " + std::to_string(tri[0]) + ' ' + std::to_string(tri[1]) + ' ' +
         std::to_string(tri[2]) + '\n';
  for (const auto& l : t.lines) s += std::to_string(l[0]) + ' ' + std::to_string(l[1]) + '\n';
  return s;
}

// An earlier run's output in a frame directory: frame_*.{obj,ply,vtu,png}, collider_*.*,
// frames.pvd.
bool is_run_output(const std::filesystem::path& p) {
  const std::string name = p.filename().string();
  const std::string ext = p.extension().string();
  if (name == "frames.pvd") return true;
  const bool known = ext == ".obj" || ext == ".ply" || ext == ".vtu" || ext == ".png";
  return known && (name.starts_with("frame_") || name.starts_with("collider_"));
}

}  // namespace

void write_atomically(const std::filesystem::path& path,
                      const std::function<void(const std::filesystem::path& tmp)>& write) {
  const std::filesystem::path tmp =
      path.parent_path() / ("." + path.filename().string() + "." + std::to_string(::getpid()) + ".tmp");
  std::error_code ec;
  try {
    write(tmp);
  } catch (const OutputError&) {
    std::filesystem::remove(tmp, ec);
    throw;
  } catch (const std::exception& e) {
    std::filesystem::remove(tmp, ec);
    throw OutputError(e.what());
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw OutputError("cannot write '" + path.string() + "': " + ec.message());
  }
}

void write_text_atomically(const std::filesystem::path& path, std::string_view text) {
  write_atomically(path, [&](const std::filesystem::path& tmp) {
    std::FILE* f = std::fopen(tmp.string().c_str(), "wb");
    if (!f)
      throw OutputError("cannot open '" + path.string() + "' for writing: " + std::strerror(errno));
    const bool wrote = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    const int saved_errno = errno;
    const bool flushed = std::fflush(f) == 0;
    const bool closed = std::fclose(f) == 0;
    if (!wrote || !flushed || !closed)
      throw OutputError("cannot write '" + path.string() +
                        "': " + std::strerror(wrote ? errno : saved_errno));
  });
}

void check_writable(const std::filesystem::path& path, const char* what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw OutputError(std::string(what) + " '" + path.string() + "' is a directory, expected a file name");
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  if (!std::filesystem::is_directory(dir, ec))
    throw OutputError(std::string(what) + " '" + path.string() + "': the folder '" + dir.string() +
                      "' does not exist");
  // The file is written as a temporary file in that folder, then renamed: try one now.
  const std::filesystem::path probe =
      dir / ("." + path.filename().string() + "." + std::to_string(::getpid()) + ".check");
  std::FILE* f = std::fopen(probe.string().c_str(), "wb");
  if (!f)
    throw OutputError(std::string(what) + " '" + path.string() + "' cannot be written: " +
                      std::strerror(errno));
  std::fclose(f);
  std::filesystem::remove(probe, ec);
}

std::string_view extension(MeshFormat f) {
  switch (f) {
    case MeshFormat::obj: return "obj";
    case MeshFormat::ply: return "ply";
    case MeshFormat::vtu: return "vtu";
  }
  return "obj";
}

std::optional<MeshFormat> parse_mesh_format(std::string_view s) {
  if (s == "obj") return MeshFormat::obj;
  if (s == "ply") return MeshFormat::ply;
  if (s == "vtu") return MeshFormat::vtu;
  return std::nullopt;
}

OutputTopology surface_topology(const TetMesh& mesh, Index first) {
  OutputTopology t;
  const auto tris = boundary_triangles(mesh);
  std::vector<Index> local(mesh.X.size(), -1);  // mesh vertex → output vertex
  for (const auto& tri : tris)
    for (Index v : tri)
      if (local[v] < 0) {
        local[v] = Index(t.vertices.size());
        t.vertices.push_back(first + v);
      }
  t.triangles.reserve(tris.size());
  for (const auto& tri : tris) t.triangles.push_back({local[tri[0]], local[tri[1]], local[tri[2]]});
  return t;
}

OutputTopology line_topology(const SpringMesh& mesh, Index first) {
  OutputTopology t;
  for (std::size_t v = 0; v < mesh.X.size(); ++v) t.vertices.push_back(first + Index(v));
  t.lines = mesh.edges;
  return t;
}

FrameWriter::FrameWriter(std::filesystem::path dir, MeshFormat format, OutputTopology topology,
                         int frame_count, bool overwrite)
    : m_dir(std::move(dir)),
      m_format(format),
      m_topology(std::move(topology)),
      m_digits(std::max(4, int(std::to_string(std::max(0, frame_count - 1)).size()))) {
  std::error_code ec;
  if (std::filesystem::exists(m_dir, ec) && !std::filesystem::is_directory(m_dir, ec))
    throw OutputError("'" + m_dir.string() + "' exists and is not a directory");
  std::filesystem::create_directories(m_dir, ec);
  if (ec) throw OutputError("cannot create directory '" + m_dir.string() + "': " + ec.message());
  if (!std::filesystem::is_directory(m_dir, ec))
    throw OutputError("'" + m_dir.string() + "' exists and is not a directory");
  // An earlier run's frames would be partly overwritten and partly left stale.
  std::vector<std::filesystem::path> earlier;
  for (const auto& e : std::filesystem::directory_iterator(m_dir, ec))
    if (is_run_output(e.path())) earlier.push_back(e.path());
  if (ec) throw OutputError("cannot list directory '" + m_dir.string() + "': " + ec.message());
  if (!earlier.empty() && !overwrite)
    throw OutputError("'" + m_dir.string() + "' holds " + std::to_string(earlier.size()) +
                      " files of an earlier run (e.g. " + earlier.front().filename().string() +
                      "); use another --out directory, or --overwrite to remove them first");
  for (const auto& p : earlier) {
    std::filesystem::remove(p, ec);
    if (ec) throw OutputError("--overwrite: cannot remove '" + p.string() + "': " + ec.message());
  }
}

std::filesystem::path FrameWriter::frame_path(int frame) const {
  char name[64];
  std::snprintf(name, sizeof name, "frame_%0*d.%s", m_digits, frame,
                std::string(extension(m_format)).c_str());
  return m_dir / name;
}

template <typename Real>
void FrameWriter::write(int frame, std::span<const Vec3T<Real>> x, double time,
                        const OutputTopology& topology, std::span<const Vec3T<Real>> v) const {
  for (Index i : topology.vertices)
    if (i < 0 || std::size_t(i) >= x.size())
      throw OutputError("frame " + std::to_string(frame) + ": output vertex " +
                        std::to_string(i) + " out of range [0, " + std::to_string(x.size()) +
                        ")");
  if (m_format == MeshFormat::vtu) {
    if (!v.empty() && v.size() != x.size())
      throw OutputError("frame " + std::to_string(frame) + ": " + std::to_string(v.size()) +
                        " velocities for " + std::to_string(x.size()) + " vertices");
    std::vector<Vec3d> xo, vo;
    xo.reserve(topology.vertices.size());
    for (Index i : topology.vertices) xo.push_back(cast<double>(x[i]));
    if (!v.empty())
      for (Index i : topology.vertices) vo.push_back(cast<double>(v[i]));
    io::VtuCells cells{xo, topology.tets, topology.triangles, topology.lines, vo, time};
    write_atomically(frame_path(frame), [&](const std::filesystem::path& tmp) {
      try {
        io::write_vtu_cells(tmp.string(), cells);
      } catch (const InvalidInput& e) {
        throw OutputError(e.what());
      }
    });
    return;
  }
  write_text_atomically(frame_path(frame), m_format == MeshFormat::obj
                                               ? obj_text(topology, x, frame, time)
                                               : ply_text(topology, x, frame, time));
}

template void FrameWriter::write<float>(int, std::span<const Vec3f>, double,
                                        const OutputTopology&, std::span<const Vec3f>) const;
template void FrameWriter::write<double>(int, std::span<const Vec3d>, double,
                                         const OutputTopology&, std::span<const Vec3d>) const;

}  // namespace vbd::app
