cmake_minimum_required(VERSION 3.22)
project(vbd VERSION 0.1.0 LANGUAGES CXX DESCRIPTION "Vertex Block Descent elastic body simulation")

if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(VBD_TOP_LEVEL ON)
else()
  set(VBD_TOP_LEVEL OFF)
endif()

option(VBD_WITH_OPENMP "Parallelize the solver with OpenMP" ON)
option(VBD_WITH_FCL "FCL-based broad phase for contacts" ON)
option(VBD_WITH_ASSIMP "Surface mesh import through assimp (OBJ works without it)" ON)
option(VBD_WITH_CUDA "CUDA backend" OFF)
option(VBD_BUILD_TESTS "Build the GoogleTest suite" ${VBD_TOP_LEVEL})
# The stress suite (tests/stress/, label `stress`): long scenes; the sanitizer build of CI leaves
# it out.
option(VBD_BUILD_STRESS_TESTS "Build the stress tests (with VBD_BUILD_TESTS)" ON)
option(VBD_BUILD_APPS "Build the command-line apps" ${VBD_TOP_LEVEL})
option(VBD_BUILD_BENCHMARKS "Build the benchmarks" ${VBD_TOP_LEVEL})
option(VBD_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang only)" OFF)
option(VBD_BUILD_DOCS "The API reference target vbd_docs (doxygen)" OFF)
option(VBD_SIMD_DISPATCH "x86-64 Linux with GCC: a second, AVX2 + FMA copy of the sweep, taken when the CPU has them" ON)
option(VBD_NATIVE_ARCH "Compile for the build machine's CPU (-march=native): faster, not portable" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)

# Eigen: only the reference solvers (vbd::reference) use it, which the tests and
# benchmarks need; a build of the libraries alone does without.
if(VBD_BUILD_TESTS OR VBD_BUILD_BENCHMARKS)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
else()
  find_package(Eigen3 3.3 QUIET NO_MODULE)
