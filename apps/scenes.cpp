#include "scenes.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <sstream>
#include <utility>

#include <string>
#include <vector>

#include "vbd/core/error.hpp"
#include "vbd/mesh/builders.hpp"
#include "vbd/solver/solver.hpp"

namespace vbd::app {
namespace {

constexpr std::array<SceneInfo, 10> CATALOG{{
    {"beam", "soft Neo-Hookean beam (2 m) clamped at x = 0, sagging under gravity"},
    {"cube_drop", "soft tet cube (0.5 m) dropped from 1 m onto a ground plane with friction"},
    {"chain", "spring chain pinned at the top, released horizontal so it swings"},
    {"cloth_hang", "1 m StVK cloth pinned at two corners, released horizontal so it swings down"},
    {"cloth_twist", "1 x 0.4 m cloth strip, short edges turned opposite ways: a helicoid (no gravity)"},
    {"cloth_tear", "50x50-vertex cloth hanging from two grabbed edges pulled apart until it tears"},
    {"cloth_sphere", "cloth dropped on a sphere collider mesh, with friction and self-contact"},
    {"cube_stack", "3 soft tet cubes falling into a stack on the ground (body-body contact)"},
    {"ball_bounce", "soft tet ball bouncing on a ground collider mesh"},
    {"cloth_fold", "cloth dropped edge-first, folding onto itself on the ground (self-contact)"},
}};

std::string format_g(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// Rotates the mesh about `center` by `angle` radians about the unit `axis` (Rodrigues).
// A rotation keeps the tets positively oriented.
void rotate(TetMesh& mesh, const Vec3d& center, const Vec3d& axis, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  for (auto& x : mesh.X) {
    const Vec3d p = x - center;
    x = center + c * p + s * cross(axis, p) + ((1.0 - c) * dot(axis, p)) * axis;
  }
}

template <typename Real>
Scene<Real> beam() {
  const int nx = 24, ny = 4, nz = 4;
  const Vec3d size{{2.0, 0.25, 0.25}};
  SolidMaterial mat;
  mat.youngs_modulus = 1e6;
  mat.poisson_ratio = 0.4;
  mat.density = 1000.0;
  mat.damping = 0.01;  // Rayleigh stiffness damping, s: the swing slowly dies down
  mat.model = SolidModel::stable_neo_hookean;

  Scene<Real> s;
  s.name = "beam";
  const TetMesh mesh = make_tet_box(nx, ny, nz, size, {{0.0, -0.5 * size[1], -0.5 * size[2]}});
  const Index first = s.model.add_tet_mesh(mesh, mat, "beam").first_vertex;
  for (std::size_t v = 0; v < mesh.X.size(); ++v)
    if (mesh.X[v][0] <= 1e-12) s.model.fix_vertex(first + Index(v));
  s.model.finalize();
  s.output = surface_topology(mesh, first);
  s.description = "2 x 0.25 x 0.25 m beam, 24x4x4 cells, stable Neo-Hookean E = " +
                  format_g(mat.youngs_modulus) + " Pa, nu = " + format_g(mat.poisson_ratio) +
                  ", density " + format_g(mat.density) + " kg/m^3, damping " +
                  format_g(mat.damping) + " s, clamped at x = 0";
  return s;
}

template <typename Real>
Scene<Real> cube_drop() {
  const int n = 8;
  const double edge = 0.5, drop_height = 1.0;  // height of the lowest point above the ground
  SolidMaterial mat;
  mat.youngs_modulus = 2e5;
  mat.poisson_ratio = 0.35;
  mat.density = 1000.0;
  mat.model = SolidModel::stable_neo_hookean;

  Scene<Real> s;
  s.name = "cube_drop";
  TetMesh mesh = make_tet_box(n, n, n, {{edge, edge, edge}}, {{-0.5 * edge, 0.0, -0.5 * edge}});
  // Tilted so that it lands on an edge and tips over instead of landing flat.
  const Vec3d center{{0.0, 0.5 * edge, 0.0}};
  rotate(mesh, center, {{0.0, 0.0, 1.0}}, 20.0 * std::numbers::pi / 180.0);
  rotate(mesh, center, {{1.0, 0.0, 0.0}}, 10.0 * std::numbers::pi / 180.0);
  double y_min = mesh.X[0][1];
  for (const auto& x : mesh.X) y_min = std::min(y_min, x[1]);
  for (auto& x : mesh.X) x[1] += drop_height - y_min;

  const Index first = s.model.add_tet_mesh(mesh, mat, "cube").first_vertex;
  double mass = 0.0;
  for (Real m : s.model.masses()) mass += double(m);
  // Per-vertex penalty stiffness, scaled to the body: 1e6 N/m for 100 kg.
  const double k_c = 1e4 * mass, mu_c = 0.5;
  s.model.add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, k_c, mu_c);
  s.model.finalize();
  s.output = surface_topology(mesh, first);
  s.description = "0.5 m cube, 8^3 cells, stable Neo-Hookean E = " + format_g(mat.youngs_modulus) +
                  " Pa, nu = " + format_g(mat.poisson_ratio) + ", mass " + format_g(mass) +
                  " kg, tilted, dropped from 1 m; ground y = 0, k_c = " + format_g(k_c) +
                  " N/m, mu_c = " + format_g(mu_c);
  return s;
}

template <typename Real>
Scene<Real> chain() {
  const int springs = 20;
  const double segment = 0.05, vertex_mass = 0.05, k = 2000.0;
  Scene<Real> s;
  s.name = "chain";
  const SpringMesh mesh = make_spring_chain(springs, segment, {{0.0, 1.5, 0.0}}, {{1.0, 0.0, 0.0}});
  const Index first = s.model.add_spring_mesh(mesh, vertex_mass, k, 0.0, "chain").first_vertex;
  s.model.fix_vertex(first);
  s.model.finalize();
  s.output = line_topology(mesh, first);
  s.description = std::to_string(springs) + " springs of " + format_g(segment) + " m, k = " +
                  format_g(k) + " N/m, " + format_g(vertex_mass) +
                  " kg per vertex, pinned at (0, 1.5, 0), released along +x";
  return s;
}

// Cotton-like cloth: E t = 1e3 N/m, 0.2 kg/m^2, bending from E and t (k = E t^3/(24(1-nu^2))).
ClothMaterial cotton() {
  ClothMaterial m;
  m.youngs_modulus = 1e6;
  m.poisson_ratio = 0.3;
  m.thickness = 1e-3;
  m.areal_density = 0.2;
  m.damping = 0.01;  // Rayleigh k_d, s
  m.model = MembraneModel::stvk;
  m.bending_stiffness = -1.0;
  return m;
}

std::string cloth_material_text(const ClothMaterial& m) {
  return std::string(m.model == MembraneModel::stvk ? "StVK" : "Neo-Hookean") +
         " membrane E = " + format_g(m.youngs_modulus) + " Pa, nu = " +
         format_g(m.poisson_ratio) + ", t = " + format_g(m.thickness * 1e3) + " mm, " +
         format_g(m.areal_density) + " kg/m^2, bending k = " +
         format_g(bending_stiffness_of(m)) + " N m, damping " + format_g(m.damping) + " s";
}

// Model vertices of grid column i (all j) of a make_cloth_grid(nx, ny) mesh added at `first`.
std::vector<Index> grid_column(int nx, int ny, int i, Index first) {
  std::vector<Index> v;
  for (int j = 0; j <= ny; ++j) v.push_back(first + Index(i + (nx + 1) * j));
  return v;
}

template <typename Real>
Scene<Real> cloth_hang() {
  const int n = 32;
  const double size = 1.0, height = 1.5;
  const ClothMaterial mat = cotton();
  Scene<Real> s;
  s.name = "cloth_hang";
  s.cloth = true;
  // Horizontal in the xz plane, normal +y (x cross -z); vertices 0 and n are the two corners
  // of the z = +0.5 edge.
  const TriMesh mesh = make_cloth_grid(n, n, size, size, {{-0.5 * size, height, 0.5 * size}},
                                       {{1.0, 0.0, 0.0}}, {{0.0, 0.0, -1.0}});
  const Index first = s.model.add_cloth(mesh, mat, "cloth").first_vertex;
  s.model.fix_vertex(first);
  s.model.fix_vertex(first + n);
  s.model.finalize();
  s.description = "1 x 1 m cloth, " + std::to_string(n) + "x" + std::to_string(n) + " quads, " +
                  cloth_material_text(mat) + ", horizontal at y = " + format_g(height) +
                  ", pinned at the corners (-0.5, " + format_g(height) + ", 0.5) and (0.5, " +
                  format_g(height) + ", 0.5)";
  return s;
}

template <typename Real>
Scene<Real> cloth_twist() {
  const int nx = 40, ny = 16;
  const double length = 1.0, width = 0.4, height = 1.0;
  const double omega = std::numbers::pi / 4;  // rad/s, each end, opposite senses: a half
                                              // turn between the ends after 2 s
  // Stiffer in bending than the cotton (k from E and t would be 4.6e-5 N m), like felt: the
  // stretched edges of a twisted strip (helices, longer than the centre line) pull inwards,
  // and a strip that hardly resists bending buckles across and folds up in the middle
  // instead of staying a helicoid (with the cotton's own k from about a third of a turn on).
  ClothMaterial mat = cotton();
  mat.bending_stiffness = 1e-2;
  Scene<Real> s;
  s.name = "cloth_twist";
  s.cloth = true;
  s.gravity = Vec3d::zero();
  // In the xz plane, long along x, centre line on the x axis at y = height.
  const TriMesh mesh = make_cloth_grid(nx, ny, length, width,
                                       {{-0.5 * length, height, 0.5 * width}},
                                       {{1.0, 0.0, 0.0}}, {{0.0, 0.0, -1.0}});
  const Index first = s.model.add_cloth(mesh, mat, "strip").first_vertex;
  RigidMotion left, right;
  left.pivot = right.pivot = {{0.0, height, 0.0}};  // on the centre line
  left.axis = right.axis = {{1.0, 0.0, 0.0}};
  left.angular_velocity = -omega;
  right.angular_velocity = omega;
  s.model.add_kinematic_group(grid_column(nx, ny, 0, first), left);
  s.model.add_kinematic_group(grid_column(nx, ny, nx, first), right);
  s.model.finalize();
  s.description = "1 x 0.4 m strip, " + std::to_string(nx) + "x" + std::to_string(ny) +
                  " quads, " + cloth_material_text(mat) +
                  "; short edges turned about the long axis at -/+ " + format_g(omega) +
                  " rad/s (half a turn between them every 2 s), no gravity, no self-contact "
                  "(not needed for a moderate twist)";
  return s;
}

template <typename Real>
Scene<Real> cloth_tear() {
  const int n = 49;  // quads per side: 50 x 50 vertices, 4802 triangles
  const double size = 1.0, bottom = 0.5, speed = 0.5;
  ClothMaterial mat = cotton();
  mat.tear_stretch = 1.4;
  Scene<Real> s;
  s.name = "cloth_tear";
  s.cloth = true;
  // Vertical in the xy plane (normal +z), gravity in its plane; the x = -0.5 and x = 0.5
  // edges are grabbed and pulled apart along x.
  const TriMesh mesh = make_cloth_grid(n, n, size, size, {{-0.5 * size, bottom, 0.0}},
                                       {{1.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}});
  const Index first = s.model.add_cloth(mesh, mat, "cloth").first_vertex;
  RigidMotion left, right;
  left.linear_velocity = {{-speed, 0.0, 0.0}};
  right.linear_velocity = {{speed, 0.0, 0.0}};
  s.model.add_kinematic_group(grid_column(n, n, 0, first), left);
  s.model.add_kinematic_group(grid_column(n, n, n, first), right);
  s.model.finalize();
  s.description = "1 x 1 m vertical cloth, " + std::to_string(n) + "x" + std::to_string(n) +
                  " quads, " + cloth_material_text(mat) + ", tears at stretch " +
                  format_g(mat.tear_stretch) + "; side edges pulled apart at " +
                  format_g(speed) + " m/s each, gravity on";
  return s;
}


// ---- contact scenes ---------------------------------------------------------------------

// A ContactSet over the model's collidable surface (membranes and tet boundaries, one body
// per connected component) with the given parameters, no colliders yet.
template <typename Real>
std::shared_ptr<ContactSet<Real>> surface_contacts(const Model<Real>& model,
                                                   const ContactParams& params) {
  auto contacts = std::make_shared<ContactSet<Real>>();
  std::vector<std::array<Index, 3>> tris;
  std::vector<Index> body;
  collision_surface(model, tris, body);
  contacts->set_surface(model.num_vertices(), tris, body);
  contacts->set_params(params);
  return contacts;
}

// Adds a static collider mesh to the scene's contacts and to the meshes its frames show.
template <typename Real>
void add_static_collider(Scene<Real>& s, const TriMesh& mesh) {
  const Index id = s.contacts->add_collider(mesh.X, mesh.tris);
  s.contacts->set_collider_pose(id, mesh.X);
  s.colliders.push_back(mesh);
}


std::string contact_text(const ContactParams& p) {
  return "contact k_c = " + format_g(p.k_c) + " N/m, d_hat = " + format_g(p.d_hat * 1e3) +
         " mm, mu_c = " + format_g(p.mu_c) + (p.self_contact ? ", self-contact" : "") +
         (p.body_contact ? ", body-body contact" : "");
}

template <typename Real>
Scene<Real> cloth_sphere() {
  const int n = 24;  // quads per side: 25 x 25 vertices
  const double size = 1.0, height = 1.0, radius = 0.3;
  const Vec3d center{{0.0, 0.45, 0.0}};
  const ClothMaterial mat = cotton();
  Scene<Real> s;
  s.name = "cloth_sphere";
  s.cloth = true;
  // Horizontal, normal +y, its centre a little off the sphere's axis so it slides off one way.
  const TriMesh mesh = make_cloth_grid(n, n, size, size,
                                       {{-0.5 * size + 0.08, height, 0.5 * size + 0.05}},
                                       {{1.0, 0.0, 0.0}}, {{0.0, 0.0, -1.0}});
  s.model.add_cloth(mesh, mat, "cloth");
  double mass = 0.0;
  for (Real m : s.model.masses()) mass += double(m);
  s.model.add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e4 * mass, 0.5);
  s.model.finalize();
  ContactParams p;
  p.k_c = 1e4;
  p.mu_c = 0.4;
  // 1 cm: with 4 mm the layers of the draped cloth were seen to cross in places.
  p.d_hat = 1e-2;
  p.self_contact = true;
  p.body_contact = false;  // one body
  s.contacts = surface_contacts(s.model, p);
  const int rings = 16, segments = 32;
  add_static_collider(s, make_uv_sphere(radius, rings, segments, center));
  s.ccd_interval = 5;
  s.description = "1 x 1 m cloth, " + std::to_string(n) + "x" + std::to_string(n) +
                  " quads, " + cloth_material_text(mat) + ", dropped from y = " +
                  format_g(height) + " onto a sphere r = " + format_g(radius) +
                  " m at y = " + format_g(center[1]) + " (UV mesh, " + std::to_string(rings) +
                  "x" + std::to_string(segments) + "), ground plane y = 0; " + contact_text(p) +
                  ", CCD every " + std::to_string(s.ccd_interval) + " sweeps";
  return s;
}

template <typename Real>
Scene<Real> cube_stack() {
  const int n = 4;  // cells per cube edge: 125 vertices, 320 tets a cube
  const double edge = 0.3, gap = 0.05;
  SolidMaterial mat;
  mat.youngs_modulus = 2e5;
  mat.poisson_ratio = 0.35;
  mat.density = 500.0;
  mat.damping = 0.005;
  mat.model = SolidModel::stable_neo_hookean;
  Scene<Real> s;
  s.name = "cube_stack";
  OutputTopology out;
  for (int k = 0; k < 3; ++k) {
    // Each one turned about the vertical axis against the one below; centred on one axis (a
    // stack offset by a few cm was seen to creep sideways and topple within 2 s).
    const double bottom = 0.02 + k * (edge + gap);
    TetMesh mesh = make_tet_box(n, n, n, {{edge, edge, edge}},
                                {{-0.5 * edge, bottom, -0.5 * edge}});
    rotate(mesh, {{0.0, bottom + 0.5 * edge, 0.0}}, {{0.0, 1.0, 0.0}},
           (15.0 * k) * std::numbers::pi / 180.0);
    const Index first = s.model.add_tet_mesh(mesh, mat, "cube" + std::to_string(k)).first_vertex;
    const OutputTopology t = surface_topology(mesh, first);
    const Index base = Index(out.vertices.size());
    out.vertices.insert(out.vertices.end(), t.vertices.begin(), t.vertices.end());
    for (const auto& tri : t.triangles)
      out.triangles.push_back({base + tri[0], base + tri[1], base + tri[2]});
  }
  double mass = 0.0;
  for (Real m : s.model.masses()) mass += double(m);
  s.model.add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e4 * mass, 0.5);
  s.model.finalize();
  s.output = std::move(out);
  ContactParams p;
  p.k_c = 2e4 * mass / 3.0;
  p.mu_c = 0.5;
  p.d_hat = 5e-3;
  p.self_contact = false;
  p.body_contact = true;
  s.contacts = surface_contacts(s.model, p);
  s.ccd_interval = 5;
  s.description = "3 cubes of " + format_g(edge) + " m, " + std::to_string(n) + "^3 cells each, " +
                  "stable Neo-Hookean E = " + format_g(mat.youngs_modulus) + " Pa, nu = " +
                  format_g(mat.poisson_ratio) + ", " + format_g(mass / 3.0) +
                  " kg each, stacked " + format_g(gap) +
                  " m apart, each turned 15 deg about the vertical against the one below; ground plane y = 0 (k_c = " +
                  format_g(1e4 * mass) + " N/m, mu_c = 0.5); " + contact_text(p) +
                  ", CCD every " + std::to_string(s.ccd_interval) + " sweeps";
  return s;
}

