/// \file
/// JSON scene files (documented key by key in docs/scene_format.md).
///
///   auto desc  = vbd::read_scene("scenes/beam_sag.json");     // parse + validate
///   auto scene = vbd::build_scene<double>(desc);               // Model, settings, contacts, ...
///   vbd::Solver<double> solver(std::move(scene.model), scene.settings);
///   solver.set_positions(scene.initial_positions); solver.set_velocities(scene.initial_velocities);
///   if (scene.contacts) solver.set_contacts(scene.contacts, scene.ccd_interval);
///
/// Reading is strict: an unknown key, a wrong type, a value out of range or non-finite is a
/// vbd::InvalidInput naming the file, line and column, the key's path (objects[2].material) and
/// what was expected. Relative mesh paths resolve against the scene file's directory; mesh
/// reader errors propagate with the mesh file's name.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vbd/contact/contact_set.hpp"
#include "vbd/energy/material.hpp"
#include "vbd/mesh/builders.hpp"
#include "vbd/mesh/mesh.hpp"
#include "vbd/solver/model.hpp"
#include "vbd/solver/settings.hpp"

namespace vbd {

// ---- the description (what the file says, validated) -------------------------------------

/// Vertices of one object: mesh-local indices and/or those whose placed rest position lies in
/// an axis-aligned box (inclusive). A selection that matches no vertex is an error at build.
struct SceneSelection {
  std::vector<Index> vertices;  ///< mesh-local; one out of range is an error at build
  std::optional<std::array<Vec3d, 2>> box;  ///< {min, max}, world coordinates
  std::string where;                        ///< "file:line:col: objects[0].pins[1]" for errors
};

/// What an object is made of: a tet solid, a cloth (triangles) or springs; its shape decides.
enum class SceneObjectKind : std::uint8_t { solid, cloth, springs };

/// The "shape" of an object: a built-in mesh or a mesh file, of the kind given per value.
enum class SceneShapeType : std::uint8_t {
  tet_box,      ///< solid: make_tet_box centred at the origin
  tet_ball,     ///< solid: make_tet_ball at the origin
  tet_file,     ///< solid: load_tet_mesh(path)
  cloth_grid,   ///< cloth: make_cloth_grid in the xz plane centred at the origin, normal +y
  surface_file, ///< cloth: load_surface_mesh(path)
  chain,        ///< springs: make_spring_chain from the origin
  tet_capsule,  ///< solid: make_tet_capsule along y at the origin
};

/// An object's rest mesh, before its transform (lengths in m). Only the fields of `type` are
/// read from the file; the others keep their defaults.
struct SceneShape {
  SceneShapeType type = SceneShapeType::tet_box;  ///< also decides the object's kind
  std::array<int, 3> cells{{1, 1, 1}};  ///< tet_box: nx ny nz; cloth_grid: nx ny; tet_ball,
                                        ///< tet_capsule: n (across)
  Vec3d size{{1.0, 1.0, 1.0}};          ///< tet_box: edge lengths; cloth_grid: size[0], size[1]
  double radius = 0.5;                  ///< tet_ball, tet_capsule
  double height = 1.0;                  ///< tet_capsule: between its hemispheres' centres
  int springs = 10;                     ///< chain
  double segment = 0.1;                 ///< chain
  Vec3d direction{{0.0, -1.0, 0.0}};    ///< chain
  std::filesystem::path path;           ///< files, resolved against the scene's directory
};

/// x_world = R_n ⋯ R_1 (scale ⊙ x) + translation
struct SceneTransform {
  Vec3d scale{{1.0, 1.0, 1.0}};  ///< per axis, each > 0 (a mirror would invert elements)
  /// A right-handed rotation about an axis through the origin.
  struct Rotation {
    Vec3d axis;      ///< unit
    double degrees;  ///< angle; positive turns counter-clockwise seen from the axis' tip
  };
  std::vector<Rotation> rotations;  ///< applied in order
  Vec3d translation{};  ///< m
  /// x_world of the mesh-local point `x`.
  Vec3d apply(const Vec3d& x) const;
};

/// Where an object's free vertices start (X: placed rest positions); pinned and animated
/// vertices always start at rest.
enum class InitialStateType : std::uint8_t {
  rest,       ///< x = X
  random,     ///< every free vertex uniform in the object's rest bounding box (seeded)
  flattened,  ///< every free vertex projected onto the plane through the centroid ⊥ axis
  scaled,     ///< x = c + scale ⊙ (X − c), c the centroid (an initial stretch or squash)
};

/// An object's "initial_state"; each field below `type` may be given only for its type.
struct SceneInitialState {
  InitialStateType type = InitialStateType::rest;  ///< rest: the fields below are unused
  std::uint64_t seed = 1;     ///< random
  int axis = 1;               ///< flattened: 0 x, 1 y, 2 z
  Vec3d scale{{1.0, 1.0, 1.0}};  ///< scaled
};

/// Vertices of an object fixed and driven by a rigid motion from their placed rest positions
/// at t = 0 (Model::add_kinematic_group).
struct SceneAnimation {
  SceneSelection select;  ///< the driven vertices
  RigidMotion motion;  ///< pivot in world coordinates
};

/// Material of a springs object: every spring has the same stiffness, every vertex the same mass.
struct SceneSprings {
  double k = 1000.0;        ///< N/m
  double k_d = 0.0;         ///< s
  double vertex_mass = 0.01;  ///< kg
};

/// One body of the scene (an entry of "objects"). Of solid, cloth and springs only the
/// material of its kind is read; the other two keep their defaults.
struct SceneObject {
  std::string name;  ///< default: its key path, "objects[2]"
  SceneObjectKind kind = SceneObjectKind::solid;  ///< set by the shape's type
  SceneShape shape;  ///< the rest mesh before the transform
  SolidMaterial solid;  ///< kind solid
  ClothMaterial cloth;  ///< kind cloth
  SceneSprings springs;  ///< kind springs
  SceneTransform transform;  ///< mesh-local to world placement of the rest mesh
  std::vector<SceneSelection> pins;  ///< vertices fixed at their placed rest positions
  std::vector<SceneAnimation> animations;  ///< vertex groups driven by rigid motions
  Vec3d velocity{};  ///< initial, m/s (free vertices)
  SceneInitialState initial_state;  ///< where the free vertices start
  /// Contact thickness τ of the body, m (key `contact_thickness`, ContactSet::set_thickness);
  /// < 0: d_hat / 2. Only mesh contacts use it.
  double thickness = -1.0;
  bool contacts = true;  ///< false (key `contacts`): the body forms no mesh contacts
  BodyDrag drag;  ///< key `drag` {rate, area}: the body's drag (Solver::set_body_drag)
  std::string where;  ///< "file:line:col: objects[0]" for errors
};

/// plane and world_box (six inward-facing planes) become penalty planes of the Model; sphere,
/// box and mesh become static triangle surfaces of the ContactSet.
enum class SceneColliderType : std::uint8_t { plane, world_box, sphere, box, mesh };

/// A static obstacle (an entry of "colliders"), in world coordinates, m (a mesh file is placed
/// by `transform`); only the fields of `type` are read from the file.
struct SceneCollider {
  SceneColliderType type = SceneColliderType::plane;  ///< decides which fields apply
  Vec3d point{};                       ///< plane
  Vec3d normal{{0.0, 1.0, 0.0}};       ///< plane (unit)
  /// world_box, box: the lower corner, m (min < max in every coordinate)
  Vec3d min{}, max{};                  ///< world_box, box
  Vec3d center{};                      ///< sphere
  double radius = 0.5;                 ///< sphere
  int subdivisions = 3;                ///< sphere: icosphere levels
  std::filesystem::path path;          ///< mesh
  SceneTransform transform;            ///< mesh
  /// plane / world_box: overrides contact.k_c (N/m) when given
  std::optional<double> k_c, mu_c;     ///< plane / world_box: override contact.k_c / mu_c
  std::string where;  ///< "file:line:col: colliders[0]" for errors
};

/// The "contact" section: penalty contact and friction (docs/method.md §5) and the CCD schedule.
struct SceneContact {
  ContactParams params;      ///< k_c, mu_c, eps_v, d_hat, self_contact, body_contact
  int ccd_interval = 1;      ///< CCD every n sweeps, 0: DCD only
  std::string d_hat_where;   ///< "file:line:col: contact.d_hat" when given, for build errors
};

/// The "output" section: where the app writes the frames.
struct SceneOutput {
  std::string directory;     ///< empty: no frame files; relative: to the working directory
  std::string format = "obj";  ///< "obj" or "ply"
};

/// A whole scene file, parsed and validated (parse_scene, read_scene); build_scene turns it
/// into a model. Lengths in m, times in s.
struct SceneDescription {
  std::string name;  ///< default: the file's stem
  std::string description;  ///< free text, may be empty
  std::filesystem::path file;  ///< the scene file (for messages)
  int frames = 120;  ///< frames to simulate, >= 1
  double fps = 60.0;  ///< frames per second, 1/s
  int substeps = 1;  ///< time steps per frame: h = 1 / (fps · substeps)
  /// Which solver runs the scene: "cpu" (vbd::Solver), "cuda" (vbd::cuda::CudaSolver on a GPU)
  /// or "omp" (the device backend on Thrust's OpenMP system); empty: not set (the program's
  /// default, cpu).
  std::string backend;
  SolverSettings solver;       ///< gravity included
  SceneContact contact;  ///< without a "contact" section: self and body contact off
  bool contact_given = false;  ///< a "contact" section is present
  std::vector<SceneObject> objects;  ///< at least one, in file order (the model's order)
  std::vector<SceneCollider> colliders;  ///< in file order, may be empty
  SceneOutput output;  ///< frame files
};

/// Parses and validates a scene document; `name` (the file name) prefixes errors and `base`
/// resolves relative mesh paths.
SceneDescription parse_scene(std::string_view json_text, std::string_view name,
                             const std::filesystem::path& base = {});
/// Reads the file and parses it (relative mesh paths against the file's directory).
SceneDescription read_scene(const std::filesystem::path& path);

// ---- size -------------------------------------------------------------------------------------

/// Caps on a whole scene (every object and collider together), so that many objects each
/// within its own cap cannot together exhaust memory. build_scene refuses a scene above them
/// before allocating its model, naming the cap.
inline constexpr std::uint64_t max_scene_vertices = 4'000'000;
inline constexpr std::uint64_t max_scene_elements = 16'000'000;  ///< tets, triangles, hinges, springs

/// Vertices and elements a scene will have, and a rough estimate of the memory its model and
/// solver take (bytes). Built-in shapes are counted exactly (elements: an upper bound); a mesh
/// file is counted from its size (at most one vertex per 8 bytes and one element per 8 bytes
/// of text), so `exact` is false when there is one.
struct SceneSize {
  std::uint64_t vertices = 0;  ///< model vertices of all objects
  std::uint64_t elements = 0;  ///< tets, cloth triangles and hinges, springs
  std::uint64_t bytes = 0;     ///< estimate_model_bytes(vertices, elements)
  bool exact = true;           ///< false: a mesh file was counted from its size
};
/// The size of the scene's objects (mesh colliders are not counted), without building it:
/// mesh files are not read, only their sizes looked up (a missing file counts as none).
SceneSize estimate_scene_size(const SceneDescription& description);
/// The rough bytes estimate for a model of this size.
std::uint64_t estimate_model_bytes(std::uint64_t vertices, std::uint64_t elements);

// ---- the built scene ------------------------------------------------------------------------

/// Where an object landed in the model, and its placed rest mesh (one of the three).
struct BuiltObject {
  std::string name;  ///< SceneObject::name
  SceneObjectKind kind;  ///< which of tets, cloth and springs holds the mesh
  Index first_vertex;  ///< the model index of its vertex 0
  Index num_vertices;  ///< its vertices are first_vertex .. first_vertex + num_vertices − 1
  TetMesh tets;  ///< kind solid (else empty)
  TriMesh cloth;  ///< kind cloth (else empty)
  SpringMesh springs;  ///< kind springs (else empty)
};

/// What build_scene makes of a description: a finalized model with its solver settings,
/// contacts, initial state and frame schedule, ready for `Solver<Real>` (see the top of this file).
template <typename Real>
struct BuiltScene {
  Model<Real> model;                            ///< finalized
  SolverSettings settings;                      ///< the file's solver settings and gravity
  std::shared_ptr<ContactSet<Real>> contacts;   ///< null: no mesh collider, no self/body contact
  int ccd_interval = 1;  ///< SceneContact::ccd_interval, for Solver::set_contacts
  int frames = 120;  ///< SceneDescription::frames
  double fps = 60.0;  ///< SceneDescription::fps, 1/s
  int substeps = 1;  ///< SceneDescription::substeps
  SceneOutput output;  ///< SceneDescription::output
  std::vector<Vec3d> initial_positions;   ///< #V (rest positions unless initial_state says)
  std::vector<Vec3d> initial_velocities;  ///< #V
  std::vector<BuiltObject> objects;  ///< one per SceneObject, in order
  std::vector<TriMesh> collider_meshes;   ///< the ContactSet's colliders, in world coordinates
  std::vector<BodyDrag> body_drag;  ///< per Model body (object i is body i): apply_body_drag
};

/// Gives `solver` (a Solver or a cuda::CudaSolver of the scene's model) the drag of each body
/// (drag[b] for body b, as BuiltScene::body_drag); zero entries leave the solver as it is.
template <typename S>
void apply_body_drag(std::span<const BodyDrag> drag, S& solver) {
  for (std::size_t b = 0; b < drag.size(); ++b)
    if (!(drag[b] == BodyDrag{})) solver.set_body_drag(Index(b), drag[b]);
}
/// The same with the objects' drag of a built scene (SceneObject::drag).
template <typename Real, typename S>
void apply_body_drag(const BuiltScene<Real>& scene, S& solver) {
  apply_body_drag(std::span<const BodyDrag>(scene.body_drag), solver);
}

/// Makes or loads each object's mesh, places it, adds it to the model with its pins and
/// animations, adds the colliders and finalizes the model; contacts are set up when there is a
/// mesh collider, self contact, or body contact between two or more objects. Refuses a scene
/// above the caps, a contact.d_hat above a quarter of the scene's extent, and contacts together
/// with tearing. Errors are InvalidInput naming the file (and the position and key path of the
/// object, collider or key at fault).
template <typename Real>
BuiltScene<Real> build_scene(const SceneDescription& description);

/// The instantiations compiled into the library.
///@{
extern template BuiltScene<float> build_scene<float>(const SceneDescription&);
extern template BuiltScene<double> build_scene<double>(const SceneDescription&);
///@}

}  // namespace vbd
