// `vbd run FILE.json`: scenes from JSON scene files (docs/scene_format.md).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "run.hpp"
#include "scenes.hpp"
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
};

// Reads and builds the scene file; throws vbd::InvalidInput naming the file, line and key.
template <typename Real>
Scene<Real> load_scene_file(const std::string& path, SceneFileState& state);

// Applies the initial state and the file-only settings to a solver made from that scene.
template <typename Real>
void apply_scene_file_state(Solver<Real>& solver, const SceneFileState& state);

extern template Scene<float> load_scene_file<float>(const std::string&, SceneFileState&);
extern template Scene<double> load_scene_file<double>(const std::string&, SceneFileState&);
extern template void apply_scene_file_state<float>(Solver<float>&, const SceneFileState&);
extern template void apply_scene_file_state<double>(Solver<double>&, const SceneFileState&);

}  // namespace vbd::app
