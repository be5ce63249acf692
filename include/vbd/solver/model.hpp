/// \file
/// The model: everything about a scene that does not change during a step (rest data).
///
/// Vertices with masses and constraints, one block of force elements per element type in
/// use (elements + vertex → (element, local index) incidence in CSR form), static planes, and
/// the vertex coloring. Built with the add_* calls, then finalize(); a Solver then holds the
/// per-instance state. A Model can be shared (read only) by several solvers.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "vbd/core/error.hpp"
#include "vbd/core/types.hpp"
#include "vbd/energy/concept.hpp"
#include "vbd/energy/dihedral_bending.hpp"
#include "vbd/energy/material.hpp"
#include "vbd/energy/neo_hookean_membrane.hpp"
#include "vbd/energy/neo_hookean_tet.hpp"
#include "vbd/energy/spring.hpp"
#include "vbd/energy/stvk_membrane.hpp"
#include "vbd/energy/stvk_tet.hpp"
#include "vbd/energy/traits.hpp"
#include "vbd/math/small_matrix.hpp"
#include "vbd/mesh/mesh.hpp"
#include "vbd/solver/coloring.hpp"
#include "vbd/solver/plane.hpp"
#include "vbd/solver/vertex_kernel.hpp"
#include "vbd/solver/vertex_types.hpp"

namespace vbd {

/// The built-in element types: the default list of Model and Solver. A type of your own goes
/// into a list of your own instead (docs/extending.md); no edit of the library is needed.
template <typename Real>
using ElementTypes = std::tuple<Spring<Real>, StVKTet<Real>, StableNeoHookeanTet<Real>,
                                StVKMembrane<Real>, NeoHookeanMembrane<Real>,
                                DihedralBending<Real>>;

/// The elements of one type and their vertex → (element, local index) incidence: the
/// entries of vertex v are entries[first[v] .. last[v]). Ranges (rather than one offsets
/// array) let topology changes remove entries and append vertices in place.
template <typename E>
struct ElementBlock {
  using Type = E;  ///< the element type
  /// The elements, in the order added (tearing swap-removes torn ones).
  std::vector<typename E::Element> elements;
  /// Vertex v's range [first[v], last[v]) in `entries`.
  std::vector<Index> first, last;  ///< #vertices each (after finalize)
  /// The incidence entries, vertex by vertex (slots outside every range are unused).
  std::vector<Incidence> entries;
  /// Largest principal stretch each element survives (tearing); empty: none tears.
  std::vector<typename E::Real> tear_stretch;
  /// Vertex-centric copies of the rest data (finalize), one record per incidence, stored in
  /// the order the sweep visits the vertices (color by color, ascending within a color):
  /// vertex v's records are local[local_range[v].begin .. local_range[v].end). Empty when the type
  /// has no such form: the sweep then reads `elements`. Built by finalize() (edit elements
  /// before it) and rebuilt after tearing.
  std::vector<typename detail::LocalRecordOf<E>::type> local;
  /// Per vertex (#vertices): its records' range in `local`.
  std::vector<IndexRange> local_range;
  /// k_d of each record's element, aligned with `local`; empty when no element of the block is
  /// damped, so that the sweep runs the undamped record loops (records/RecordDamping). When
  /// every element of the block has the same k_d (one material: the usual case) it holds that
  /// value once per record of the vertex with the most records instead, and
  /// `local_k_d_uniform` is set: every vertex reads its k_d from the start of the array.
  std::vector<typename E::Real> local_k_d;
  /// Whether `local_k_d` holds the block's one k_d (see there) rather than one per record.
  bool local_k_d_uniform = false;
  /// Whether the block has no element.
  bool empty() const { return elements.empty(); }
  /// Vertex v's incidence entries (after finalize); valid until the block changes.
  std::span<const Incidence> incident(Index v) const {
    return {entries.data() + first[v], std::size_t(last[v] - first[v])};
  }
  /// The plain view the vertex kernel reads (vertex_kernel.hpp); valid until the block changes.
  kernel::BlockView<E> view() const {
    kernel::BlockView<E> b;
    b.elements = elements.data();
    b.num_elements = Index(elements.size());
    b.first = first.data();
    b.last = last.data();
    b.entries = entries.data();
    if constexpr (HasVertexLocal<E>) {
      if (!local.empty()) {
        b.local = local.data();
        b.local_range = local_range.data();
        b.local_k_d = local_k_d.empty() ? nullptr : local_k_d.data();
        b.local_k_d_uniform = local_k_d_uniform;
      }
    }
    return b;
  }
};

namespace detail {
template <typename Tuple>
struct BlocksOf;
template <typename... E>
struct BlocksOf<std::tuple<E...>> {
  using type = std::tuple<ElementBlock<E>...>;
};
template <typename E, typename Tuple>
struct TupleHas;
template <typename E, typename... T>
struct TupleHas<E, std::tuple<T...>> {
  static constexpr bool value = (std::is_same_v<E, T> || ...);
};
template <typename Tuple>
struct AnyTears;
template <typename... E>
struct AnyTears<std::tuple<E...>> {
  static constexpr bool value = ((tear_role<E>() == TearRole::triangle) || ...);
};
template <typename Real, typename Tuple>
struct SystemViewOf;
template <typename Real, typename... E>
struct SystemViewOf<Real, std::tuple<E...>> {
  using type = kernel::SystemView<Real, E...>;
};
}  // namespace detail

/// Scripted rigid motion of a group of fixed vertices (docs/method.md §4, animated pins):
///   x(t) = pivot + t·linear_velocity + R(axis, t·angular_velocity) (X − pivot)
/// with X the vertex's rest position and R the rotation about the unit `axis` (Rodrigues).
struct RigidMotion {
  /// Center of the rotation at t = 0 (it moves with linear_velocity), m.
  Vec3d pivot{};
  /// Velocity of the translation, m/s.
  Vec3d linear_velocity{};
  /// Rotation axis, any length > 0 (normalized here); +y by default.
  Vec3d axis{{0.0, 1.0, 0.0}};
  double angular_velocity = 0.0;  ///< rad/s
  /// x(t) of the vertex with rest position X at time t (s), by the formula above.
  Vec3d at(const Vec3d& X, double t) const {
    const double n = norm(axis);
    const Vec3d k = n > 0 ? (1.0 / n) * axis : Vec3d{{0.0, 1.0, 0.0}};
    const Vec3d r = X - pivot;
    const double th = angular_velocity * t, c = std::cos(th), s = std::sin(th);
    const Vec3d rot = c * r + s * cross(k, r) + ((1.0 - c) * dot(k, r)) * k;
    return pivot + t * linear_velocity + rot;
  }
};

/// Fixed vertices driven together by a scripted motion (Model::add_kinematic_group).
struct KinematicGroup {
  std::vector<Index> vertices;  ///< model vertex indices
  RigidMotion motion;           ///< applied to their rest positions
};

/// What Model's add_vertices, add_tet_mesh, add_spring_mesh and add_cloth return: the body
/// they made. `body` indexes Model::bodies() and selects the body in the per-body calls
/// (Solver::energy, momentum, bounds and set_body_drag; body_surface); its vertices are
/// [first_vertex, first_vertex + num_vertices) in model numbering, where pins and targets
/// name them.
struct BodyHandle {
  Index body = -1;         ///< index in Model::bodies()
  Index first_vertex = 0;  ///< the body's first vertex
  Index num_vertices = 0;  ///< its vertex count as added
  /// Model index of the mesh's vertex k (0 <= k < num_vertices).
  Index vertex(Index k) const { return first_vertex + k; }
};

/// ElementsT: the element types of the model, a std::tuple of energies (energy/concept.hpp);
/// ElementTypes<Real> (the built-in six) by default. A list with a user-defined type gets that
/// type's elements through add_elements<E>() and the same solver (docs/extending.md).
template <typename RealT, typename ElementsT = ElementTypes<RealT>>
class Model {
 public:
  using Real = RealT;                                        ///< scalar type (float or double)
  using Elements = ElementsT;                                ///< the element types (std::tuple)
  using Vec3 = Vec3T<Real>;                                  ///< 3-vector of Real
  using Mat3 = Mat3T<Real>;                                  ///< 3×3 matrix of Real
  using Blocks = typename detail::BlocksOf<Elements>::type;  ///< an ElementBlock per type
  /// What the vertex kernel reads of a model of these element types and a state.
  using SystemView = typename detail::SystemViewOf<Real, Elements>::type;
  /// Whether E is one of the model's element types.
  template <typename E>
  static constexpr bool has_type = detail::TupleHas<E, Elements>::value;
  /// Tearing (tear()) tears the elements of the types whose TEAR trait is triangle (the
  /// membranes) and edits those whose TEAR is hinge (energy/traits.hpp): a list without a
  /// triangle type never tears.
  static constexpr bool can_tear = detail::AnyTears<Elements>::value;

