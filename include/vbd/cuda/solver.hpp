/// \file
/// The device backend (vbd::cuda): the whole step on a device, model and state resident there.
///
///   #include "vbd/cuda/solver.hpp"       // plain C++: no CUDA or Thrust header comes with it
///   vbd::cuda::CudaSolver<float> s(model, settings);
///   for (...) s.step(h);
///   s.download_positions(x);             // positions come to the host only when asked
///
/// The step is the CPU Solver's (solver.hpp), stage by stage, and every per-vertex and
/// per-element computation is the same function: the sweep launches kernel::update_vertex
/// (vertex_kernel.hpp) once per color, one thread per vertex; the rigid-mode correction runs
/// rigid_correct_body, one thread per free body; sums are taken in the CPU solver's chunks of
/// 1024 terms, combined in chunk order. So on Thrust's OpenMP system (the library built by a
/// host compiler, as in CI) the results are the CPU solver's bit for bit, and on a GPU they differ
/// by the device's rounding (fused multiply-adds) only.
///
/// Two builds of the same sources (docs/method.md §17):
///   vbd::cuda      nvcc, CUDA device system (-DVBD_WITH_CUDA=ON)
///   vbd::cuda_omp  the host compiler, Thrust's OpenMP device system (the tests' build)
/// A program links one of them.
///
/// Supported: every built-in element type, damping, half spaces and the world box with
/// friction, pins, line and plane constraints, kinematic groups and targets (changed between
/// steps), the four initial guesses and the energy guard, Chebyshev with its guard, the
/// rigid-mode correction, residuals and early stop, float and double. Not yet: mesh contacts
/// (ContactSet), tearing and the coarse correction (refused with an InvalidInput naming them).
#pragma once

#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "vbd/solver/model.hpp"
#include "vbd/solver/settings.hpp"

namespace vbd::cuda {

/// Which device system this build runs on: "cuda" or "omp" (Thrust's OpenMP system, the CPU).
const char* device_system();
/// Whether a device is there to run on: a CUDA device for the CUDA build (false when the
/// driver reports none), always true for the OpenMP build.
bool device_available();
/// Device allocations made by the backend since the program started (every buffer the backend
/// allocates goes through one counting layer). A step allocates nothing: a test steps twice and
/// compares.
long long device_allocations();

template <typename RealT>
class CudaSolver {
 public:
  using Real = RealT;
  using Vec3 = Vec3T<Real>;
  using ModelType = Model<Real>;

  /// Copies the model's rest data and the initial state to the device. Throws InvalidInput
  /// for a model it cannot run (not finalized, tearing) and when no device is available.
  explicit CudaSolver(std::shared_ptr<const ModelType> model, const SolverSettings& settings = {});
  explicit CudaSolver(ModelType model, const SolverSettings& settings = {})
      : CudaSolver(std::make_shared<const ModelType>(std::move(model)), settings) {}
  ~CudaSolver();
  CudaSolver(CudaSolver&&) noexcept;
  CudaSolver& operator=(CudaSolver&&) noexcept;
  CudaSolver(const CudaSolver&) = delete;
  CudaSolver& operator=(const CudaSolver&) = delete;

  const ModelType& model() const;
  SolverSettings& settings();
  const SolverSettings& settings() const;
  double time() const;
  double max_lame_ratio() const;

  /// One implicit Euler step of size h (the CPU Solver::step). Settings are checked at each
  /// step; coarse_correction = true is refused here.
  StepReport step(double h);

  /// ---- state (host ↔ device) --------------------------------------------------------------
  void download_positions(std::span<Vec3> out) const;   ///< #V
  void download_velocities(std::span<Vec3> out) const;  ///< #V
  std::vector<Vec3> positions() const;                  ///< a downloaded copy
  std::vector<Vec3> velocities() const;
  void set_positions(std::span<const Vec3> x);   ///< fixed vertices take them as targets too
  void set_velocities(std::span<const Vec3> v);

  /// ---- run-time constraints, as Solver's (between steps) -----------------------------------
  void set_kinematic_target(Index v, const Vec3& x);
  void fix_vertex(Index v);
  void fix_vertex(Index v, const Vec3& target);
  void release_vertex(Index v);
  void constrain_to_line(Index v, const Vec3d& direction);
  void constrain_to_plane(Index v, const Vec3d& normal);
  /// Moves the Model's plane k between steps, as Solver::set_plane.
  void set_plane(Index k, const Vec3d& point, const Vec3d& normal);

  /// ---- queries ----------------------------------------------------------------------------
  /// G at the current iterate and ‖∇G‖ over the free vertices (Solver::objective,
  /// Solver::residual_norm), computed on the device.
  double objective() const;
  double residual_norm() const;
  /// Device memory held: rest data, state and scratch.
  std::size_t device_bytes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m;
};

extern template class CudaSolver<float>;
extern template class CudaSolver<double>;

}  // namespace vbd::cuda
