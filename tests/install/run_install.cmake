# cmake -P script behind the install_vbd test: installs the build tree into an emptied prefix
# and checks that the package files are where find_package looks for them.
foreach(var VBD_BINARY_DIR VBD_PREFIX VBD_LIBDIR VBD_INCLUDEDIR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run_install.cmake: ${var} is not set")
  endif()
endforeach()

file(REMOVE_RECURSE ${VBD_PREFIX})
set(config_args)
if(VBD_CONFIG)
  set(config_args --config ${VBD_CONFIG})
endif()
execute_process(
  COMMAND ${CMAKE_COMMAND} --install ${VBD_BINARY_DIR} --prefix ${VBD_PREFIX} ${config_args}
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc})")
endif()

foreach(f
    ${VBD_INCLUDEDIR}/vbd/config.hpp
    ${VBD_INCLUDEDIR}/vbd/core/types.hpp
    ${VBD_LIBDIR}/cmake/vbd/vbdConfig.cmake
    ${VBD_LIBDIR}/cmake/vbd/vbdConfigVersion.cmake
    ${VBD_LIBDIR}/cmake/vbd/vbdTargets.cmake
    ${VBD_LIBDIR}/cmake/vbd/vbdIoTargets.cmake
    ${VBD_LIBDIR}/cmake/vbd/vbdSceneTargets.cmake)
  if(NOT EXISTS ${VBD_PREFIX}/${f})
    message(FATAL_ERROR "not installed: ${VBD_PREFIX}/${f}")
  endif()
endforeach()
file(GLOB libs ${VBD_PREFIX}/${VBD_LIBDIR}/*vbd*)
if(NOT libs)
  message(FATAL_ERROR "no libvbd under ${VBD_PREFIX}/${VBD_LIBDIR}")
endif()
# The warnings target is build-only: it must not leak into the exported package.
file(READ ${VBD_PREFIX}/${VBD_LIBDIR}/cmake/vbd/vbdTargets.cmake targets)
if(targets MATCHES "vbd_warnings|-Wall")
  message(FATAL_ERROR "vbdTargets.cmake mentions the build-only warnings")
endif()
# One targets file per library (cmake/vbd_install.cmake): the core's (vbdTargets*.cmake) names
# neither Eigen nor assimp, nor another vbd library, so loading it needs neither package.
file(GLOB core_files ${VBD_PREFIX}/${VBD_LIBDIR}/cmake/vbd/vbdTargets*.cmake)
foreach(f ${core_files})
  file(READ ${f} content)
  if(content MATCHES "[Ee]igen|assimp|vbd::(io|scene|reference)[^A-Za-z_]")
    message(FATAL_ERROR "${f} (the core's targets) mentions Eigen, assimp or another vbd library")
  endif()
endforeach()
# PNG pictures are the programs' (vbd::png, libpng): the package neither ships the header nor
# names the target or libpng.
if(EXISTS ${VBD_PREFIX}/${VBD_INCLUDEDIR}/vbd/io/png.hpp OR EXISTS ${VBD_PREFIX}/${VBD_INCLUDEDIR}/vbd_png)
  message(FATAL_ERROR "the PNG header is installed with the libraries")
endif()
file(GLOB _vbd_target_files ${VBD_PREFIX}/${VBD_LIBDIR}/cmake/vbd/*.cmake)
foreach(f ${_vbd_target_files})
  file(READ ${f} content)
  if(content MATCHES "PNG::|vbd_png|libpng")
    message(FATAL_ERROR "${f} mentions libpng or vbd_png")
  endif()
endforeach()
message(STATUS "vbd installed into ${VBD_PREFIX}")