  // ---- building -----------------------------------------------------------------------
  /// Appends vertices at rest positions X with masses (kg, >= 0) as a new body named `name`
  /// (see bodies()). Returns the body (its first vertex is the first of X).
  BodyHandle add_vertices(std::span<const Vec3d> X, std::span<const double> mass,
                          const std::string& name = "vertices");

  /// Appends a tet mesh's vertices and elements; masses lumped from density (¼ of each
  /// tet's mass per vertex). Returns the body (BodyHandle).
  BodyHandle add_tet_mesh(const TetMesh& mesh, const SolidMaterial& material,
                          const std::string& name = "tet mesh");

  /// Appends springs between existing vertices (model indices); rest lengths from the rest
  /// positions. k in N/m, k_d the Rayleigh damping in seconds.
  void add_springs(std::span<const std::array<Index, 2>> edges, double k, double k_d = 0.0,
                   const std::string& name = "springs");

  /// Appends a spring mesh: vertices of mass `vertex_mass` each and its springs. Returns the
  /// body (BodyHandle).
  BodyHandle add_spring_mesh(const SpringMesh& mesh, double vertex_mass, double k,
                             double k_d = 0.0, const std::string& name = "spring mesh");

  /// Appends a cloth: vertices (masses lumped from the areal density, ⅓ of each triangle's
  /// mass per vertex), one membrane element per triangle (plane-stress Lamé parameters times
  /// the thickness), and one dihedral bending element per interior edge (rest angle from the
  /// rest shape unless material.flat_rest). Returns the body (BodyHandle).
  BodyHandle add_cloth(const TriMesh& mesh, const ClothMaterial& material,
                       const std::string& name = "cloth");

  /// Appends bending hinges between existing vertices (model indices, {v0, v1, v2, v3} as in
  /// DihedralBending) with a stiffness k (N·m) and rest angle (rad) per hinge. Hinges with
  /// k = 0 are validated and dropped (no energy, no work).
  void add_bending_hinges(std::span<const std::array<Index, 4>> hinges,
                          std::span<const double> k, std::span<const double> rest_angle,
                          double k_d = 0.0, const std::string& name = "hinges");

