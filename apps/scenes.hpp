// Built-in scenes of the `vbd` app: procedural meshes, no files needed.
#pragma once

#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mesh_output.hpp"
#include "vbd/contact/contact_set.hpp"
#include "vbd/solver/model.hpp"

namespace vbd::app {

struct SceneInfo {
  std::string_view name;
  std::string_view summary;  // one line, for --help
};

// All built-in scenes, in --help order; the first is the default.
std::span<const SceneInfo> scene_catalog();
bool is_scene(std::string_view name);

template <typename Real>
struct Scene {
  std::string name;
  std::string description;  // what was built: sizes, resolution, material
  Model<Real> model;        // finalized
  OutputTopology output;    // what the frame files show (unused for cloth, see below)
  Vec3d gravity{{0.0, -9.81, 0.0}};  // the solver's external acceleration for this scene
  // A cloth scene: frame files show the membrane triangles of the solver's current model,
  // re-read every frame (tearing removes triangles and adds vertices during the run).
  bool cloth = false;
  // Vertex–triangle / edge–edge contacts over the model's surface, with the scene's colliders
  // (already set up: surface, params, colliders). null: no contact detection.
  std::shared_ptr<ContactSet<Real>> contacts;
  int ccd_interval = 1;  // CCD every n sweeps (0: DCD only), see Solver::set_contacts
  // Static collider meshes of `contacts`, for the frame files (written once, as collider
  // files next to the frames). Empty: nothing to write.
  std::vector<TriMesh> colliders;
};

// Writes each collider mesh once into `dir`: collider_0000.EXT, collider_0001.EXT, ... (at the
// rest pose: the built-in colliders are static); nothing when there are none. Throws
// OutputError naming the file when it cannot be written.
void write_colliders(std::span<const TriMesh> colliders, const std::filesystem::path& dir,
                     MeshFormat format);

// Builds a scene of the catalog; throws vbd::InvalidInput for an unknown name.
template <typename Real>
Scene<Real> build_scene(std::string_view name);

extern template Scene<float> build_scene<float>(std::string_view);
extern template Scene<double> build_scene<double>(std::string_view);

}  // namespace vbd::app
