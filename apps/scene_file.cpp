#include "scene_file.hpp"

#include <cstdio>
#include <utility>

#include "mesh_output.hpp"
#include "vbd/core/error.hpp"
#include "vbd/io/scene.hpp"

namespace vbd::app {

bool is_scene_file(std::string_view scene) { return scene.ends_with(".json"); }

RunOptions scene_file_defaults(const std::string& path, RunOptions o) {
  const SceneDescription d = read_scene(path);
  o.frames = d.frames;
  o.fps = d.fps;
  o.substeps = d.substeps;
  if (!d.backend.empty()) o.backend = d.backend;
  o.iterations = d.solver.iterations;
  o.tolerance = d.solver.residual_tolerance;
  o.chebyshev = d.solver.chebyshev;
  if (d.solver.chebyshev) o.rho = d.solver.chebyshev_rho;
  o.line_search = d.solver.line_search;
  o.coarse = d.solver.coarse_correction;
  o.psd = d.solver.psd_projection;
  if (!d.output.directory.empty()) o.out_dir = d.output.directory;
  if (const auto f = parse_mesh_format(d.output.format)) o.format = *f;
  return o;
}

namespace {

// All objects' frame-file geometry in one topology: tet boundaries, cloth triangles, springs.
OutputTopology merged_topology(const std::vector<BuiltObject>& objects) {
  OutputTopology all;
  for (const BuiltObject& b : objects) {
    OutputTopology t;
    if (b.kind == SceneObjectKind::solid) {
      t = surface_topology(b.tets, b.first_vertex);
    } else if (b.kind == SceneObjectKind::springs) {
      t = line_topology(b.springs, b.first_vertex);
    } else {
      for (Index v = 0; v < b.num_vertices; ++v) t.vertices.push_back(b.first_vertex + v);
      t.triangles = b.cloth.tris;
    }
    const Index offset = Index(all.vertices.size());
    all.vertices.insert(all.vertices.end(), t.vertices.begin(), t.vertices.end());
    for (auto tri : t.triangles) all.triangles.push_back({tri[0] + offset, tri[1] + offset, tri[2] + offset});
    for (auto l : t.lines) all.lines.push_back({l[0] + offset, l[1] + offset});
  }
  return all;
}

const char* kind_name(SceneObjectKind k) {
  switch (k) {
    case SceneObjectKind::solid: return "tets";
    case SceneObjectKind::cloth: return "cloth";
    case SceneObjectKind::springs: return "springs";
  }
  return "";
}

}  // namespace

template <typename Real>
Scene<Real> load_scene_file(const std::string& path, SceneFileState& state) {
  const SceneDescription d = read_scene(path);
  BuiltScene<Real> b = build_scene<Real>(d);
  Scene<Real> s;
  s.name = d.name;
  s.description = d.description.empty() ? path : d.description;
  s.description += " [" + path + ":";
  for (std::size_t k = 0; k < b.objects.size(); ++k)
    s.description += std::string(k ? "," : "") + " " + b.objects[k].name + " (" +
                     kind_name(b.objects[k].kind) + ", " + std::to_string(b.objects[k].num_vertices) +
                     " vertices)";
  s.description += "]";
  s.gravity = b.settings.gravity;
  // Frames of a tearing cloth follow the current topology; otherwise one fixed topology.
  s.cloth = b.model.has_tearing();
  s.output = merged_topology(b.objects);
  s.contacts = std::move(b.contacts);
  s.ccd_interval = b.ccd_interval;
  s.colliders = std::move(b.collider_meshes);
  s.model = std::move(b.model);
  state.initial_positions = std::move(b.initial_positions);
  state.initial_velocities = std::move(b.initial_velocities);
  state.settings = b.settings;
  state.body_drag = b.body_drag;
  return s;
}

template Scene<float> load_scene_file<float>(const std::string&, SceneFileState&);
template Scene<double> load_scene_file<double>(const std::string&, SceneFileState&);

}  // namespace vbd::app