  /// Appends elements of type E, one of the model's element types (a user-defined one, say:
  /// docs/extending.md). Each element's vertices must exist and be distinct; when E has
  /// `static const char* check(const Element&)`, a non-null answer names what is wrong with
  /// the element's parameters and is reported with the element's index.
  template <typename E>
  void add_elements(std::span<const typename E::Element> elements, const std::string& name = E::NAME);

  /// Pins vertex v at its rest position (a Solver may give it another target).
  void fix_vertex(Index v);
  /// Fixes the vertices and drives them by `motion` from their rest positions at t = 0.
  /// Returns the group's index.
  Index add_kinematic_group(std::span<const Index> vertices, const RigidMotion& motion);
  /// Constrains vertex v to move along `direction` only (any length > 0; docs/method.md §4).
  void constrain_to_line(Index v, const Vec3d& direction);
  /// Constrains vertex v to move orthogonally to `normal` only (any length > 0).
  void constrain_to_plane(Index v, const Vec3d& normal);

  /// Static half space; see Plane. Returns its index.
  Index add_plane(const Vec3d& point, const Vec3d& normal, double k_c = 1e6, double mu_c = 0.0,
                  double eps_v = 1e-3);
  /// Axis-aligned world box [lo, hi]: six inward-facing planes, per axis a the one through lo
  /// (normal +e_a) then the one through hi (normal −e_a). Returns the index of the first
  /// (planes(); Solver::set_world_box moves the box).
  Index add_world_box(const Vec3d& lo, const Vec3d& hi, double k_c = 1e6, double mu_c = 0.0,
                      double eps_v = 1e-3);

  /// Builds the incidence and the coloring. Must be called after the last add_*.
  void finalize(const ColoringSettings& coloring = {});

  // ---- reading ------------------------------------------------------------------------
  /// Number of vertices (all bodies).
  Index num_vertices() const { return Index(m_X.size()); }
  /// The bodies: one per add_vertices, add_tet_mesh, add_spring_mesh or add_cloth call, in
  /// that order (the Index those return is its first vertex). A body's vertices are
  /// [first_vertex, first_vertex + num_vertices) as added, plus the vertices tearing splits
  /// off it later (appended at the end of the model: body_of_vertex() names their body).
  struct Body {
    std::string name;        ///< the name given to the add_* call
    Index first_vertex = 0;  ///< its first vertex
    Index num_vertices = 0;  ///< vertices as added (split-off ones not counted)
    /// The material the add_* call was given: none for add_vertices, a SolidMaterial for
    /// add_tet_mesh, a ClothMaterial for add_cloth, a SpringMeshMaterial for add_spring_mesh.
    /// Its surface: body_surface() (solver.hpp).
    std::variant<std::monostate, SolidMaterial, ClothMaterial, SpringMeshMaterial> material;
    /// The material if the body is a tet mesh, else null.
    const SolidMaterial* solid() const { return std::get_if<SolidMaterial>(&material); }
    /// The material if the body is a cloth, else null.
    const ClothMaterial* cloth() const { return std::get_if<ClothMaterial>(&material); }
    /// The parameters if the body is a spring mesh, else null.
    const SpringMeshMaterial* spring_mesh() const { return std::get_if<SpringMeshMaterial>(&material); }
  };
  /// Number of bodies.
  Index num_bodies() const { return Index(m_bodies.size()); }
  /// The bodies, in the order added (a body's index is its position here).
  const std::vector<Body>& bodies() const { return m_bodies; }
  /// The body of every vertex (#num_vertices).
  const std::vector<Index>& body_of_vertex() const { return m_vertex_body; }
  /// Rest positions X (#num_vertices), m.
  const std::vector<Vec3>& rest_positions() const { return m_X; }
  /// Vertex masses (#num_vertices), kg, >= 0.
  const std::vector<Real>& masses() const { return m_mass; }
  /// The constraint of every vertex as built (a Solver starts from these).
  const std::vector<VertexConstraint>& constraints() const { return m_constraint; }
  /// Unit direction / normal of each line / plane constrained vertex (#num_vertices; zero for
  /// a vertex never constrained so).
  const std::vector<Vec3>& constraint_axes() const { return m_axis; }
  /// The half spaces (add_plane, add_world_box), in the order added.
  const std::vector<Plane<Real>>& planes() const { return m_planes; }
  /// The kinematic groups, by the index add_kinematic_group returned.
  const std::vector<KinematicGroup>& kinematic_groups() const { return m_groups; }
  /// One ElementBlock per element type, in Elements order.
  const Blocks& blocks() const { return m_blocks; }
  /// The vertex kernel's views of every block, in ElementTypes order (valid until the model
  /// changes).
  decltype(SystemView::blocks) block_views() const {
    decltype(SystemView::blocks) out;
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      ((kernel::get<int(I)>(out) = std::get<I>(m_blocks).view()), ...);
    }(std::make_index_sequence<std::tuple_size_v<Blocks>>{});
    return out;
  }
  /// The blocks, to edit element data in place before finalize(). Throws InvalidInput after
  /// it: the vertex-centric records copy element data (local, local_k_d), so edit a finalized
  /// model through edit_blocks, which rebuilds them.
  Blocks& blocks() {
    if (m_finalized)
      throw InvalidInput("Model::blocks(): the model is finalized, and an edit through it would "
                         "leave the vertex records (local, local_k_d) stale; use edit_blocks(f)");
    return m_blocks;
  }
  /// Calls f(blocks) to edit element data in place (material, k_d, rest shape), then rebuilds
  /// the vertex-centric records of a finalized model. f must keep each element's vertices (the
  /// incidence and the coloring are not rebuilt). Solvers built on the model before the edit
  /// keep what they derived from it (max_lame_ratio): edit before building them.
  template <typename F>
  void edit_blocks(F&& f) {
    f(m_blocks);
    if (m_finalized) std::apply([&](auto&... block) { (build_local(block), ...); }, m_blocks);
  }
  /// Drops the vertex-centric records of every block (until the next edit_blocks or tear): the
  /// kernel then reads the elements through the incidence, the path the records are checked
  /// against (docs/method.md §9, "The vertex kernel").
  void clear_vertex_records() {
    std::apply([](auto&... block) { ((block.local.clear(), block.local_k_d.clear()), ...); },
               m_blocks);
  }
  /// The block of element type E (one of Elements).
  template <typename E>
  const ElementBlock<E>& block() const { return std::get<ElementBlock<E>>(m_blocks); }
  /// The vertex graph the coloring was built on (finalize), kept up to date by tear().
  const Graph& vertex_graph() const { return m_graph; }
  /// The vertex graph of the current elements.
  Graph build_vertex_graph() const;
  /// The vertex coloring (finalize); split vertices inherit their original's color.
  const Coloring& coloring() const { return m_coloring; }
  /// Whether finalize() was called (no add_* after it; a Solver needs it).
  bool finalized() const { return m_finalized; }
  /// Number of elements of all types.
  std::size_t num_elements() const;

