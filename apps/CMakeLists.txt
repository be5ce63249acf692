# nlohmann-json (header-only) writes the app's --summary-json; its command lines go through
# vbd::cli (apps/cli/, CLI11). Scene files are read by vbd's own parser, which reports
# file:line:col for every value (docs/scene_format.md).
find_package(nlohmann_json 3.10 REQUIRED)
file(GLOB VBD_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(vbd_app ${VBD_APP_SOURCES})
set_target_properties(vbd_app PROPERTIES OUTPUT_NAME vbd)
target_link_libraries(vbd_app PRIVATE vbd::vbd vbd::io vbd::scene vbd::png vbd::cli
                      nlohmann_json::nlohmann_json vbd_warnings)
# --backend cuda|omp: the device backend, CUDA's when built (both define the same classes, so
# one of them), else the OpenMP system's.
if(TARGET vbd_cuda)
  target_link_libraries(vbd_app PRIVATE vbd::cuda)
  target_compile_definitions(vbd_app PRIVATE VBD_APP_DEVICE_BACKEND=1)
elseif(TARGET vbd_cuda_omp)
  target_link_libraries(vbd_app PRIVATE vbd::cuda_omp)
  target_compile_definitions(vbd_app PRIVATE VBD_APP_DEVICE_BACKEND=1)
endif()
install(TARGETS vbd_app RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(VBD_BUILD_TESTS)
  # The top-level enables testing after this directory is added; enable it here too so these
  # tests land in the build tree's CTestTestfile.
  enable_testing()

  # Runs the app and checks its exit code, its output and optionally a file it must write:
  #   cmake -DEXE=... -DARGS=a|b|c -DEXPECT_RC=N [-DEXPECT_REGEX=...] [-DEXPECT_FILE=...]
  #   (EXPECT_RC: an exit code, or alternatives: "0|1")
  #         [-DCLEAN_DIR=...] -P vbd_app_check.cmake
  set(VBD_APP_CHECK ${CMAKE_CURRENT_BINARY_DIR}/vbd_app_check.cmake)
  file(WRITE ${VBD_APP_CHECK} [=[
string(REPLACE "|" ";" args "${ARGS}")
if(CLEAN_DIR)
  file(REMOVE_RECURSE "${CLEAN_DIR}")
endif()
execute_process(COMMAND "${EXE}" ${args} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc MATCHES "^(${EXPECT_RC})$")
  message(FATAL_ERROR "vbd ${args}: exit code ${rc}, expected ${EXPECT_RC}")
endif()
if(DEFINED EXPECT_REGEX AND NOT "${out}${err}" MATCHES "${EXPECT_REGEX}")
  message(FATAL_ERROR "vbd ${args}: output does not match '${EXPECT_REGEX}'")
endif()
if(DEFINED EXPECT_FILE AND NOT EXISTS "${EXPECT_FILE}")
  message(FATAL_ERROR "vbd ${args}: did not write ${EXPECT_FILE}")
endif()
]=])
  function(vbd_app_test name)
    cmake_parse_arguments(T "" "RC;REGEX;FILE;CLEAN" "ARGS" ${ARGN})
    list(JOIN T_ARGS "|" joined)
    set(defs -DEXE=$<TARGET_FILE:vbd_app> -DARGS=${joined} -DEXPECT_RC=${T_RC})
    if(DEFINED T_REGEX)
      list(APPEND defs -DEXPECT_REGEX=${T_REGEX})
    endif()
    if(DEFINED T_FILE)
      list(APPEND defs -DEXPECT_FILE=${T_FILE})
    endif()
    if(DEFINED T_CLEAN)
      list(APPEND defs -DCLEAN_DIR=${T_CLEAN})
    endif()
    add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} ${defs} -P ${VBD_APP_CHECK})
    set_tests_properties(${name} PROPERTIES LABELS apps TIMEOUT 120)
  endfunction()

  set(smoke_dir ${CMAKE_CURRENT_BINARY_DIR}/smoke_frames)
  vbd_app_test(vbd_app.run_beam_smoke RC 0 ARGS run beam --frames 3 --out ${smoke_dir}
               REGEX "frames written: 3" FILE ${smoke_dir}/frame_0002.obj CLEAN ${smoke_dir})
  set(cloth_dir ${CMAKE_CURRENT_BINARY_DIR}/smoke_cloth_frames)
  vbd_app_test(vbd_app.run_cloth_hang_smoke RC 0
               ARGS run cloth_hang --frames 3 --quiet --out ${cloth_dir}
               REGEX "triangles: +2048 membranes.*hinges: +3008 dihedral.*frames written: 3"
               FILE ${cloth_dir}/frame_0002.obj CLEAN ${cloth_dir})
  # Contact scenes: a few frames each; the two solids run until they touch (max > 0).
  set(contact_dir ${CMAKE_CURRENT_BINARY_DIR}/smoke_contact_frames)
  vbd_app_test(vbd_app.run_cloth_sphere_smoke RC 0
               ARGS run cloth_sphere --frames 3 --quiet --out ${contact_dir}
               REGEX "mesh contacts: +[0-9]+ at the end.*\\(1 collider\\).*frames written: 3"
               FILE ${contact_dir}/collider_0000.obj CLEAN ${contact_dir})
  vbd_app_test(vbd_app.run_cube_stack_smoke RC 0 ARGS run cube_stack --frames 20 --quiet
               REGEX "mesh contacts: +[0-9]+ at the end, avg [0-9.]+, max [1-9][0-9]* per step")
  vbd_app_test(vbd_app.run_ball_bounce_smoke RC 0 ARGS run ball_bounce --frames 30 --quiet
               REGEX "mesh contacts: +[0-9]+ at the end, avg [0-9.]+, max [1-9][0-9]* per step")
  vbd_app_test(vbd_app.run_cloth_fold_smoke RC 0 ARGS run cloth_fold --frames 3 --quiet
               REGEX "mesh contacts: +[0-9]+ at the end")
  vbd_app_test(vbd_app.unknown_scene RC 2 ARGS run nosuchscene
               REGEX "unknown scene 'nosuchscene'")
  vbd_app_test(vbd_app.bad_number RC 2 ARGS run beam --frames abc
               REGEX "--frames: Value abc not in range 1 to 10000000")
  vbd_app_test(vbd_app.help RC 0 ARGS run --help REGEX "cube_drop")
  # The command line (CLI11, apps/cli/) with the project's messages where CLI11 has none.
  vbd_app_test(vbd_app.equals_form RC 0 ARGS run beam --frames=2 --quiet
               REGEX "steps: +2 \\(2 frames x")
  vbd_app_test(vbd_app.unknown_option_suggestion RC 2 ARGS run beam --framez 3
               REGEX "unknown option '--framez' \\(did you mean '--frames'\\?\\)")
  vbd_app_test(vbd_app.help_wins RC 0 ARGS run beam --frames abc --help REGEX "usage: vbd run")
  vbd_app_test(vbd_app.unknown_command RC 2 ARGS rnu
               REGEX "unknown command 'rnu' \\(did you mean 'run'\\?\\)")
  vbd_app_test(vbd_app.missing_value RC 2 ARGS run beam --frames
               REGEX "--frames: 1 required N:INT in \\[1 - 10000000\\] missing")
  vbd_app_test(vbd_app.flag_takes_no_value RC 2 ARGS run beam --quiet=1
               REGEX "quiet was given a disallowed flag override")
  vbd_app_test(vbd_app.second_scene RC 2 ARGS run beam chain
               REGEX "unexpected argument 'chain' \\(the scene is already 'beam'\\)")
  vbd_app_test(vbd_app.render_negative_value RC 2 ARGS render x.obj --floor -1e13
               REGEX "--floor: expected a number in \\[-1e\\+12, 1e\\+12\\], got '-1e13'")
  # --backend: the device backend where it is linked (the OpenMP system's without CUDA).
  vbd_app_test(vbd_app.bad_backend RC 2 ARGS run beam --backend gpu
               REGEX "--backend: gpu not in {cpu,cuda,omp}")
  if(TARGET vbd_cuda_omp AND NOT TARGET vbd_cuda)
    vbd_app_test(vbd_app.run_beam_backend_omp RC 0 ARGS run beam --frames 3 --quiet --backend omp
                 REGEX "solver: +20 iterations, double, [0-9]+ threads?, backend omp")
    vbd_app_test(vbd_app.backend_cuda_without_cuda RC 1 ARGS run beam --backend cuda
                 REGEX "configure with -DVBD_WITH_CUDA=ON")
    vbd_app_test(vbd_app.backend_omp_refuses_contacts RC 1 ARGS run cloth_sphere --backend omp
                 REGEX "mesh contacts.*use --backend cpu")
    vbd_app_test(vbd_app.scene_file_backend_omp RC 0
                 ARGS run ${PROJECT_SOURCE_DIR}/scenes/tet_pendulum.json --frames 2 --quiet --backend omp
                 REGEX "backend omp")
  endif()
  if(TARGET vbd_cuda)
    # Runs where a GPU is, refuses with its reason where none is.
    vbd_app_test(vbd_app.run_beam_backend_cuda RC "0|1" ARGS run beam --frames 3 --quiet --backend cuda
                 REGEX "(backend cuda|CudaSolver: no device to run on)")
    vbd_app_test(vbd_app.backend_omp_with_cuda RC 1 ARGS run beam --backend omp
                 REGEX "device backend is the CUDA one")
  endif()

  # Scene files: every scenes/*.json for 2 frames; the file's frames/substeps are defaults that
  # flags override; a bad key is an error naming the key's path.
  file(GLOB VBD_SCENE_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenes/*.json)
  foreach(scene_file ${VBD_SCENE_FILES})
    get_filename_component(scene_name ${scene_file} NAME_WE)
    vbd_app_test(vbd_app.scene_file_${scene_name}_smoke RC 0
                 ARGS run ${scene_file} --frames 2 --quiet REGEX "steps: +[0-9]+ \\(2 frames x")
  endforeach()
  # A scene file's drag reaches the solver that runs it (the summary reads the solver's settings).
  vbd_app_test(vbd_app.scene_file_drag RC 0
               ARGS run ${PROJECT_SOURCE_DIR}/scenes/squishy_ball.json --frames 1 --substeps 1
               REGEX "solver: +20 iterations, drag 0.2 /s")
  # The file-only solver keys reach the solver too (apply_scene_file_state copies them all).
  set(keys_scene ${CMAKE_CURRENT_BINARY_DIR}/file_only_keys.json)
  file(WRITE ${keys_scene} "{\"solver\": {\"initial_guess_energy_guard\": false, \"min_chunk_vertices\": 4},\n  \"objects\": [{\"shape\": {\"type\": \"tet_box\", \"cells\": [2, 2, 2], \"size\": [0.1, 0.1, 0.1]}}]}\n")
  vbd_app_test(vbd_app.scene_file_file_only_keys RC 0 ARGS run ${keys_scene} --frames 1
               REGEX "solver: +20 iterations, no initial-guess energy guard, chunks of >= 4 vertices")
  vbd_app_test(vbd_app.scene_file_defaults RC 0 ARGS run ${PROJECT_SOURCE_DIR}/scenes/tet_pendulum.json --quiet
               REGEX "steps: +180 \\(90 frames x 2 substeps")
  vbd_app_test(vbd_app.scene_file_flags_override RC 0
               ARGS run ${PROJECT_SOURCE_DIR}/scenes/tet_pendulum.json --frames 3 --substeps 1 --quiet
               REGEX "steps: +3 \\(3 frames x 1 substeps")
  set(bad_scene ${CMAKE_CURRENT_BINARY_DIR}/bad_scene.json)
  file(WRITE ${bad_scene} "{\"objects\": [{\"shape\": {\"type\": \"tet_ball\"},\n  \"material\": {\"yong\": 1}}]}\n")
  vbd_app_test(vbd_app.scene_file_unknown_key RC 1 ARGS run ${bad_scene}
               REGEX "bad_scene.json:2:16: objects\\[0\\].material: unknown key \"yong\"")

  # Frame export, pictures and the JSON summary: a chain run writes .obj frames, a PNG per
  # frame and the summary; `vbd render` then draws the run directory and one frame file.
  set(render_dir ${CMAKE_CURRENT_BINARY_DIR}/smoke_render)
  vbd_app_test(vbd_app.run_render_every_smoke RC 0
               ARGS run chain --frames 2 --quiet --out ${render_dir} --render-every 1
                    --summary-json ${render_dir}/summary.json
               REGEX "pictures: +2 PNG.*summary JSON:" FILE ${render_dir}/frame_0001.png
               CLEAN ${render_dir})
  vbd_app_test(vbd_app.render_dir_smoke RC 0
               ARGS render ${render_dir} --every 2 -o ${render_dir}/pictures --width 64 --height 48
               REGEX "rendered 1 of 2 frames \\(every 2\\)" FILE ${render_dir}/pictures/frame_0000.png)
  vbd_app_test(vbd_app.render_frame_smoke RC 0
               ARGS render ${render_dir}/frame_0001.obj -o ${render_dir}/one.png --view 0,1,0.2
               REGEX "0 triangles, 20 lines" FILE ${render_dir}/one.png)
  set_tests_properties(vbd_app.run_render_every_smoke PROPERTIES FIXTURES_SETUP vbd_render_frames)
  set_tests_properties(vbd_app.render_dir_smoke vbd_app.render_frame_smoke
                       PROPERTIES FIXTURES_REQUIRED vbd_render_frames)
  vbd_app_test(vbd_app.render_missing_file RC 1 ARGS render ${render_dir}/nosuchframe.obj
               REGEX "nosuchframe.obj: no such file")
  vbd_app_test(vbd_app.render_bad_option RC 2 ARGS render x.obj --width abc
               REGEX "--width: Value abc not in range 16 to 8192")
  vbd_app_test(vbd_app.render_every_needs_out RC 2 ARGS run beam --render-every 2
               REGEX "--render-every needs --out")
  set(vtu_dir ${CMAKE_CURRENT_BINARY_DIR}/smoke_vtu_frames)
  vbd_app_test(vbd_app.run_vtu_smoke RC 0
               ARGS run cloth_hang --frames 2 --quiet --format vtu --out ${vtu_dir}
               REGEX "frames written: 2 .*frame_0000.vtu.*collection: .*frames.pvd"
               FILE ${vtu_dir}/frames.pvd
               CLEAN ${vtu_dir})
endif()

# The engine-embedding examples (examples/) are added by the top-level CMakeLists.txt.
