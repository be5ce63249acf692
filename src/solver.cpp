// Explicit instantiations of the model and solver for float and double, so users and the
// test suite compile them once.
#include "vbd/solver/solver.hpp"

#include <cmath>
#include <cstdio>

namespace vbd {
template class Model<float>;
template class Model<double>;
template class Solver<float>;
template class Solver<double>;
}  // namespace vbd

namespace vbd {

void validate(const BodyDrag& d, const std::string& where) {
  auto num = [](double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return std::string(buf);
  };
  // The caps keep (1 + c h) and γ A h in float's range for any step a scene uses, as
  // SolverSettings::drag's does.
  if (!(d.rate >= 0.0 && d.rate <= 1e6))
    throw InvalidInput(where + ": drag rate = " + num(d.rate) + ", expected a value in [0, 1e6] (1/s)");
  if (!(d.area >= 0.0 && d.area <= 1e9))
    throw InvalidInput(where + ": area drag = " + num(d.area) +
                       ", expected a value in [0, 1e9] (kg/(m^2 s))");
}

void validate(const SolverSettings& s, const std::string& where) {
  auto fail = [&](const std::string& key, const std::string& got, const std::string& expected) {
    throw InvalidInput(where + "." + key + " = " + got + ", expected " + expected);
  };
  auto num = [](double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return std::string(buf);
  };
  if (s.iterations < 0) fail("iterations", std::to_string(s.iterations), "an integer >= 0");
  if (!(s.residual_tolerance >= 0.0 && s.residual_tolerance < 1.0))
    fail("residual_tolerance", num(s.residual_tolerance), "a value in [0, 1)");
  if (s.residual_check_interval < 1)
    fail("residual_check_interval", std::to_string(s.residual_check_interval), "an integer >= 1");
  for (int c = 0; c < 3; ++c)
    if (!std::isfinite(s.gravity[c]))
      fail("gravity[" + std::to_string(c) + "]", num(s.gravity[c]), "a finite value (m/s^2)");
  // Past 1e6 1/s the velocity is gone within a microsecond: no scene means that, and (1 + c h)
  // would leave float's range for large steps.
  if (!(s.drag >= 0.0 && s.drag <= 1e6))
    fail("drag", num(s.drag), "a drag rate in [0, 1e6] (1/s)");
  if (s.line_search_max_halvings < 0 || s.line_search_max_halvings > 64)
    fail("line_search_max_halvings", std::to_string(s.line_search_max_halvings),
         "an integer in [0, 64]");
  if (!(s.chebyshev_rho > 0.0 && s.chebyshev_rho < 1.0))
    fail("chebyshev_rho", num(s.chebyshev_rho), "a spectral radius in (0, 1)");
  if (!(s.singular_epsilon >= 0.0 && s.singular_epsilon <= 1e-2))
    fail("singular_epsilon", num(s.singular_epsilon), "a value in [0, 1e-2]");
  if (s.rigid_correction_interval < 0)
    fail("rigid_correction_interval", std::to_string(s.rigid_correction_interval),
         "an integer >= 0");
  if (s.rigid_correction_iterations < 0 || s.rigid_correction_iterations > 100)
    fail("rigid_correction_iterations", std::to_string(s.rigid_correction_iterations),
         "an integer in [0, 100]");
  if (s.coarse_cells < 1 || s.coarse_cells > 16)
    fail("coarse_cells", std::to_string(s.coarse_cells), "an integer in [1, 16]");
  if (s.coarse_correction_interval < 0)
    fail("coarse_correction_interval", std::to_string(s.coarse_correction_interval),
         "an integer >= 0");
  if (s.coarse_reassembly_interval < 1)
    fail("coarse_reassembly_interval", std::to_string(s.coarse_reassembly_interval),
         "an integer >= 1");
  if (!(s.stall_ratio > 0.0 && s.stall_ratio <= 1.0))
    fail("stall_ratio", num(s.stall_ratio), "a value in (0, 1]");
  if (s.min_chunk_vertices < 1)
    fail("min_chunk_vertices", std::to_string(s.min_chunk_vertices), "an integer >= 1");
}

}  // namespace vbd

namespace vbd::detail {

bool check_step_progress(StepReport& report, const SolverSettings& settings, int sweeps,
                         Index num_free, long long skipped, double force_scale) {
  const long long attempted = (long long)sweeps * (long long)num_free;
  if (attempted > 0 && skipped >= attempted) {
    report.status = StepStatus::no_progress;
    report.message = "every vertex update of the step was skipped (" + std::to_string(skipped) +
                     " updates): the 3x3 system H_i is numerically singular at every vertex "
                     "(stiffness or mass out of the scalar type's range?)";
    return false;
  }
  const bool measured = settings.report_residual || settings.residual_tolerance > 0;
  if (measured) {
    const double r0 = report.initial_residual, r = report.final_residual;
    // final_residual stays −1 when no check ran (a tolerance, no report, too few sweeps)
    if (!std::isfinite(r0) || !std::isfinite(r) || !std::isfinite(report.relative_residual)) {
      report.status = StepStatus::no_progress;
      report.message = std::string("the step's residual is not finite (") +
                       (std::isfinite(r0) ? "at the end" : "at the initial guess") +
                       "): forces overflow the scalar type";
      return false;
    }
    report.stalled = sweeps > 0 && force_scale > 0.0 && r0 > 1e-6 * force_scale &&
                     report.relative_residual > settings.stall_ratio;
  }
  return true;
}

}  // namespace vbd::detail