  /// Elastic energy of all elements at positions x (#V).
  Real elastic_energy(std::span<const Vec3> x) const;

  // ---- topology changes (tearing, docs/method.md §8) ---------------------------------------------
  /// True when some element of a type whose TEAR trait is triangle (energy/traits.hpp: the
  /// membranes) has a tear threshold (ElementBlock::tear_stretch > 0).
  bool has_tearing() const;
  /// What one tear() call changed.
  struct TearResult {
    Index torn_elements = 0;   ///< triangles (TEAR = triangle: membranes) removed
    Index removed_hinges = 0;  ///< hinges (TEAR = hinge: bending) that lost a triangle
    Index new_vertices = 0;    ///< duplicates created by vertex splits
  };
  /// Removes every triangle (TEAR = triangle, energy/traits.hpp) whose largest principal
  /// stretch at positions x exceeds its threshold, the hinges (TEAR = hinge) that used it,
  /// and splits each vertex whose remaining triangles form several edge-connected fans:
  /// every fan but the first moves to a new vertex appended at the end, which inherits the
  /// original's color (no recoloring: its neighbours are a subset of the original's), rest
  /// position, constraint and kinematic group, and the fan's share of its mass (by rest area:
  /// mass is conserved). Elements of the other types (springs, tets: TEAR none) stay on the
  /// original. Incidence is edited in place. x is read only before the first
  /// on_split call (the caller may grow it there). on_split(original, duplicate)
  /// is called for each new vertex so owners of per-vertex state can grow it.
  template <typename OnSplit>
  TearResult tear(std::span<const Vec3> x, OnSplit&& on_split);

 private:
  void require_not_finalized(const char* what) const;
  template <typename B>
  void build_local(B& block) const;
  template <typename B>
  static void remove_element(B& block, Index idx);
  template <typename B>
  static void move_entry(B& block, Index from, Index to, Index element);
  Index duplicate_vertex(Index v, double mass_share);
  void check_vertex(Index v, const char* what) const;
  static void check_spring_parameters(double k, double k_d, const std::string& name) {
    if (!std::isfinite(k) || k <= 0)
      throw InvalidInput(name + ": stiffness k = " + std::to_string(k) +
                         ", expected a finite value > 0");
    if (!std::isfinite(k_d) || k_d < 0)
      throw InvalidInput(name + ": damping k_d = " + std::to_string(k_d) +
                         ", expected a finite value >= 0");
  }

  std::vector<Vec3> m_X;
  std::vector<Real> m_mass;
  std::vector<Index> m_vertex_body;
  std::vector<Body> m_bodies;
  std::vector<VertexConstraint> m_constraint;
  std::vector<Vec3> m_axis;
  std::vector<Plane<Real>> m_planes;
  std::vector<KinematicGroup> m_groups;
  Blocks m_blocks;
  Graph m_graph;
  Coloring m_coloring;
  bool m_finalized = false;
};

// ---- implementation ---------------------------------------------------------------------

template <typename Real, typename Elements>
void Model<Real, Elements>::require_not_finalized(const char* what) const {
  if (m_finalized)
    throw InvalidInput(std::string(what) + ": the model is finalized; add everything first");
}

template <typename Real, typename Elements>
void Model<Real, Elements>::check_vertex(Index v, const char* what) const {
  if (v < 0 || v >= num_vertices())
    throw InvalidInput(std::string(what) + ": vertex index " + std::to_string(v) +
                       " out of range [0, " + std::to_string(num_vertices()) + ")");
}

template <typename Real, typename Elements>
template <typename E>
void Model<Real, Elements>::add_elements(std::span<const typename E::Element> elements,
                                         const std::string& name) {
  static_assert(has_type<E>, "add_elements<E>: E is not one of the model's element types");
  require_not_finalized("add_elements");
  for (std::size_t k = 0; k < elements.size(); ++k) {
    const auto& e = elements[k];
    const std::string what = name + " element " + std::to_string(k);
    for (int a = 0; a < E::VERTICES; ++a) {
      check_vertex(e.v[a], what.c_str());
      for (int b = 0; b < a; ++b)
        if (e.v[a] == e.v[b])
          throw InvalidInput(what + ": vertex " + std::to_string(e.v[a]) +
                             " appears twice, expected " + std::to_string(E::VERTICES) +
                             " distinct vertices");
    }
    if constexpr (requires { E::check(e); }) {
      if (const char* problem = E::check(e)) throw InvalidInput(what + ": " + problem);
    }
  }
  auto& block = std::get<ElementBlock<E>>(m_blocks);
  block.elements.insert(block.elements.end(), elements.begin(), elements.end());
  // Thresholds stay one per element: the new ones never tear (edit tear_stretch through
  // blocks() before finalize to give them one).
  if (!block.tear_stretch.empty()) block.tear_stretch.resize(block.elements.size(), Real(0));
}

