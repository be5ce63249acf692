// Surface mesh IO: the assimp importer (VBD_WITH_ASSIMP), the steps shared by every surface
// reader (transform, weld, degenerate triangles), load_surface_mesh and the OBJ / PLY writers.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <sstream>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "io_text.hpp"
#include "vbd/config.hpp"
#include "vbd/core/error.hpp"
#include "vbd/io/surface_io.hpp"

#if VBD_WITH_ASSIMP
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>
#endif

namespace vbd {

namespace detail::io {

double Affine::det() const {
  return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
         a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
         a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
}

Affine Affine::after(const Affine& b) const {
  Affine c;
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 4; ++col) {
      double s = col == 3 ? a[r][3] : 0.0;
      for (int k = 0; k < 3; ++k) s += a[r][k] * b.a[k][col];
      c.a[r][col] = s;
    }
  return c;
}

Affine options_affine(const SurfaceReadOptions& o, std::string_view name) {
  if (!std::isfinite(o.scale) || o.scale == 0.0)
    fail(name, "option scale = " + std::to_string(o.scale) + ", expected a finite nonzero number");
  if (!std::isfinite(o.weld_tolerance) || o.weld_tolerance < 0.0)
    fail(name, "option weld_tolerance = " + std::to_string(o.weld_tolerance) +
                   ", expected a finite number >= 0");
  if (o.weld_tolerance > 0.0 && !o.weld) fail(name, "option weld_tolerance > 0 needs weld = true");
  for (const double v : o.transform)
    if (!std::isfinite(v)) fail(name, "option transform has a non-finite entry");
  if (o.transform[12] != 0.0 || o.transform[13] != 0.0 || o.transform[14] != 0.0 ||
      o.transform[15] != 1.0)
    fail(name, "option transform: the last row must be 0 0 0 1 (an affine map)");
  Affine m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c)
      m.a[r][c] = o.transform[static_cast<std::size_t>(4 * r + c)] * (c < 3 ? o.scale : 1.0);
  if (m.det() == 0.0) fail(name, "option transform (with scale) is singular");
  return m;
}

namespace {

// Groups of vertices at identical positions: map[i] = smallest index at the position of i.
void weld_exact(const std::vector<Vec3d>& X, std::vector<Index>& map) {
  std::vector<Index> order(X.size());
  std::iota(order.begin(), order.end(), Index(0));
  auto less = [&](Index i, Index j) {
    const Vec3d& a = X[static_cast<std::size_t>(i)];
    const Vec3d& b = X[static_cast<std::size_t>(j)];
    if (a[0] != b[0]) return a[0] < b[0];
    if (a[1] != b[1]) return a[1] < b[1];
    if (a[2] != b[2]) return a[2] < b[2];
    return i < j;
  };
  std::sort(order.begin(), order.end(), less);
  for (std::size_t k = 0; k < order.size();) {
    std::size_t e = k + 1;
    const Vec3d& p = X[static_cast<std::size_t>(order[k])];
    while (e < order.size()) {
      const Vec3d& q = X[static_cast<std::size_t>(order[e])];
      if (!(q[0] == p[0] && q[1] == p[1] && q[2] == p[2])) break;
      ++e;
    }
    for (std::size_t j = k; j < e; ++j) map[static_cast<std::size_t>(order[j])] = order[k];
    k = e;
  }
}

// Merges each representative vertex into the lowest-indexed earlier representative within
// `tol` (a uniform grid of cell size tol; the 27 cells around a vertex hold every candidate).
void weld_tolerance(const std::vector<Vec3d>& X, double tol, std::vector<Index>& map) {
  struct Key {
    std::int64_t c[3];
    bool operator==(const Key& o) const {
      return c[0] == o.c[0] && c[1] == o.c[1] && c[2] == o.c[2];
    }
  };
  struct Hash {
    std::size_t operator()(const Key& k) const {
      std::uint64_t h = 1469598103934665603ull;
      for (const std::int64_t v : k.c) h = (h ^ static_cast<std::uint64_t>(v)) * 1099511628211ull;
      return static_cast<std::size_t>(h);
    }
  };
  constexpr double LIMIT = 4e18;  // cells beyond ±LIMIT are clamped (only slower, still exact)
  auto cell = [&](const Vec3d& x) {
    Key k;
    for (int d = 0; d < 3; ++d) {
      const double c = std::floor(x[d] / tol);
      k.c[d] = static_cast<std::int64_t>(std::clamp(c, -LIMIT, LIMIT));
    }
    return k;
  };
  std::unordered_map<Key, std::vector<Index>, Hash> grid;
  const double tol2 = tol * tol;
  for (std::size_t i = 0; i < X.size(); ++i) {
    if (map[i] != static_cast<Index>(i)) continue;  // already welded exactly
    const Key k = cell(X[i]);
    Index best = -1;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const Key n{{k.c[0] + dx, k.c[1] + dy, k.c[2] + dz}};
          const auto it = grid.find(n);
          if (it == grid.end()) continue;
          for (const Index j : it->second)
            if (squared_norm(X[static_cast<std::size_t>(j)] - X[i]) <= tol2 &&
                (best < 0 || j < best))
              best = j;
        }
    if (best >= 0) {
      map[i] = best;
    } else {
      grid[k].push_back(static_cast<Index>(i));
    }
  }
  // Vertices welded exactly to a representative follow it.
  for (std::size_t i = 0; i < X.size(); ++i) map[i] = map[static_cast<std::size_t>(map[i])];
}

}  // namespace

