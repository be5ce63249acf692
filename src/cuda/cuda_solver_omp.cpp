// The device backend on Thrust's OpenMP device system, compiled by the host compiler: the same
// sources as cuda_solver.cu, run on the CPU cores (vbd::cuda_omp; CI runs the backend's tests
// on it).
#ifndef THRUST_DEVICE_SYSTEM
#define THRUST_DEVICE_SYSTEM THRUST_DEVICE_SYSTEM_OMP
#endif
#include "solver_impl.hpp"

namespace vbd::cuda {
const char* device_system() { return "omp"; }
bool device_available() { return true; }
long long device_allocations() { return detail::allocation_counter(); }
template class CudaSolver<float>;
template class CudaSolver<double>;
}  // namespace vbd::cuda
