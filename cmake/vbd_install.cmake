# Install rules and the exported vbd package.
#
# Installs the libraries, the headers under include/vbd/, the generated vbd/config.hpp and a
# CMake package (vbdConfig.cmake, vbdConfigVersion.cmake and one targets file per library) so
# that users write
#
#   find_package(vbd 0.1 CONFIG REQUIRED)                      # every library it can load
#   find_package(vbd 0.1 CONFIG REQUIRED COMPONENTS io scene)  # the core and those named
#   target_link_libraries(app PRIVATE vbd::vbd)   # + vbd::io, vbd::scene, vbd::reference
#
# Each library has its own export set, so that vbdConfig.cmake looks for a library's
# dependencies only when it loads that library (a user of vbd::vbd alone needs no assimp and
# no Eigen of its own):
#
#   export set            target          component   finds (static libraries: + PRIVATE ones)
#   vbdTargets            vbd::vbd        core        (OpenMP, FCL)
#   vbdIoTargets          vbd::io         io          (assimp)
#   vbdSceneTargets       vbd::scene      scene       component io
#   vbdReferenceTargets   vbd::reference  reference   Eigen
#   vbdCudaTargets        vbd::cuda       cuda        (CUDA toolkit)
#   vbdCudaOmpTargets     vbd::cuda_omp   cuda_omp    (OpenMP)
#
# Included from the top-level CMakeLists.txt after the library targets are defined.

include(CMakePackageConfigHelpers)

# ON also under add_subdirectory/FetchContent: a parent that installs and exports its own
# targets linking vbd::vbd needs vbd in an export set.
option(VBD_INSTALL "Generate the install rules for vbd" ON)
set(VBD_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/vbd"
    CACHE STRING "Where vbdConfig.cmake is installed, relative to the prefix")
mark_as_advanced(VBD_INSTALL_CMAKEDIR)

if(NOT VBD_INSTALL)
  return()
endif()

# target;export set;component, for each library this build has (the core first, then each
# set after the sets it links).
set(_vbd_exports
  vbd vbdTargets core
  vbd_io vbdIoTargets io
  vbd_scene vbdSceneTargets scene
  vbd_reference vbdReferenceTargets reference
  vbd_cuda vbdCudaTargets cuda
  vbd_cuda_omp vbdCudaOmpTargets cuda_omp)
# The components of this copy (configured into vbdConfig.cmake), the core left out: it is
# always loaded.
set(VBD_PACKAGE_COMPONENTS)
set(_vbd_export_sets)
while(_vbd_exports)
  list(POP_FRONT _vbd_exports _vbd_target _vbd_set _vbd_component)
  if(NOT TARGET ${_vbd_target})
    continue()
  endif()
  install(TARGETS ${_vbd_target}
    EXPORT ${_vbd_set}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  list(APPEND _vbd_export_sets ${_vbd_set})
  if(NOT _vbd_component STREQUAL "core")
    list(APPEND VBD_PACKAGE_COMPONENTS ${_vbd_component})
  endif()
endwhile()
# (The include directory comes from vbd's $<INSTALL_INTERFACE:...>: no INCLUDES DESTINATION.)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/vbd
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.hpp" PATTERN "*.h" PATTERN "*.inl")
install(FILES ${PROJECT_BINARY_DIR}/generated/vbd/config.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vbd)

# A set that links a target of another set (vbd::io links vbd::vbd) names it as vbd::<name>;
# the generated file checks that it was loaded first.
foreach(_vbd_set ${_vbd_export_sets})
  install(EXPORT ${_vbd_set}
    NAMESPACE vbd::
    FILE ${_vbd_set}.cmake
    DESTINATION ${VBD_INSTALL_CMAKEDIR})
endforeach()
unset(_vbd_exports)
unset(_vbd_export_sets)
unset(_vbd_set)
unset(_vbd_target)
unset(_vbd_component)

# What vbdConfig.cmake must find again for an imported target to be usable. A static library
# carries its PRIVATE link dependencies ($<LINK_ONLY:OpenMP::OpenMP_CXX>, ...) in its
# interface, so their imported targets must exist in the consumer; a shared one does not
# (they are resolved when the .so itself is linked). Eigen (PUBLIC): for vbd::reference only.
get_target_property(_vbd_type vbd TYPE)
if(_vbd_type STREQUAL "STATIC_LIBRARY")
  set(VBD_STATIC_LIBRARY ON)
else()
  set(VBD_STATIC_LIBRARY OFF)
endif()
unset(_vbd_type)

configure_package_config_file(
  ${PROJECT_SOURCE_DIR}/cmake/vbdConfig.cmake.in
  ${PROJECT_BINARY_DIR}/vbdConfig.cmake
  INSTALL_DESTINATION ${VBD_INSTALL_CMAKEDIR}
  NO_SET_AND_CHECK_MACRO)
write_basic_package_version_file(
  ${PROJECT_BINARY_DIR}/vbdConfigVersion.cmake
  VERSION ${PROJECT_VERSION}
  COMPATIBILITY SameMajorVersion)
install(FILES
  ${PROJECT_BINARY_DIR}/vbdConfig.cmake
  ${PROJECT_BINARY_DIR}/vbdConfigVersion.cmake
  DESTINATION ${VBD_INSTALL_CMAKEDIR})