template <typename Real, typename Elements>
BodyHandle Model<Real, Elements>::add_vertices(std::span<const Vec3d> X, std::span<const double> mass,
                                          const std::string& name) {
  require_not_finalized("add_vertices");
  if (X.size() != mass.size())
    throw InvalidInput("add_vertices: " + std::to_string(X.size()) + " positions but " +
                       std::to_string(mass.size()) + " masses");
  const Index first = num_vertices();
  // Every vertex is checked before any is added: a refused call leaves the model as it was.
  for (std::size_t k = 0; k < X.size(); ++k) {
    if (!all_finite(X[k]))
      throw InvalidInput("add_vertices: vertex " + std::to_string(k) +
                         ": non-finite rest position");
    if (!std::isfinite(mass[k]) || mass[k] < 0)
      throw InvalidInput("add_vertices: vertex " + std::to_string(k) + ": mass " +
                         std::to_string(mass[k]) + ", expected a finite value >= 0");
    if (!all_finite(cast<Real>(X[k])) || !std::isfinite(Real(mass[k])))
      throw InvalidInput("add_vertices: vertex " + std::to_string(k) +
                         ": rest position or mass out of the range of the model's scalar type (" +
                         (sizeof(Real) == 4 ? "float" : "double") + ")");
  }
  for (std::size_t k = 0; k < X.size(); ++k) {
    m_X.push_back(cast<Real>(X[k]));
    m_mass.push_back(Real(mass[k]));
    m_constraint.push_back(VertexConstraint::free);
    m_axis.push_back(Vec3::zero());
  }
  const BodyHandle handle{num_bodies(), first, Index(X.size())};
  m_vertex_body.resize(m_X.size(), handle.body);
  m_bodies.push_back(Body{name, first, Index(X.size()), {}});
  return handle;
}

template <typename Real, typename Elements>
BodyHandle Model<Real, Elements>::add_tet_mesh(const TetMesh& mesh, const SolidMaterial& material,
                                const std::string& name) {
  require_not_finalized("add_tet_mesh");
  validate(mesh, name);
  validate(material, name + ": material");
  const Lame lame = lame_from_young_poisson(material.youngs_modulus, material.poisson_ratio);
  if (!std::isfinite(Real(lame.mu)) || !std::isfinite(Real(lame.lambda)))
    throw InvalidInput(name + ": material: Lame parameters mu = " + std::to_string(lame.mu) +
                       ", lambda = " + std::to_string(lame.lambda) +
                       " overflow the model's scalar type (" +
                       (sizeof(Real) == 4 ? "float" : "double") + ")");
  std::vector<double> mass(mesh.X.size(), 0.0);
  struct Rest {
    Mat3d Dm_inv;
    double volume;
  };
  std::vector<Rest> rest(mesh.tets.size());
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const auto& tet = mesh.tets[t];
    Mat3d Dm{};
    for (int k = 0; k < 3; ++k) Dm.set_col(k, mesh.X[tet[k + 1]] - mesh.X[tet[0]]);
    const double det = determinant(Dm);
    rest[t] = {inverse(Dm, det), det / 6.0};
    for (int k = 0; k < 4; ++k) mass[tet[k]] += material.density * rest[t].volume / 4.0;
  }
  const BodyHandle body = add_vertices(mesh.X, mass, name);
  const Index first = body.first_vertex;
  m_bodies.back().material = material;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const auto& tet = mesh.tets[t];
    if (material.model == SolidModel::stable_neo_hookean) {
      using E = StableNeoHookeanTet<Real>;
      typename E::Element e{};
      for (int k = 0; k < 4; ++k) e.v[k] = first + tet[k];
      e.Dm_inv = cast<Real>(rest[t].Dm_inv);
      e.volume = Real(rest[t].volume);
      E::set_material(e, Real(lame.mu), Real(lame.lambda));
      e.k_d = Real(material.damping);
      std::get<ElementBlock<E>>(m_blocks).elements.push_back(e);
    } else {
      using E = StVKTet<Real>;
      typename E::Element e{};
      for (int k = 0; k < 4; ++k) e.v[k] = first + tet[k];
      e.Dm_inv = cast<Real>(rest[t].Dm_inv);
      e.volume = Real(rest[t].volume);
      e.mu = Real(lame.mu);
      e.lambda = Real(lame.lambda);
      e.k_d = Real(material.damping);
      std::get<ElementBlock<E>>(m_blocks).elements.push_back(e);
    }
  }
  return body;
}

template <typename Real, typename Elements>
void Model<Real, Elements>::add_springs(std::span<const std::array<Index, 2>> edges, double k, double k_d,
                              const std::string& name) {
  require_not_finalized("add_springs");
  check_spring_parameters(k, k_d, name);
  auto& block = std::get<ElementBlock<Spring<Real>>>(m_blocks);
  for (std::size_t s = 0; s < edges.size(); ++s) {
    const auto [a, b] = edges[s];
    const std::string what = name + ": spring " + std::to_string(s);
    if (a < 0 || a >= num_vertices() || b < 0 || b >= num_vertices())
      throw InvalidInput(what + ": vertex index " + std::to_string(a < 0 || a >= num_vertices() ? a : b) +
                         " out of range [0, " + std::to_string(num_vertices()) + ")");
    if (a == b) throw InvalidInput(what + ": vertex " + std::to_string(a) + " repeated");
    const Real L = norm(m_X[a] - m_X[b]);
    if (!(L > Real(0)))
      throw InvalidInput(what + ": zero rest length (degenerate spring)");
    block.elements.push_back({{a, b}, L, Real(k), Real(k_d)});
  }
}

