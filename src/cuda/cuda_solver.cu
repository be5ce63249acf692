// The device backend on CUDA (vbd::cuda, -DVBD_WITH_CUDA=ON): solver_impl.hpp compiled by nvcc.
#include <cuda_runtime.h>

#include "solver_impl.hpp"

namespace vbd::cuda {
const char* device_system() { return "cuda"; }
bool device_available() {
  int n = 0;
  return cudaGetDeviceCount(&n) == cudaSuccess && n > 0;
}
long long device_allocations() { return detail::allocation_counter(); }
template class CudaSolver<float>;
template class CudaSolver<double>;
}  // namespace vbd::cuda