template <typename Real>
Scene<Real> ball_bounce() {
  const int n = 6;  // cells across: 343 vertices
  const double radius = 0.2, drop_height = 1.0;
  SolidMaterial mat;
  mat.youngs_modulus = 5e4;
  mat.poisson_ratio = 0.4;
  mat.density = 300.0;
  mat.model = SolidModel::stable_neo_hookean;
  Scene<Real> s;
  s.name = "ball_bounce";
  const TetMesh mesh = make_tet_ball(radius, n, {{0.0, drop_height + radius, 0.0}});
  const Index first = s.model.add_tet_mesh(mesh, mat, "ball").first_vertex;
  s.model.finalize();
  s.output = surface_topology(mesh, first);
  double mass = 0.0;
  for (Real m : s.model.masses()) mass += double(m);
  ContactParams p;
  p.k_c = 1e4 * mass;
  p.mu_c = 0.3;
  p.d_hat = 5e-3;
  p.self_contact = false;
  p.body_contact = false;  // one body
  s.contacts = surface_contacts(s.model, p);
  // Ground: a 4 x 4 m square of 8 x 8 quads at y = 0, facing up.
  add_static_collider(s, make_cloth_grid(8, 8, 4.0, 4.0, {{-2.0, 0.0, 2.0}}, {{1.0, 0.0, 0.0}},
                                         {{0.0, 0.0, -1.0}}));
  s.ccd_interval = 5;
  s.description = "ball r = " + format_g(radius) + " m, " + std::to_string(n) +
                  " cells across, stable Neo-Hookean E = " + format_g(mat.youngs_modulus) +
                  " Pa, nu = " + format_g(mat.poisson_ratio) + ", " + format_g(mass) +
                  " kg, dropped from " + format_g(drop_height) +
                  " m onto a 4 x 4 m ground collider mesh (8x8 quads) at y = 0; " +
                  contact_text(p) + ", CCD every " + std::to_string(s.ccd_interval) + " sweeps";
  return s;
}

