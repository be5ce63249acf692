# The API reference (docs/Doxyfile.in): `cmake --build <dir> --target vbd_docs` writes HTML to
# <dir>/docs/html and fails on any doxygen warning, an undocumented public declaration
# included.
if(NOT VBD_BUILD_DOCS)
  return()
endif()
find_package(Doxygen REQUIRED)
set(VBD_DOCS_OUTPUT "${PROJECT_BINARY_DIR}/docs")
file(MAKE_DIRECTORY "${VBD_DOCS_OUTPUT}")
configure_file("${PROJECT_SOURCE_DIR}/docs/Doxyfile.in" "${VBD_DOCS_OUTPUT}/Doxyfile" @ONLY)
file(GLOB_RECURSE vbd_docs_inputs CONFIGURE_DEPENDS
  "${PROJECT_SOURCE_DIR}/include/vbd/*.hpp" "${PROJECT_SOURCE_DIR}/include/vbd/*.cuh"
  "${PROJECT_SOURCE_DIR}/docs/*.md")
add_custom_command(
  OUTPUT "${VBD_DOCS_OUTPUT}/html/index.html"
  COMMAND "${DOXYGEN_EXECUTABLE}" "${VBD_DOCS_OUTPUT}/Doxyfile"
  DEPENDS "${VBD_DOCS_OUTPUT}/Doxyfile" ${vbd_docs_inputs}
  WORKING_DIRECTORY "${VBD_DOCS_OUTPUT}"
  COMMENT "Doxygen: the API reference (warnings are errors; see ${VBD_DOCS_OUTPUT}/warnings.log)"
  VERBATIM)
add_custom_target(vbd_docs DEPENDS "${VBD_DOCS_OUTPUT}/html/index.html")
