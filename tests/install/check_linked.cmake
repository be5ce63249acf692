# cmake -DEXE=<program> [-DREADELF=<readelf>] [-DNM=<nm>] -P check_linked.cmake
#
# Fails when a program that only simulates (it links vbd::vbd alone) has assimp, libpng,
# Eigen or the file code of vbd::io / vbd::scene in it:
#   - its shared libraries (readelf -d, NEEDED): no libassimp, libpng or a shared libvbd_io,
#     libvbd_scene, libvbd_reference;
#   - its symbols (nm -C), which also see what a static library put into it: no Assimp:: or
#     assimp's C API (ai...), no png_ (libpng) or vbd::png (the programs' PNG code), no Eigen::
#     outside the FCL broad phase's instantiations (FCL's own headers are written on Eigen), no
#     reader or writer of vbd::io and vbd::scene.
foreach(var EXE)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "check_linked.cmake: ${var} is not set")
  endif()
endforeach()
if(NOT READELF)
  find_program(READELF NAMES readelf)
endif()
if(NOT NM)
  find_program(NM NAMES nm)
endif()
if(NOT READELF OR NOT NM)
  message(FATAL_ERROR "check_linked.cmake: needs readelf and nm")
endif()

execute_process(COMMAND ${READELF} -d ${EXE} RESULT_VARIABLE rc OUTPUT_VARIABLE dynamic
                ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${READELF} -d ${EXE} failed (${rc}): ${err}")
endif()
string(REGEX MATCHALL "\\(NEEDED\\)[^\n]*\\[[^]\n]*\\]" needed "${dynamic}")
set(libs)
foreach(line ${needed})
  string(REGEX REPLACE ".*\\[([^]]*)\\]" "\\1" lib "${line}")
  list(APPEND libs ${lib})
  if(lib MATCHES "^lib(assimp|png|cholmod|suitesparse|vbd_io|vbd_scene|vbd_reference)")
    message(FATAL_ERROR "${EXE} needs ${lib}: a simulate-only program must link the core alone")
  endif()
endforeach()

execute_process(COMMAND ${NM} -C ${EXE} RESULT_VARIABLE rc OUTPUT_VARIABLE symbols
                ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${NM} -C ${EXE} failed (${rc}): ${err}")
endif()
# One "<address> <type> <name>" (or "<type> <name>" for an undefined symbol) per line; as
# CMake list items: no ';', and no brackets to group items.
string(REPLACE ";" "," symbols "${symbols}")
string(REPLACE "[" "(" symbols "${symbols}")
string(REPLACE "]" ")" symbols "${symbols}")
string(REGEX MATCHALL "\n[0-9a-fA-F ]* [A-Za-z] [^\n]*" lines "\n${symbols}")
list(LENGTH lines count)
if(count EQUAL 0)
  message(FATAL_ERROR "${NM} -C ${EXE}: no symbols (a stripped binary cannot be checked)")
endif()
set(bad_regex
  "Assimp::"
  "(^| )[A-Za-z] ai[A-Z][A-Za-z]*(@|$)"
  "(^| )[A-Za-z] png_[A-Za-z_]+(@|$)"
  "vbd::png"
  "vbd::(io::)?(read|write|parse|load)_(msh|tetgen|vtk|vtu|vtu_cells|pvd|obj|ply|scene|tet_mesh|surface_mesh|frame_mesh|json)"
  "vbd::build_scene")
set(hits)
foreach(line ${lines})
  string(STRIP "${line}" line)
  foreach(re ${bad_regex})
    if(line MATCHES "${re}")
      list(APPEND hits "${line}")
    endif()
  endforeach()
  if(line MATCHES "Eigen::" AND NOT line MATCHES "fcl::")
    list(APPEND hits "${line}")
  endif()
endforeach()
if(hits)
  list(LENGTH hits n)
  list(SUBLIST hits 0 10 first)
  list(JOIN first "\n  " first)
  message(FATAL_ERROR "${EXE}: ${n} symbol(s) of assimp, libpng, Eigen or vbd's file code, "
                      "first:\n  ${first}")
endif()
list(JOIN libs " " libs)
message(STATUS "${EXE}: ${count} symbols, needs ${libs}: no assimp, libpng, Eigen or file code")
