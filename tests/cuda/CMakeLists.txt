# The device backend's tests (cuda_solver_tests.cpp): against vbd::cuda_omp (Thrust's OpenMP
# system, on every machine: label `device`; also under the sanitizers), and against vbd::cuda on a
# GPU build (label `gpu`; exits 77, skipped,
# without a device).
function(vbd_cuda_solver_tests name backend)
  add_executable(${name} cuda_solver_tests.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE ${backend} vbd::vbd vbd::io vbd::scene GTest::gtest vbd_warnings)
  target_compile_definitions(${name} PRIVATE VBD_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")
endfunction()
if(TARGET vbd_cuda_omp)
  vbd_cuda_solver_tests(vbd_cuda_omp_tests vbd::cuda_omp)
  gtest_discover_tests(vbd_cuda_omp_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "omp."
                       PROPERTIES LABELS device TIMEOUT 300)
endif()
if(TARGET vbd_cuda)
  vbd_cuda_solver_tests(vbd_cuda_gpu_tests vbd::cuda)
  add_test(NAME cuda_solver_gpu COMMAND vbd_cuda_gpu_tests)
  set_tests_properties(cuda_solver_gpu PROPERTIES LABELS "cuda;gpu" SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()

# cuda_device_headers (label `cuda`): one .cu translation unit that includes the device-ready
# headers and runs their energies in a kernel. Compiled whenever CMake finds nvcc, whether or
# not VBD_WITH_CUDA is ON; it exits 77 (reported as skipped) on a machine without a GPU.
include(CheckLanguage)
if(NOT CMAKE_CUDA_COMPILER)
  check_language(CUDA)
endif()
if(NOT CMAKE_CUDA_COMPILER)
  message(STATUS "vbd: no CUDA compiler found, cuda_device_headers is not built")
  return()
endif()

# Before enable_language, or CMake fixes the compiler's default architecture. No GPU is needed
# to compile, so "native" is not an option: A100 (sm_80) and H100 (sm_90).
if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
  set(CMAKE_CUDA_ARCHITECTURES 80 90)
endif()
enable_language(CUDA)

add_executable(vbd_cuda_device_headers device_headers.cu)
# C++20 (the headers use concepts). CMake 3.25, Debian 12's, knows no CUDA20 flag for nvcc, so
# the flag is given by hand there; cxx_std_20 on vbd::vbd does not reach CUDA sources.
if(CMAKE_CUDA20_STANDARD_COMPILE_OPTION)
  set_target_properties(vbd_cuda_device_headers PROPERTIES
    CUDA_STANDARD 20
    CUDA_STANDARD_REQUIRED ON
    CUDA_EXTENSIONS OFF)
else()
  target_compile_options(vbd_cuda_device_headers PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:-std=c++20>)
endif()
# Only the headers (they need nothing compiled): libvbd may be built with flags nvcc's link
# does not take (sanitizers), and the device headers must not depend on it.
target_include_directories(vbd_cuda_device_headers PRIVATE
  ${PROJECT_SOURCE_DIR}/include
  ${PROJECT_BINARY_DIR}/generated)
# A host function called from a __host__ __device__ one is only a warning by default; in a
# device-ready header it is a bug.
target_compile_options(vbd_cuda_device_headers PRIVATE
  $<$<COMPILE_LANGUAGE:CUDA>:--Werror=cross-execution-space-call>)

add_test(NAME cuda_device_headers COMMAND vbd_cuda_device_headers)
set_tests_properties(cuda_device_headers PROPERTIES
  LABELS cuda
  SKIP_RETURN_CODE 77
  TIMEOUT 120)