TriMesh finish_surface(std::vector<Vec3d> X, std::vector<std::array<Index, 3>> tris,
                       const SurfaceReadOptions& options, SurfaceReadInfo& info,
                       std::string_view name, std::size_t end_line) {
  for (std::size_t i = 0; i < X.size(); ++i)
    if (!all_finite(X[i]))
      fail(name, "vertex " + std::to_string(i) +
                     " has a non-finite coordinate (after scale and transform)");
  TriMesh mesh;
  if (options.weld && !X.empty()) {
    std::vector<Index> map(X.size());
    std::iota(map.begin(), map.end(), Index(0));
    weld_exact(X, map);
    if (options.weld_tolerance > 0.0) weld_tolerance(X, options.weld_tolerance, map);
    // Compact: representatives keep their order.
    std::vector<Index> index(X.size(), -1);
    mesh.X.reserve(X.size());
    for (std::size_t i = 0; i < X.size(); ++i)
      if (map[i] == static_cast<Index>(i)) {
        index[i] = static_cast<Index>(mesh.X.size());
        mesh.X.push_back(X[i]);
      }
    info.welded_vertices = X.size() - mesh.X.size();
    for (auto& t : tris)
      for (Index& v : t) v = index[static_cast<std::size_t>(map[static_cast<std::size_t>(v)])];
  } else {
    mesh.X = std::move(X);
  }
  mesh.tris.reserve(tris.size());
  for (const auto& t : tris) {
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      ++info.dropped_triangles;
      continue;
    }
    mesh.tris.push_back(t);
  }
  // Vertices no triangle uses are removed (assimp drops them too, so both readers agree).
  std::vector<Index> index(mesh.X.size(), -1);
  for (const auto& t : mesh.tris)
    for (const Index v : t) index[static_cast<std::size_t>(v)] = 0;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < mesh.X.size(); ++i)
    if (index[i] == 0) {
      index[i] = static_cast<Index>(kept);
      mesh.X[kept++] = mesh.X[i];
    }
  info.unreferenced_vertices = mesh.X.size() - kept;
  mesh.X.resize(kept);
  for (auto& t : mesh.tris)
    for (Index& v : t) v = index[static_cast<std::size_t>(v)];
  if (mesh.tris.empty())
    fail_at(name, end_line,
            "no triangles found (" + std::to_string(info.dropped_triangles) +
                " dropped for repeating a vertex, " + std::to_string(info.skipped_primitives) +
                " points / lines skipped)");
  return mesh;
}

}  // namespace detail::io

namespace {

using namespace detail::io;

#if VBD_WITH_ASSIMP

Affine to_affine(const aiMatrix4x4& m) {
  Affine a;
  for (unsigned r = 0; r < 3; ++r)
    for (unsigned c = 0; c < 4; ++c) a.a[r][c] = static_cast<double>(m[r][c]);
  return a;
}

TriMesh load_with_assimp(const std::filesystem::path& path, const SurfaceReadOptions& options,
                         SurfaceReadInfo& info) {
  const std::string name = path.string();
  const Affine user = options_affine(options, name);

  Assimp::Importer importer;
  unsigned flags = aiProcess_ValidateDataStructure | aiProcess_SortByPType;
  if (options.triangulate) flags |= aiProcess_Triangulate;
  if (options.weld) {
    // Attributes would keep vertices at one position apart (STL: per-face normals).
    importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS,
                                aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS |
                                    aiComponent_COLORS | aiComponent_TEXCOORDS |
                                    aiComponent_BONEWEIGHTS);
    flags |= aiProcess_RemoveComponent | aiProcess_JoinIdenticalVertices;
  }
  const aiScene* scene = importer.ReadFile(name, flags);
  if (!scene)
    fail(name, std::string("assimp could not read the file: ") + importer.GetErrorString());
  if (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE)
    fail(name, "assimp read an incomplete scene (no meshes?)");

