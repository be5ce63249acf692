// `vbd run`: simulate a built-in scene, report progress and a summary, write frames.
#pragma once

#include <optional>
#include <string>

#include "mesh_output.hpp"

namespace vbd::app {

struct RunOptions {
  std::string scene = "beam";
  int frames = 120;
  double fps = 60.0;
  int substeps = 1;           // steps per frame: h = 1 / (fps · substeps)
  int iterations = 20;        // sweeps per step (an upper bound with a tolerance)
  double tolerance = 0.0;     // relative residual for early stop, 0 = off
  bool chebyshev = false;
  std::optional<double> rho;  // Chebyshev spectral radius; the library default when unset
  bool line_search = false;
  bool coarse = false;        // two-level correction (SolverSettings::coarse_correction)
  bool psd = true;
  bool use_float = false;
  std::string backend = "cpu";  // "cpu", "cuda" or "omp" (--backend, the scene key `backend`)
  int threads = 0;            // 0: the library's default
  std::string out_dir;        // empty: no frame files
  bool overwrite = false;     // remove an earlier run's files from out_dir first
  MeshFormat format = MeshFormat::obj;
  bool quiet = false;
  int render_every = 0;       // > 0: also DIR/frame_*.png every N-th frame (render.hpp)
  std::string summary_json;   // non-empty: the summary as JSON into this file
};

// Exit codes of `vbd`.
inline constexpr int EXIT_OK = 0;
inline constexpr int EXIT_FAILURE_RUN = 1;  // non-finite step, I/O error, library error
inline constexpr int EXIT_USAGE = 2;        // bad command line
// Stopped by SIGINT / SIGTERM after the current step: 128 + the signal (130, 143).
inline constexpr int EXIT_INTERRUPTED_SIGINT = 130;
inline constexpr int EXIT_INTERRUPTED_SIGTERM = 143;

// Runs the simulation with Solver<Real>; returns the exit code. Throws on library errors
// (vbd::InvalidInput) and output errors (OutputError); the caller reports them.
template <typename Real>
int run_scene(const RunOptions& options);

extern template int run_scene<float>(const RunOptions&);
extern template int run_scene<double>(const RunOptions&);

}  // namespace vbd::app
