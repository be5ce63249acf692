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
/// rigid_correct_body, one thread per free body; sums are taken in the CPU solver's chunks
/// (vbd::reduction_grain(n) terms; 1024 for the rigid sums), combined in chunk order. So on Thrust's OpenMP system (the library built by a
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
#include "vbd/solver/queries.hpp"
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

/// The CPU Solver's step and between-step API, run on a device, for a Model of the built-in
/// element types; RealT is float or double. Movable, not copyable. What it supports: the
/// comment of vbd/cuda/solver.hpp.
template <typename RealT>
class CudaSolver {
 public:
  using Real = RealT;             ///< scalar of the model and the device state
  using Vec3 = Vec3T<Real>;       ///< position / velocity vector
  using ModelType = Model<Real>;  ///< the model type, built-in element types only

  /// Copies the model's rest data and the initial state to the device. Throws InvalidInput
  /// for a model it cannot run (not finalized, tearing) and when no device is available.
  explicit CudaSolver(std::shared_ptr<const ModelType> model, const SolverSettings& settings = {});
  /// Takes the model by value (moved into a shared pointer); otherwise as above.
  explicit CudaSolver(ModelType model, const SolverSettings& settings = {})
      : CudaSolver(std::make_shared<const ModelType>(std::move(model)), settings) {}
  ~CudaSolver();
  /// Moves the device state; the moved-from solver holds none and may only be destroyed or
  /// assigned to.
  ///@{
  CudaSolver(CudaSolver&&) noexcept;
  CudaSolver& operator=(CudaSolver&&) noexcept;
  ///@}
  CudaSolver(const CudaSolver&) = delete;
  CudaSolver& operator=(const CudaSolver&) = delete;

  /// The model (host side, shared, immutable).
  const ModelType& model() const;
  /// The settings, changeable between steps (checked at the next step).
  ///@{
  SolverSettings& settings();
  const SolverSettings& settings() const;
  ///@}
  /// Simulated time, s: the sum of the steps taken (kinematic groups are evaluated at it).
  double time() const;
  /// Largest λ/μ (Lamé) of the element types that state one, 0 without them (as
  /// Solver::max_lame_ratio; StepReport::near_incompressible).
  double max_lame_ratio() const;

  /// One implicit Euler step of size h (the CPU Solver::step). Settings are checked at each
  /// step; coarse_correction = true is refused here.
  StepReport step(double h);

  // ---- state (host ↔ device) --------------------------------------------------------------
  void download_positions(std::span<Vec3> out) const;   ///< #V
  void download_velocities(std::span<Vec3> out) const;  ///< #V
  std::vector<Vec3> positions() const;                  ///< a downloaded copy
  std::vector<Vec3> velocities() const;                 ///< a downloaded copy
  void set_positions(std::span<const Vec3> x);   ///< fixed vertices take them as targets too
  void set_velocities(std::span<const Vec3> v);  ///< one per vertex, m/s

  // ---- run-time constraints, as Solver's (between steps) -----------------------------------
  /// Position a fixed vertex reaches at the end of the next step (as Solver's).
  void set_kinematic_target(Index v, const Vec3& x);
  void fix_vertex(Index v);                      ///< pinned where it is now
  void fix_vertex(Index v, const Vec3& target);  ///< pinned, moving to `target` in the next step
  void release_vertex(Index v);                  ///< free again
  /// Lets vertex v move only along `direction` (finite, non-zero), docs/method.md §4.
  void constrain_to_line(Index v, const Vec3d& direction);
  /// Lets vertex v move only within the plane of `normal` (finite, non-zero), docs/method.md §4.
  void constrain_to_plane(Index v, const Vec3d& normal);
  /// Moves the Model's plane k between steps, as Solver::set_plane.
  void set_plane(Index k, const Vec3d& point, const Vec3d& normal);
  /// The half spaces where they are now (the Model's, moved by set_plane): a host copy.
  std::span<const Plane<Real>> planes() const;

  // ---- what an engine reads (vbd/solver/queries.hpp), as Solver's -------------------------
  /// These download the positions (and velocities) first: 2 × #V × 3 reals per call.
  ///@{
  MechanicalEnergy energy(Index body = all_bodies) const {
    const std::vector<Vec3> x = positions(), v = velocities();
    return mechanical_energy(model(), std::span<const Vec3>(x), std::span<const Vec3>(v),
                             settings().gravity, planes(), static_cast<const ContactSet<Real>*>(nullptr), body);
  }
  Momentum momentum(Index body = all_bodies) const {
    const std::vector<Vec3> x = positions(), v = velocities();
    return vbd::momentum(model(), std::span<const Vec3>(x), std::span<const Vec3>(v), body);
  }
  BoundingBox bounds(Index body = all_bodies) const {
    const std::vector<Vec3> x = positions();
    return bounding_box(model(), std::span<const Vec3>(x), body);
  }
  ///@}

  /// Drag of one body on top of SolverSettings::drag, as Solver::set_body_drag (between steps).
  void set_body_drag(Index body, const BodyDrag& drag);
  /// Body `body`'s drag (zero unless set), as Solver::body_drag.
  BodyDrag body_drag(Index body) const;

  // ---- queries ----------------------------------------------------------------------------
  /// G at the current iterate and ‖∇G‖ over the free vertices (Solver::objective,
  /// Solver::residual_norm), computed on the device.
  ///@{
  double objective() const;
  double residual_norm() const;
  ///@}
  /// Device memory held: rest data, state and scratch.
  std::size_t device_bytes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m;
};

extern template class CudaSolver<float>;
extern template class CudaSolver<double>;

}  // namespace vbd::cuda