template <typename Real>
Scene<Real> cloth_fold() {
  const int n = 20;  // quads per side: 21 x 21 vertices
  const double size = 1.0, bottom = 0.02, tilt = 20.0;
  ClothMaterial mat = cotton();
  Scene<Real> s;
  s.name = "cloth_fold";
  s.cloth = true;
  // Nearly vertical, leaning over by `tilt` degrees: the bottom edge lands first, the rest
  // buckles and falls over onto it, folding over itself where it lands.
  const double a = tilt * std::numbers::pi / 180.0;
  const TriMesh mesh = make_cloth_grid(n, n, size, size, {{-0.5 * size, bottom, 0.0}},
                                       {{1.0, 0.0, 0.0}}, {{0.0, std::cos(a), std::sin(a)}});
  s.model.add_cloth(mesh, mat, "cloth");
  double mass = 0.0;
  for (Real m : s.model.masses()) mass += double(m);
  s.model.add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e4 * mass, 0.6);
  s.model.finalize();
  ContactParams p;
  p.k_c = 1e4;
  p.mu_c = 0.3;
  // A 1 cm contact distance and CCD every sweep keep the folds from passing through each
  // other (checked on the frames: no edge crosses a triangle); with 4 mm or CCD every 2-5
  // sweeps some did.
  p.d_hat = 1e-2;
  p.self_contact = true;
  p.body_contact = false;  // one body
  s.contacts = surface_contacts(s.model, p);
  s.ccd_interval = 1;
  s.description = "1 x 1 m cloth, " + std::to_string(n) + "x" + std::to_string(n) + " quads, " +
                  cloth_material_text(mat) + ", standing on its bottom edge leaning " +
                  format_g(tilt) + " deg, dropped on the ground plane y = 0 (mu_c = 0.6); " +
                  contact_text(p) + ", CCD every " + std::to_string(s.ccd_interval) + " sweeps";
  return s;
}

}  // namespace

