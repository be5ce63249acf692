# libFuzzer targets for the mesh readers, the OBJ file path the app uses (fuzz_obj_file), the
# frame readers `vbd render` uses (fuzz_frame: OBJ and PLY; fuzz_vtu: .vtu), the
# scene-file parser and a scene stepped by the solver (fuzz_scene_step) (VBD_BUILD_FUZZERS=ON,
# clang only). Each parses its input from memory and checks the invariants of what it read; the mesh
# targets also check that write → read reproduces it bit for bit. fuzz/run_fuzzers.sh configures
# a sanitized clang build in build-fuzz/ and runs them; the whole library should be compiled with
# -fsanitize=fuzzer-no-link for coverage.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "VBD_BUILD_FUZZERS: libFuzzer needs clang (compiler is "
                  "${CMAKE_CXX_COMPILER_ID}); the fuzz targets are not built")
  return()
endif()

foreach(target fuzz_msh fuzz_tetgen fuzz_vtk fuzz_obj fuzz_obj_file fuzz_frame fuzz_vtu fuzz_scene fuzz_scene_step)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE vbd::vbd vbd::io vbd::scene vbd_warnings)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