template <typename Real, typename Elements>
BodyHandle Model<Real, Elements>::add_spring_mesh(const SpringMesh& mesh, double vertex_mass, double k,
                                   double k_d, const std::string& name) {
  require_not_finalized("add_spring_mesh");
  validate(mesh, name);
  std::vector<double> mass(mesh.X.size(), vertex_mass);
  // The springs' parameters are checked before the body is added: a refused call adds nothing.
  check_spring_parameters(k, k_d, name);
  const BodyHandle body = add_vertices(mesh.X, mass, name);
  const Index first = body.first_vertex;
  m_bodies.back().material = SpringMeshMaterial{vertex_mass, k, k_d};
  std::vector<std::array<Index, 2>> edges(mesh.edges.size());
  for (std::size_t s = 0; s < edges.size(); ++s)
    edges[s] = {first + mesh.edges[s][0], first + mesh.edges[s][1]};
  add_springs(edges, k, k_d, name);
  return body;
}

template <typename Real, typename Elements>
BodyHandle Model<Real, Elements>::add_cloth(const TriMesh& mesh, const ClothMaterial& material,
                             const std::string& name) {
  require_not_finalized("add_cloth");
  validate(mesh, name);
  validate(material, name + ": material");
  std::vector<double> mass(mesh.X.size(), 0.0);
  for (const auto& t : mesh.tris) {
    const double area = 0.5 * norm(cross(mesh.X[t[1]] - mesh.X[t[0]], mesh.X[t[2]] - mesh.X[t[0]]));
    for (int k = 0; k < 3; ++k) mass[t[k]] += material.areal_density * area / 3.0;
  }
  const BodyHandle body = add_vertices(mesh.X, mass, name);
  const Index first = body.first_vertex;
  m_bodies.back().material = material;
  const Lame lame = lame_plane_stress(material.youngs_modulus, material.poisson_ratio);
  const double mu = lame.mu * material.thickness, lambda = lame.lambda * material.thickness;
  auto add_membranes = [&](auto& block) {
    using E = typename std::remove_reference_t<decltype(block)>::Type;
    // One threshold per element: elements added before (add_elements) never tear.
    block.tear_stretch.resize(block.elements.size(), Real(0));
    for (const auto& t : mesh.tris) {
      block.elements.push_back(E::make_element(mesh.X[t[0]], mesh.X[t[1]], mesh.X[t[2]],
                                               first + t[0], first + t[1], first + t[2], mu,
                                               lambda, material.damping));
      block.tear_stretch.push_back(Real(material.tear_stretch));
    }
  };
  if (material.model == MembraneModel::stvk)
    add_membranes(std::get<ElementBlock<StVKMembrane<Real>>>(m_blocks));
  else
    add_membranes(std::get<ElementBlock<NeoHookeanMembrane<Real>>>(m_blocks));
  const double k = bending_stiffness_of(material);
  if (k > 0) {
    auto& block = std::get<ElementBlock<DihedralBending<Real>>>(m_blocks);
    for (const auto& h : interior_hinges(mesh)) {
      const Vec3d &X0 = mesh.X[h[0]], &X1 = mesh.X[h[1]], &X2 = mesh.X[h[2]], &X3 = mesh.X[h[3]];
      const double theta0 =
          material.flat_rest ? 0.0 : DihedralBending<Real>::rest_dihedral_angle(X0, X1, X2, X3);
      block.elements.push_back(DihedralBending<Real>::make_element(
          X0, X1, X2, X3, first + h[0], first + h[1], first + h[2], first + h[3], k, theta0,
          material.damping));
    }
  }
  return body;
}

template <typename Real, typename Elements>
void Model<Real, Elements>::add_bending_hinges(std::span<const std::array<Index, 4>> hinges,
                                     std::span<const double> k,
                                     std::span<const double> rest_angle, double k_d,
                                     const std::string& name) {
  require_not_finalized("add_bending_hinges");
  if (k.size() != hinges.size() || rest_angle.size() != hinges.size())
    throw InvalidInput(name + ": " + std::to_string(hinges.size()) + " hinges but " +
                       std::to_string(k.size()) + " stiffnesses and " +
                       std::to_string(rest_angle.size()) + " rest angles");
  if (!std::isfinite(k_d) || k_d < 0)
    throw InvalidInput(name + ": damping k_d = " + std::to_string(k_d) + ", expected >= 0");
  auto& block = std::get<ElementBlock<DihedralBending<Real>>>(m_blocks);
  for (std::size_t h = 0; h < hinges.size(); ++h) {
    const std::string what = name + ": hinge " + std::to_string(h);
    for (int a = 0; a < 4; ++a) {
      check_vertex(hinges[h][a], what.c_str());
      for (int b = 0; b < a; ++b)
        if (hinges[h][a] == hinges[h][b])
          throw InvalidInput(what + ": vertex " + std::to_string(hinges[h][a]) + " repeated");
    }
    if (!std::isfinite(k[h]) || k[h] < 0)
      throw InvalidInput(what + ": stiffness " + std::to_string(k[h]) + ", expected >= 0");
    if (!std::isfinite(rest_angle[h]) || std::abs(rest_angle[h]) > 3.14159265358979323846)
      throw InvalidInput(what + ": rest angle " + std::to_string(rest_angle[h]) +
                         ", expected a value in [-pi, pi]");
    // k = 0 carries no energy: dropped, it costs neither a sweep nor a coloring edge.
    if (k[h] == 0) continue;
    const auto& q = hinges[h];
    block.elements.push_back(DihedralBending<Real>::make_element(
        cast<double>(m_X[q[0]]), cast<double>(m_X[q[1]]), cast<double>(m_X[q[2]]),
        cast<double>(m_X[q[3]]), q[0], q[1], q[2], q[3], k[h], rest_angle[h], k_d));
  }
}