  std::vector<Vec3d> X;
  std::vector<std::array<Index, 3>> tris;
  bool done = false;
  auto add_mesh = [&](const aiMesh& m, const Affine& world) {
    const Affine map = user.after(world);
    const bool flip = map.det() < 0;
    const std::size_t base = X.size();
    if (base + m.mNumVertices > static_cast<std::size_t>(std::numeric_limits<Index>::max()))
      fail(name, "more vertices than an Index can address");
    std::size_t added = 0;
    for (unsigned f = 0; f < m.mNumFaces; ++f) {
      const aiFace& face = m.mFaces[f];
      if (face.mNumIndices < 3) {
        ++info.skipped_primitives;
        continue;
      }
      if (face.mNumIndices > 3 && !options.triangulate)
        fail(name, "mesh '" + std::string(m.mName.C_Str()) + "' face " + std::to_string(f) +
                       " has " + std::to_string(face.mNumIndices) +
                       " vertices and triangulate is off");
      for (unsigned k = 0; k < face.mNumIndices; ++k)
        if (face.mIndices[k] >= m.mNumVertices)
          fail(name, "mesh '" + std::string(m.mName.C_Str()) + "' face " + std::to_string(f) +
                         ": vertex index " + std::to_string(face.mIndices[k]) + " out of range");
      for (unsigned k = 1; k + 1 < face.mNumIndices; ++k) {
        std::array<Index, 3> t = {static_cast<Index>(base + face.mIndices[0]),
                                  static_cast<Index>(base + face.mIndices[k]),
                                  static_cast<Index>(base + face.mIndices[k + 1])};
        if (flip) std::swap(t[1], t[2]);
        tris.push_back(t);
        ++added;
      }
    }
    X.reserve(base + m.mNumVertices);
    for (unsigned v = 0; v < m.mNumVertices; ++v) {
      const aiVector3D& p = m.mVertices[v];
      X.push_back(map.apply(
          Vec3d{{static_cast<double>(p.x), static_cast<double>(p.y), static_cast<double>(p.z)}}));
    }
    ++info.meshes;
    if (!options.merge_meshes && added > 0) done = true;
  };

  if (scene->mRootNode) {
    // Depth-first over the node graph with the accumulated transform (no recursion: the
    // depth of a file's node tree is not ours to bound).
    std::vector<std::pair<const aiNode*, Affine>> stack = {
        {scene->mRootNode, to_affine(scene->mRootNode->mTransformation)}};
    while (!stack.empty() && !done) {
      const auto [node, world] = stack.back();
      stack.pop_back();
      for (unsigned i = 0; i < node->mNumMeshes && !done; ++i) {
        const unsigned mi = node->mMeshes[i];
        if (mi >= scene->mNumMeshes || !scene->mMeshes[mi]) fail(name, "bad mesh reference");
        add_mesh(*scene->mMeshes[mi], world);
      }
      // Children pushed in reverse so they are visited in file order.
      for (unsigned c = node->mNumChildren; c-- > 0;) {
        const aiNode* child = node->mChildren[c];
        if (child) stack.emplace_back(child, world.after(to_affine(child->mTransformation)));
      }
    }
  } else {
    for (unsigned i = 0; i < scene->mNumMeshes && !done; ++i)
      if (scene->mMeshes[i]) add_mesh(*scene->mMeshes[i], Affine{});
  }
  return finish_surface(std::move(X), std::move(tris), options, info, name);
}

#endif  // VBD_WITH_ASSIMP