std::span<const SceneInfo> scene_catalog() { return CATALOG; }

bool is_scene(std::string_view name) {
  for (const auto& s : CATALOG)
    if (s.name == name) return true;
  return false;
}

void write_colliders(std::span<const TriMesh> colliders, const std::filesystem::path& dir,
                     MeshFormat format) {
  for (std::size_t c = 0; c < colliders.size(); ++c) {
    const TriMesh& m = colliders[c];
    char name[32];
    std::snprintf(name, sizeof name, "collider_%04zu.", c);
    const std::filesystem::path path = dir / (name + std::string(extension(format)));
    write_atomically(path, [&](const std::filesystem::path& tmp) {
    std::FILE* f = std::fopen(tmp.string().c_str(), "w");
    if (!f) throw OutputError("cannot write " + path.string());
    if (format == MeshFormat::obj) {
      std::fprintf(f, "# vbd collider %zu (static)\n", c);
      for (const auto& x : m.X) std::fprintf(f, "v %.9g %.9g %.9g\n", x[0], x[1], x[2]);
      for (const auto& t : m.tris) std::fprintf(f, "f %d %d %d\n", t[0] + 1, t[1] + 1, t[2] + 1);
    } else if (format == MeshFormat::vtu) {
      // VTK XML unstructured grid, ASCII: the triangles as VTK_TRIANGLE (type 5) cells.
      std::fprintf(f,
                   "<?xml version=\"1.0\"?>\n<!-- vbd collider %zu (static) -->\n"
                   "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
                   "<UnstructuredGrid>\n<Piece NumberOfPoints=\"%zu\" NumberOfCells=\"%zu\">\n"
                   "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n",
                   c, m.X.size(), m.tris.size());
      for (const auto& x : m.X) std::fprintf(f, "%.9g %.9g %.9g\n", x[0], x[1], x[2]);
      std::fprintf(f, "</DataArray>\n</Points>\n<Cells>\n"
                      "<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n");
      for (const auto& t : m.tris) std::fprintf(f, "%d %d %d\n", t[0], t[1], t[2]);
      std::fprintf(f, "</DataArray>\n<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">\n");
      for (std::size_t k = 0; k < m.tris.size(); ++k) std::fprintf(f, "%zu\n", 3 * (k + 1));
      std::fprintf(f, "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
      for (std::size_t k = 0; k < m.tris.size(); ++k) std::fprintf(f, "5\n");
      std::fprintf(f, "</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    } else {
      std::fprintf(f,
                   "ply\nformat ascii 1.0\ncomment vbd collider %zu (static)\n"
                   "element vertex %zu\nproperty float x\nproperty float y\nproperty float z\n"
                   "element face %zu\nproperty list uchar int vertex_indices\nend_header\n",
                   c, m.X.size(), m.tris.size());
      for (const auto& x : m.X) std::fprintf(f, "%.9g %.9g %.9g\n", x[0], x[1], x[2]);
      for (const auto& t : m.tris) std::fprintf(f, "3 %d %d %d\n", t[0], t[1], t[2]);
    }
    const bool ok = std::ferror(f) == 0 && std::fflush(f) == 0;
    if (std::fclose(f) != 0 || !ok) throw OutputError("cannot write " + path.string());
    });
  }
}

template <typename Real>
Scene<Real> build_scene(std::string_view name) {
  if (name == "beam") return beam<Real>();
  if (name == "cube_drop") return cube_drop<Real>();
  if (name == "chain") return chain<Real>();
  if (name == "cloth_hang") return cloth_hang<Real>();
  if (name == "cloth_twist") return cloth_twist<Real>();
  if (name == "cloth_tear") return cloth_tear<Real>();
  if (name == "cloth_sphere") return cloth_sphere<Real>();
  if (name == "cube_stack") return cube_stack<Real>();
  if (name == "ball_bounce") return ball_bounce<Real>();
  if (name == "cloth_fold") return cloth_fold<Real>();
  throw InvalidInput("unknown scene '" + std::string(name) + "'");
}

template Scene<float> build_scene<float>(std::string_view);
template Scene<double> build_scene<double>(std::string_view);

}  // namespace vbd::app
