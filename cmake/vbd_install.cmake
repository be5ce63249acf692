# Install rules and the exported vbd::vbd package.
#
# Installs libvbd, the headers under include/vbd/, the generated vbd/config.hpp and a CMake
# package (vbdConfig.cmake, vbdConfigVersion.cmake, vbdTargets.cmake) so that users write
#
#   find_package(vbd 0.1 CONFIG REQUIRED)
#   target_link_libraries(app PRIVATE vbd::vbd)   # + vbd::io, vbd::scene, vbd::reference
#
# Included from the top-level CMakeLists.txt after the vbd target is defined.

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

set(_vbd_targets vbd vbd_io vbd_scene)
foreach(t vbd_reference vbd_cuda vbd_cuda_omp)
  if(TARGET ${t})
    list(APPEND _vbd_targets ${t})
  endif()
endforeach()
install(TARGETS ${_vbd_targets}
  EXPORT vbdTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# (The include directory comes from vbd's $<INSTALL_INTERFACE:...>: no INCLUDES DESTINATION.)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/vbd
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.hpp" PATTERN "*.h" PATTERN "*.inl")
install(FILES ${PROJECT_BINARY_DIR}/generated/vbd/config.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vbd)

install(EXPORT vbdTargets
  NAMESPACE vbd::
  FILE vbdTargets.cmake
  DESTINATION ${VBD_INSTALL_CMAKEDIR})

# What vbdConfig.cmake must find again for the imported target to be usable. A static libvbd
# carries its PRIVATE link dependencies ($<LINK_ONLY:OpenMP::OpenMP_CXX>, ...) in its
# interface, so their imported targets must exist in the consumer; a shared one does not
# (they are resolved when libvbd.so itself is linked). Eigen: only for vbd::reference.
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