void check_for_writing(const TriMesh& m, std::span<const Vec3d> x, const char* writer) {
  const std::size_t n = x.empty() ? m.X.size() : x.size();
  if (!x.empty() && x.size() != m.X.size())
    throw InvalidInput(std::string(writer) + ": " + std::to_string(x.size()) +
                       " positions for a mesh of " + std::to_string(m.X.size()) + " vertices");
  for (std::size_t f = 0; f < m.tris.size(); ++f)
    for (const Index i : m.tris[f])
      if (i < 0 || static_cast<std::size_t>(i) >= n)
        throw InvalidInput(std::string(writer) + ": triangle " + std::to_string(f) +
                           ": vertex index " + std::to_string(i) + " out of range [0, " +
                           std::to_string(n) + ")");
}

std::string obj_text(const TriMesh& m, std::span<const Vec3d> x) {
  check_for_writing(m, x, "write_obj");
  const std::span<const Vec3d> pos = x.empty() ? std::span<const Vec3d>(m.X) : x;
  std::string s = "# written by vbd\n";
  s.reserve(s.size() + pos.size() * 60 + m.tris.size() * 30);
  for (const Vec3d& p : pos) {
    s += "v ";
    append_vec3(s, p);
    s += '\n';
  }
  for (const auto& t : m.tris) {
    s += 'f';
    for (const Index i : t) {
      s += ' ';
      append_int(s, std::int64_t(i) + 1);
    }
    s += '\n';
  }
  return s;
}

std::string ply_text(const TriMesh& m, std::span<const Vec3d> x) {
  check_for_writing(m, x, "write_ply");
  const std::span<const Vec3d> pos = x.empty() ? std::span<const Vec3d>(m.X) : x;
  std::string s = "ply\nformat ascii 1.0\ncomment written by vbd\nelement vertex ";
  append_int(s, static_cast<std::int64_t>(pos.size()));
  s += "\nproperty double x\nproperty double y\nproperty double z\nelement face ";
  append_int(s, static_cast<std::int64_t>(m.tris.size()));
  s += "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const Vec3d& p : pos) {
    append_vec3(s, p);
    s += '\n';
  }
  for (const auto& t : m.tris) {
    s += '3';
    for (const Index i : t) {
      s += ' ';
      append_int(s, i);
    }
    s += '\n';
  }
  return s;
}

}  // namespace

bool surface_io_uses_assimp() { return VBD_WITH_ASSIMP != 0; }

TriMesh load_surface_mesh(const std::filesystem::path& path, const SurfaceReadOptions& options,
                          SurfaceReadInfo* info) {
  SurfaceReadInfo local;
  SurfaceReadInfo& out = info ? *info : local;
  out = {};
  // OBJ always goes through the built-in reader (exact doubles, line numbers in errors,
  // fuzzed), also when assimp is there for the other formats.
  const std::string ext = lower(path.extension().string());
  if (ext == ".obj") return read_obj(path, options, &out);
#if VBD_WITH_ASSIMP
  {
    // assimp opens the file itself: check first what it is and its size, like read_file
    // (no FIFO, no device, nothing above the mesh cap), and say what is wrong.
    const std::string name = path.string();
    std::error_code ec;
    const auto st = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(st)) fail(name, "cannot open file (no such file)");
    if (!std::filesystem::is_regular_file(st))
      fail(name, "is " + file_kind(st) + ", expected a regular file");
    const std::uintmax_t size = std::filesystem::file_size(path, ec);
    if (ec || size > MAX_MESH_FILE_BYTES)
      fail(name, std::to_string(size) + " bytes, more than the limit of " +
                     std::to_string(MAX_MESH_FILE_BYTES) + " bytes for a mesh file");
  }
  return load_with_assimp(path, options, out);
#else
  fail(path.string(), "cannot read '" + path.extension().string() +
                          "' surface meshes: vbd was built without assimp (VBD_WITH_ASSIMP=OFF), "
                          "which leaves only .obj");
#endif
}

void write_obj(std::ostream& out, const TriMesh& mesh, std::span<const Vec3d> x) {
  write_stream(out, obj_text(mesh, x));
}
void write_obj(const std::filesystem::path& path, const TriMesh& mesh, std::span<const Vec3d> x) {
  write_file(path, obj_text(mesh, x));
}
void write_ply(std::ostream& out, const TriMesh& mesh, std::span<const Vec3d> x) {
  write_stream(out, ply_text(mesh, x));
}
void write_ply(const std::filesystem::path& path, const TriMesh& mesh, std::span<const Vec3d> x) {
  write_file(path, ply_text(mesh, x));
}

}  // namespace vbd
