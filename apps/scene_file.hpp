// `vbd run FILE.json`: scenes from JSON scene files (docs/scene_format.md).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "run.hpp"
#include "scenes.hpp"
#include "vbd/core/error.hpp"
#include "vbd/io/scene.hpp"
#include "vbd/solver/settings.hpp"
#include "vbd/solver/solver.hpp"

namespace vbd::app {

// True when the scene argument names a scene file (ends in ".json") rather than a built-in.
bool is_scene_file(std::string_view scene);

// `base` with the file's frames, fps, substeps, solver settings and output taken as the new
// defaults; command-line flags parsed on top of the result override them.
RunOptions scene_file_defaults(const std::string& path, RunOptions base);

// What a scene file sets beyond the app's Scene: the initial state and the solver settings
// that have no command-line flag.
struct SceneFileState {
  std::vector<Vec3d> initial_positions;   // #V
  std::vector<Vec3d> initial_velocities;  // #V
  SolverSettings settings;
  std::vector<BodyDrag> body_drag;  // per Model body (BuiltScene::body_drag)
};

// Reads and builds the scene file; throws vbd::InvalidInput naming the file, line and key.
template <typename Real>
Scene<Real> load_scene_file(const std::string& path, SceneFileState& state);

// Applies the initial state and the file-only settings to a solver made from that scene
// (vbd::Solver or vbd::cuda::CudaSolver).
template <typename SolverT>
void apply_scene_file_state(SolverT& solver, const SceneFileState& state) {
  using Real = typename SolverT::Real;
  // Every setting of the file, then the ones with a command-line flag as make_settings chose
  // them (the flag, else the file's value): so a file-only key cannot be forgotten here.
  SolverSettings& s = solver.settings();
  SolverSettings f = state.settings;
  f.iterations = s.iterations;
  f.residual_tolerance = s.residual_tolerance;
  f.chebyshev = s.chebyshev;
  f.chebyshev_rho = s.chebyshev_rho;
  f.line_search = s.line_search;
  f.coarse_correction = s.coarse_correction;
  f.psd_projection = s.psd_projection;
  f.gravity = s.gravity;
  s = f;
  std::vector<Vec3T<Real>> x, v;
  x.reserve(state.initial_positions.size());
  v.reserve(state.initial_velocities.size());
  for (const auto& p : state.initial_positions) x.push_back(cast<Real>(p));
  for (const auto& p : state.initial_velocities) v.push_back(cast<Real>(p));
  if (x.size() != std::size_t(solver.model().num_vertices()))
    throw InvalidInput("scene file: initial state has " + std::to_string(x.size()) +
                       " vertices, the model " + std::to_string(solver.model().num_vertices()));
  solver.set_positions(x);
  solver.set_velocities(v);
  apply_body_drag(std::span<const BodyDrag>(state.body_drag), solver);
}


extern template Scene<float> load_scene_file<float>(const std::string&, SceneFileState&);
extern template Scene<double> load_scene_file<double>(const std::string&, SceneFileState&);

}  // namespace vbd::app