template <typename Real, typename Elements>
void Model<Real, Elements>::fix_vertex(Index v) {
  require_not_finalized("fix_vertex (at run time use Solver::fix_vertex)");
  check_vertex(v, "fix_vertex");
  m_constraint[v] = VertexConstraint::fixed;
}

template <typename Real, typename Elements>
Index Model<Real, Elements>::add_kinematic_group(std::span<const Index> vertices, const RigidMotion& motion) {
  require_not_finalized("add_kinematic_group");
  const std::string what = "kinematic group " + std::to_string(m_groups.size());
  if (!all_finite(motion.pivot) || !all_finite(motion.linear_velocity) ||
      !all_finite(motion.axis) || !std::isfinite(motion.angular_velocity))
    throw InvalidInput(what + ": non-finite motion parameter");
  if (motion.angular_velocity != 0.0 && !(norm(motion.axis) > 0))
    throw InvalidInput(what + ": rotation axis must be non-zero");
  for (Index v : vertices) {
    check_vertex(v, what.c_str());
    m_constraint[v] = VertexConstraint::fixed;
  }
  m_groups.push_back({std::vector<Index>(vertices.begin(), vertices.end()), motion});
  return Index(m_groups.size() - 1);
}

template <typename Real, typename Elements>
void Model<Real, Elements>::constrain_to_line(Index v, const Vec3d& direction) {
  require_not_finalized("constrain_to_line (at run time use Solver::constrain_to_line)");
  check_vertex(v, "constrain_to_line");
  const double n = norm(direction);
  if (!(n > 0) || !std::isfinite(n))
    throw InvalidInput("constrain_to_line: vertex " + std::to_string(v) +
                       ": direction must be finite and non-zero");
  m_constraint[v] = VertexConstraint::line;
  m_axis[v] = cast<Real>((1.0 / n) * direction);
}

template <typename Real, typename Elements>
void Model<Real, Elements>::constrain_to_plane(Index v, const Vec3d& normal) {
  require_not_finalized("constrain_to_plane (at run time use Solver::constrain_to_plane)");
  check_vertex(v, "constrain_to_plane");
  const double n = norm(normal);
  if (!(n > 0) || !std::isfinite(n))
    throw InvalidInput("constrain_to_plane: vertex " + std::to_string(v) +
                       ": normal must be finite and non-zero");
  m_constraint[v] = VertexConstraint::plane;
  m_axis[v] = cast<Real>((1.0 / n) * normal);
}

template <typename Real, typename Elements>
Index Model<Real, Elements>::add_plane(const Vec3d& point, const Vec3d& normal, double k_c, double mu_c,
                             double eps_v) {
  require_not_finalized("add_plane");
  const double n = norm(normal);
  const std::string what = "plane " + std::to_string(m_planes.size());
  if (!all_finite(point)) throw InvalidInput(what + ": non-finite point");
  if (!(n > 0) || !std::isfinite(n)) throw InvalidInput(what + ": normal must be finite and non-zero");
  if (!std::isfinite(k_c) || k_c <= 0)
    throw InvalidInput(what + ": k_c = " + std::to_string(k_c) + ", expected a finite value > 0");
  if (!std::isfinite(mu_c) || mu_c < 0)
    throw InvalidInput(what + ": mu_c = " + std::to_string(mu_c) + ", expected a finite value >= 0");
  if (!std::isfinite(eps_v) || eps_v <= 0)
    throw InvalidInput(what + ": eps_v = " + std::to_string(eps_v) + ", expected a finite value > 0");
  m_planes.push_back({cast<Real>(point), cast<Real>((1.0 / n) * normal), Real(k_c), Real(mu_c),
                      Real(eps_v)});
  return Index(m_planes.size() - 1);
}

template <typename Real, typename Elements>
Index Model<Real, Elements>::add_world_box(const Vec3d& lo, const Vec3d& hi, double k_c, double mu_c,
                                 double eps_v) {
  for (int a = 0; a < 3; ++a)
    if (!(hi[a] > lo[a])) throw InvalidInput("add_world_box: hi must exceed lo on every axis");
  const Index first = Index(m_planes.size());
  for (int a = 0; a < 3; ++a) {
    Vec3d n = Vec3d::zero();
    n[a] = 1.0;
    add_plane(lo, n, k_c, mu_c, eps_v);
    n[a] = -1.0;
    add_plane(hi, n, k_c, mu_c, eps_v);
  }
  return first;
}

template <typename Real, typename Elements>
std::size_t Model<Real, Elements>::num_elements() const {
  std::size_t n = 0;
  std::apply([&](const auto&... b) { ((n += b.elements.size()), ...); }, m_blocks);
  return n;
}

