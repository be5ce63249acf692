# The device backend (include/vbd/cuda/solver.hpp): one set of sources, src/cuda/solver_impl.hpp,
# built for two device systems through its launch layer (src/cuda/launch.hpp):
#
#   vbd::cuda      nvcc, the CUDA system                         (-DVBD_WITH_CUDA=ON)
#   vbd::cuda_omp  the host compiler, Thrust's OpenMP system     (found Thrust headers; ON)
#
# vbd::cuda_omp runs the device code on the CPU cores: CI runs the backend's whole test suite on
# it, on machines with nvcc and no GPU. Thrust is the CUDA toolkit's (CCCL); no GPU or CUDA
# runtime is needed for the OpenMP build. A program links one of the two: both define the same
# classes, and CMake refuses a target that links both (VBD_DEVICE_SYSTEM, a compatible
# interface string).
# Included from the top-level CMakeLists.txt after the vbd target is defined.

set(_vbd_thrust_hints)
foreach(dir ${CUDAToolkit_INCLUDE_DIRS})
  list(APPEND _vbd_thrust_hints ${dir}/cccl ${dir})
endforeach()
find_path(VBD_THRUST_INCLUDE_DIR thrust/version.h
  HINTS ${_vbd_thrust_hints}
  PATHS /usr/local/cuda/include/cccl /usr/local/cuda/include /usr/include)
option(VBD_WITH_DEVICE_OMP "Build the device backend on Thrust's OpenMP system (vbd::cuda_omp)" ON)

if(VBD_WITH_DEVICE_OMP AND VBD_THRUST_INCLUDE_DIR AND TARGET OpenMP::OpenMP_CXX)
  add_library(vbd_cuda_omp src/cuda/cuda_solver_omp.cpp)
  add_library(vbd::cuda_omp ALIAS vbd_cuda_omp)
  set_target_properties(vbd_cuda_omp PROPERTIES EXPORT_NAME cuda_omp POSITION_INDEPENDENT_CODE ON)
  target_include_directories(vbd_cuda_omp SYSTEM PRIVATE ${VBD_THRUST_INCLUDE_DIR})
  target_compile_definitions(vbd_cuda_omp PRIVATE THRUST_DEVICE_SYSTEM=THRUST_DEVICE_SYSTEM_OMP)
  # The core's flags (CMakeLists.txt), so the shared functions compile to the same arithmetic
  # as in libvbd and the two solvers agree bit for bit.
  target_compile_options(vbd_cuda_omp PRIVATE $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-fno-math-errno>)
  target_link_libraries(vbd_cuda_omp PUBLIC vbd PRIVATE OpenMP::OpenMP_CXX $<BUILD_INTERFACE:vbd_warnings>)
  set_property(TARGET vbd_cuda_omp PROPERTY INTERFACE_VBD_DEVICE_SYSTEM omp)
  set_property(TARGET vbd_cuda_omp APPEND PROPERTY COMPATIBLE_INTERFACE_STRING VBD_DEVICE_SYSTEM)
  message(STATUS "vbd: device backend on Thrust's OpenMP system (vbd::cuda_omp), Thrust in ${VBD_THRUST_INCLUDE_DIR}")
elseif(VBD_WITH_DEVICE_OMP)
  message(STATUS "vbd: no Thrust headers or no OpenMP: vbd::cuda_omp is not built")
endif()

if(VBD_WITH_CUDA)
  add_library(vbd_cuda src/cuda/cuda_solver.cu)
  add_library(vbd::cuda ALIAS vbd_cuda)
  set_target_properties(vbd_cuda PROPERTIES EXPORT_NAME cuda POSITION_INDEPENDENT_CODE ON)
  # C++20; CMake 3.25 (Debian 12's) knows no CUDA20 flag for nvcc, so it is given by hand there.
  if(CMAKE_CUDA20_STANDARD_COMPILE_OPTION)
    set_target_properties(vbd_cuda PROPERTIES CUDA_STANDARD 20 CUDA_STANDARD_REQUIRED ON CUDA_EXTENSIONS OFF)
  else()
    target_compile_options(vbd_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:-std=c++20>)
  endif()
  # Warnings are errors here: a host function called from device code is a bug, not a warning.
  target_compile_options(vbd_cuda PRIVATE
    $<$<COMPILE_LANGUAGE:CUDA>:--Werror=cross-execution-space-call --Werror=all-warnings>)
  target_link_libraries(vbd_cuda PUBLIC vbd PRIVATE CUDA::cudart)
  set_property(TARGET vbd_cuda PROPERTY INTERFACE_VBD_DEVICE_SYSTEM cuda)
  set_property(TARGET vbd_cuda APPEND PROPERTY COMPATIBLE_INTERFACE_STRING VBD_DEVICE_SYSTEM)
endif()