endif()
# CHOLMOD (SuiteSparse, third_party_notes.md): a second factorization of the tuned Newton
# (vbd/reference/newton_tuned.hpp, VBD_HAVE_CHOLMOD), the run-time-against-error benchmark's
# opponent. Optional and found, not required; linked by the tests and bench_error_time only
# (target vbd_cholmod, neither installed nor exported), never by vbd::vbd or vbd::reference.
option(VBD_WITH_CHOLMOD "CHOLMOD supernodal Cholesky for the tuned Newton of the tests and bench_error_time, where found" ON)
if(VBD_WITH_CHOLMOD AND TARGET Eigen3::Eigen)
  find_path(VBD_CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
  find_library(VBD_CHOLMOD_LIBRARY cholmod)
  if(VBD_CHOLMOD_INCLUDE_DIR AND VBD_CHOLMOD_LIBRARY)
    add_library(vbd_cholmod INTERFACE)
    target_include_directories(vbd_cholmod SYSTEM INTERFACE ${VBD_CHOLMOD_INCLUDE_DIR})
    target_link_libraries(vbd_cholmod INTERFACE ${VBD_CHOLMOD_LIBRARY})
    target_compile_definitions(vbd_cholmod INTERFACE VBD_HAVE_CHOLMOD=1)
    message(STATUS "CHOLMOD: ${VBD_CHOLMOD_LIBRARY} (tuned Newton's supernodal factorization)")
  else()
    message(STATUS "CHOLMOD not found (libsuitesparse-dev): the tuned Newton has its LDLT only")
  endif()
endif()
if(VBD_WITH_OPENMP)
  find_package(OpenMP REQUIRED COMPONENTS CXX)
endif()
if(VBD_WITH_FCL)
  find_package(fcl REQUIRED)
endif()
if(VBD_WITH_ASSIMP)
  find_package(assimp REQUIRED)
endif()
if(VBD_WITH_CUDA)
  # Set before enable_language so CMake does not pick the compiler's default (H100 is sm_90).
  if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
    set(CMAKE_CUDA_ARCHITECTURES 80 90)
  endif()
  enable_language(CUDA)
  find_package(CUDAToolkit REQUIRED)
endif()

# Warnings: an INTERFACE target linked PRIVATE so users never inherit our flags.
add_library(vbd_warnings INTERFACE)
target_compile_options(vbd_warnings INTERFACE
  $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-Wall -Wextra -Wpedantic>)

configure_file(cmake/config.hpp.in ${PROJECT_BINARY_DIR}/generated/vbd/config.hpp @ONLY)

# The libraries, each with what it needs and no more (third_party_notes.md):
#   vbd::vbd        core: math, energies, model, solver, coloring, contacts; no Eigen, no IO
#   vbd::io         mesh files (OBJ built in; PLY/STL/glTF/FBX through assimp)
#   vbd::scene      JSON scene files (the strict parser) into a Model and settings
#   vbd::reference  reference solvers (Newton, XPBD, ablations) on Eigen; Newton's default
#                   instantiations compiled (src/reference.cpp)
# and, for the programs only (not installed): vbd::png, PNG pictures through libpng (apps/png/).
add_library(vbd
  src/parallel.cpp
  src/simd.cpp
  src/coloring.cpp
  src/builders.cpp
  src/mesh.cpp
  src/solver.cpp
  src/broad_phase.cpp
  src/contact_set.cpp
)
add_library(vbd_io
  src/io_text.cpp
  src/io_tet.cpp
  src/io_msh.cpp
  src/io_tetgen.cpp
  src/io_vtk.cpp
  src/io_frame.cpp
  src/io_obj.cpp
  src/io_ply.cpp
  src/io_surface.cpp
  src/io_vtu.cpp
)
add_library(vbd_scene
  src/io_json.cpp
  src/io_scene.cpp
)
if(TARGET Eigen3::Eigen)
  # Header code, with the Newton solver's default instantiations compiled once
  # (src/reference.cpp): they are the costliest part of the test suite's build.
  add_library(vbd_reference src/reference.cpp)
  add_library(vbd::reference ALIAS vbd_reference)
  set_target_properties(vbd_reference PROPERTIES EXPORT_NAME reference POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(vbd_reference PUBLIC vbd Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:vbd_warnings>)
endif()
add_library(vbd::vbd ALIAS vbd)
add_library(vbd::io ALIAS vbd_io)
add_library(vbd::scene ALIAS vbd_scene)
set_target_properties(vbd PROPERTIES EXPORT_NAME vbd)
set_target_properties(vbd_io PROPERTIES EXPORT_NAME io)
set_target_properties(vbd_scene PROPERTIES EXPORT_NAME scene)
target_compile_features(vbd PUBLIC cxx_std_20)
target_include_directories(vbd PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(vbd_io PUBLIC vbd)
target_link_libraries(vbd_scene PUBLIC vbd_io)
foreach(lib vbd vbd_io vbd_scene)
  set_target_properties(${lib} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  # BUILD_INTERFACE: a static library lists its PRIVATE links in its exported interface
  # ($<LINK_ONLY:...>); the warnings are a build-only detail and are not exported.
  target_link_libraries(${lib} PRIVATE $<BUILD_INTERFACE:vbd_warnings>)
  # The library never reads errno after a math function; without the errno side effect sqrt
  # in the sweep's element loops becomes one vector instruction instead of a call guard.
  target_compile_options(${lib} PRIVATE $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-fno-math-errno>)
endforeach()
if(VBD_NATIVE_ARCH)
  # PUBLIC in the build tree: the solver is header code compiled into its users.
  target_compile_options(vbd PUBLIC $<BUILD_INTERFACE:$<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-march=native>>)
endif()
if(VBD_WITH_OPENMP)
  target_link_libraries(vbd PRIVATE OpenMP::OpenMP_CXX)
endif()
# `omp simd` loops in the headers (VBD_PRAGMA_SIMD): the solver is instantiated in the library
# (src/solver.cpp), so its sweep vectorizes with or without OpenMP threading (-fopenmp-simd
# enables only the SIMD directives, no runtime). PRIVATE: users inherit no flags.
target_compile_options(vbd PRIVATE $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-fopenmp-simd>)
target_compile_definitions(vbd PRIVATE $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:VBD_OPENMP_SIMD>)
if(VBD_WITH_ASSIMP)
  # assimp stays out of the public headers (src/io_surface.cpp): PRIVATE.
  target_link_libraries(vbd_io PRIVATE assimp::assimp)
endif()
if(VBD_WITH_FCL)
  # FCL stays out of the public headers (pimpl in src/broad_phase_fcl.cpp): PRIVATE.
  target_sources(vbd PRIVATE src/broad_phase_fcl.cpp)
  target_link_libraries(vbd PRIVATE fcl)
endif()

include(vbd_cuda)
include(vbd_install)
include(vbd_docs)

if(VBD_BUILD_TESTS)
  enable_testing()
endif()
# The PNG code: for the app, the benchmarks and the tests only (libpng is no library
# dependency).
if(VBD_BUILD_APPS OR VBD_BUILD_TESTS OR VBD_BUILD_BENCHMARKS)
  add_subdirectory(apps/png)
endif()
# The command-line front end (CLI11): for the app and the benchmarks.
if(VBD_BUILD_APPS OR VBD_BUILD_BENCHMARKS)
  add_subdirectory(apps/cli)
endif()
if(VBD_BUILD_APPS)
  add_subdirectory(apps)
endif()
# The engine-embedding examples (apps/examples/): the core library alone (vbd::vbd), none of
# the app's packages; built with the tests (which run them) or the apps.
if(VBD_BUILD_TESTS OR VBD_BUILD_APPS)
  add_subdirectory(apps/examples)
endif()
if(VBD_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(VBD_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(VBD_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