template <typename Real, typename Elements>
void Model<Real, Elements>::finalize(const ColoringSettings& coloring) {
  require_not_finalized("finalize");
  const Index nv = num_vertices();
  std::apply(
      [&](auto&... block) {
        (
            [&](auto& b) {
              using E = typename std::remove_reference_t<decltype(b)>::Type;
              if (!b.tear_stretch.empty() && b.tear_stretch.size() != b.elements.size())
                throw InvalidInput(std::string("finalize: ") + E::NAME + ": " +
                                   std::to_string(b.tear_stretch.size()) +
                                   " tear_stretch values for " +
                                   std::to_string(b.elements.size()) +
                                   " elements, expected one each (or none)");
            }(block),
            ...);
      },
      m_blocks);
  std::apply(
      [&](auto&... block) {
        (
            [&](auto& b) {
              using E = typename std::remove_reference_t<decltype(b)>::Type;
              constexpr int N = E::VERTICES;
              std::vector<Index> count(std::size_t(nv) + 1, 0);
              for (const auto& e : b.elements)
                for (int k = 0; k < N; ++k) ++count[e.v[k] + 1];
              for (Index v = 0; v < nv; ++v) count[v + 1] += count[v];
              b.first.assign(count.begin(), count.end() - 1);
              b.last = b.first;
              b.entries.resize(b.elements.size() * N);
              // The add_* calls grew the element array by doubling: give the slack back (up
              // to half of it, 5 MB of a 97K-vertex box's 38 MB in float; bench_memory).
              b.elements.shrink_to_fit();
              for (std::size_t el = 0; el < b.elements.size(); ++el)
                for (int k = 0; k < N; ++k) {
                  const Index v = b.elements[el].v[k];
                  b.entries[b.last[v]++] = {Index(el), Index(k)};
                }
            }(block),
            ...);
      },
      m_blocks);
  m_graph = build_vertex_graph();
  // A free vertex without mass and without elements has H_i = 0: no update could ever move
  // it (a tet mesh vertex that no tet uses, for instance).
  for (Index v = 0; v < nv; ++v)
    if (m_constraint[v] != VertexConstraint::fixed && !(m_mass[v] > Real(0)) &&
        m_graph.offsets[v + 1] == m_graph.offsets[v])
      throw InvalidInput("finalize: vertex " + std::to_string(v) +
                         " has no mass and no element (an unused mesh vertex?): it could never "
                         "move; remove it or fix it");
  m_coloring = color_graph(m_graph, coloring);
  std::apply([&](auto&... block) { (build_local(block), ...); }, m_blocks);
  m_finalized = true;
}

template <typename Real, typename Elements>
template <typename B>
void Model<Real, Elements>::build_local(B& b) const {
  using E = typename B::Type;
  b.local.clear();
  b.local_range.clear();
  b.local_k_d.clear();
  b.local_k_d_uniform = false;
  if constexpr (HasVertexLocal<E>) {
    if (b.elements.empty()) return;
    bool damped = false, uniform = true;
    for (const auto& e : b.elements) {
      damped = damped || e.k_d != Real(0);
      uniform = uniform && e.k_d == b.elements.front().k_d;
    }
    b.local.reserve(b.entries.size());
    if (damped && uniform) {
      // One k_d for the block: as many copies as the busiest vertex has records (the record
      // loops read k_d[k] for their k-th record), not one per record (bench_memory: 75 B per
      // vertex of a float tet box, 150 in double).
      Index most = 0;
      for (Index v = 0; v < num_vertices(); ++v) most = std::max(most, b.last[v] - b.first[v]);
      b.local_k_d.assign(std::size_t(most), b.elements.front().k_d);
      b.local_k_d.shrink_to_fit();
      b.local_k_d_uniform = true;
      damped = false;  // nothing per record below
    }
    if (damped) b.local_k_d.reserve(b.entries.size());
    b.local_range.assign(std::size_t(num_vertices()), IndexRange{0, 0});
    for (int c = 0; c < m_coloring.num_colors(); ++c)
      for (const Index v : m_coloring.group(c)) {
        const Index begin = Index(b.local.size());
        for (const Incidence inc : b.incident(v)) {
          const auto& e = b.elements[inc.element];
          b.local.push_back(E::make_local(e, int(inc.local)));
          if (damped) b.local_k_d.push_back(e.k_d);
        }
        b.local_range[v] = IndexRange{begin, Index(b.local.size())};
      }
  }
}

template <typename Real, typename Elements>
Graph Model<Real, Elements>::build_vertex_graph() const {
  GraphBuilder graph(num_vertices());
  std::vector<Index> flat;
  std::apply(
      [&](const auto&... block) {
        (
            [&](const auto& b) {
              using E = typename std::remove_cvref_t<decltype(b)>::Type;
              constexpr int N = E::VERTICES;
              flat.resize(b.elements.size() * N);
              for (std::size_t el = 0; el < b.elements.size(); ++el)
                for (int k = 0; k < N; ++k) flat[el * N + k] = b.elements[el].v[k];
              graph.add_elements(flat, N);
            }(block),
            ...);
      },
      m_blocks);
  return graph.build();
}


template <typename Real, typename Elements>
Real Model<Real, Elements>::elastic_energy(std::span<const Vec3> x) const {
  Real total = Real(0);
  std::apply(
      [&](const auto&... block) {
        (
            [&](const auto& b) {
              using E = typename std::remove_cvref_t<decltype(b)>::Type;
              Vec3 xs[E::VERTICES];
              for (const auto& e : b.elements) {
                for (int k = 0; k < E::VERTICES; ++k) xs[k] = x[e.v[k]];
                total += E::energy(e, xs);
              }
            }(block),
            ...);
      },
      m_blocks);
  return total;
}

}  // namespace vbd

// Model::tear and its helpers (topology changes) live in their own file.
#include "vbd/solver/tearing.hpp"
