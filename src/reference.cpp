// Explicit instantiations of the Newton reference solver (vbd/reference/newton.hpp) for the
// default element lists in float and double. Its Eigen sparse factorization is the costliest
// code the tests and benchmarks compile; instantiated here, each of their translation units
// that measures against it skips that work (newton.hpp declares these extern).
#include "vbd/reference/newton.hpp"

namespace vbd {
template class NewtonReference<float>;
template class NewtonReference<double>;
template NewtonResult<float> newton_minimize(const Solver<float>&, const NewtonSettings&);
template NewtonResult<double> newton_minimize(const Solver<double>&, const NewtonSettings&);
}  // namespace vbd
