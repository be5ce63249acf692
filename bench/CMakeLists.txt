find_package(benchmark REQUIRED)  # bench_micro
# Each bench/bench_*.cpp is one program. Google Benchmark files define their own main
# (BENCHMARK_MAIN) or print CSV themselves.
file(GLOB VBD_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${VBD_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  # bench_cuda: against the device backend, CUDA's when built, else the OpenMP system's.
  set(device_backend)
  if(name STREQUAL "bench_cuda")
    if(TARGET vbd_cuda)
      set(device_backend vbd::cuda)
    elseif(TARGET vbd_cuda_omp)
      set(device_backend vbd::cuda_omp)
    else()
      continue()
    endif()
  endif()
  add_executable(${name} ${src})
  # Each program links what its #includes need: the core (vbd::vbd) and the command line
  # (vbd::cli, CLI11) for all but the Google Benchmark one; the reference solvers, pictures and
  # the tests' header-only fixtures only where used.
  if(name STREQUAL "bench_micro")
    target_link_libraries(${name} PRIVATE vbd::vbd benchmark::benchmark vbd_warnings)
  else()
    target_link_libraries(${name} PRIVATE ${device_backend} vbd::vbd vbd::cli vbd_warnings)
  endif()
  if(name MATCHES "^bench_(micro|convergence|incompressible)$")
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # fixtures/*.hpp
  endif()
  if(name MATCHES "^bench_(error_time|incompressible)$")
    target_link_libraries(${name} PRIVATE vbd::reference)  # vbd/reference/*.hpp
  endif()
  if(name STREQUAL "bench_error_time")
    target_link_libraries(${name} PRIVATE vbd::png)  # its log-log plots
    if(TARGET vbd_cholmod)
      target_link_libraries(${name} PRIVATE vbd_cholmod)  # TunedNewton's CHOLMOD factorization
    endif()
  endif()
endforeach()

if(VBD_BUILD_TESTS)
  # Smoke tests of the programs' command lines (CLI11, bench/common.hpp, vbd_cli/cli.hpp) and of tiny runs: they check
  # exit codes, messages and the files written, never timings. Label `bench`.
  enable_testing()
  set(VBD_BENCH_CHECK ${CMAKE_CURRENT_BINARY_DIR}/vbd_bench_check.cmake)
  file(WRITE ${VBD_BENCH_CHECK} [=[
string(REPLACE "|" ";" args "${ARGS}")
if(EXPECT_FILE)
  file(REMOVE "${EXPECT_FILE}")
endif()
execute_process(COMMAND "${EXE}" ${args} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc STREQUAL EXPECT_RC)
  message(FATAL_ERROR "${EXE} ${args}: exit code ${rc}, expected ${EXPECT_RC}")
endif()
if(NOT "${out}${err}" MATCHES "${EXPECT_REGEX}")
  message(FATAL_ERROR "${EXE} ${args}: output does not match '${EXPECT_REGEX}'")
endif()
if(EXPECT_FILE AND NOT EXISTS "${EXPECT_FILE}")
  message(FATAL_ERROR "${EXE} ${args}: did not write ${EXPECT_FILE}")
endif()
]=])
  # vbd_bench_test(NAME PROGRAM RC REGEX [FILE path] ARGS ...)
  function(vbd_bench_test name program rc regex)
    cmake_parse_arguments(T "" "FILE" "ARGS" ${ARGN})
    list(JOIN T_ARGS "|" joined)
    add_test(NAME bench.${name}
             COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:${program}> -DARGS=${joined}
                     -DEXPECT_RC=${rc} -DEXPECT_REGEX=${regex} -DEXPECT_FILE=${T_FILE}
                     -P ${VBD_BENCH_CHECK})
    set_tests_properties(bench.${name} PROPERTIES LABELS bench TIMEOUT 120)
  endfunction()

  set(out ${CMAKE_CURRENT_BINARY_DIR}/smoke)
  vbd_bench_test(vertex_update_tiny bench_vertex_update 0 "snh_box_clamped,125,320,4,double,1,1,"
                 FILE ${out}/vu.csv ARGS --sizes 125 --reals double --reps 1 --sweeps 1
                 --warmup 0 --threads 1 --csv ${out}/vu.csv)
  if(TARGET bench_cuda)
    vbd_bench_test(cuda_tiny bench_cuda 0 "(beams,cuda::CudaSolver,(cuda|omp),double,[0-9]+,[0-9]+,3,1,|no device)"
                   ARGS --scenes beams,ball,cloth --scale 0.05 --steps 1 --warmup 0 --iterations 3
                   --reals double --cpu --csv ${out}/cuda.csv)
  endif()
  vbd_bench_test(vertex_update_damped_cloth bench_vertex_update 0
                 "k_d = 0.01 s.*stvk_cloth_bending_pinned,25,"
                 FILE ${out}/vu_damped.csv ARGS --scene cloth --sizes 4 --reals float --reps 1
                 --sweeps 1 --warmup 1 --threads 1 --damping 0.01 --csv ${out}/vu_damped.csv)
  vbd_bench_test(memory_tiny bench_memory 0 "snh_box_clamped,27,[0-9]+,float,model:records,[0-9]+,.*snh_box_clamped,27,[0-9]+,float,library,[1-9][0-9]*,"
                 FILE ${out}/memory.csv ARGS --scene box --sizes 3 --reals float --steps 1
                 --csv ${out}/memory.csv)
  vbd_bench_test(memory_bad_scene bench_memory 2 "error: --scene: ball not in \\{box,cloth\\}"
                 ARGS --scene ball)
  vbd_bench_test(vertex_update_help bench_vertex_update 0 "^usage: bench_vertex_update" ARGS --help)
  vbd_bench_test(vertex_update_bad_sizes bench_vertex_update 2
                 "error: --sizes: expected a positive integer, got 'x'\nusage: "
                 ARGS --sizes 10,x)
  vbd_bench_test(vertex_update_bad_clock bench_vertex_update 2
                 "error: --clock: gpu not in {wall,cpu}" ARGS --clock gpu)
  vbd_bench_test(vertex_update_missing_value bench_vertex_update 2
                 "error: --reps: 1 required INT.* missing\nusage: " ARGS --sweeps 2 --reps)
  vbd_bench_test(vertex_update_unwritable_csv bench_vertex_update 1
                 "error: cannot write .*CTestTestfile.cmake/vu.csv"
                 ARGS --csv ${CMAKE_CURRENT_BINARY_DIR}/CTestTestfile.cmake/vu.csv)
  vbd_bench_test(convergence_tiny bench_convergence 0 "chebyshev_0.9,0.9,2,"
                 FILE ${out}/conv.csv ARGS --cells 2,1,1 --sweeps 2 --rhos 0.9 --csv ${out}/conv.csv)
  vbd_bench_test(convergence_bad_cells bench_convergence 2
                 "error: --cells: At least 3 required but received 2"
                 ARGS --cells 4,1)
  vbd_bench_test(convergence_bad_rho bench_convergence 2 "error: --rhos: expected a number in \\(0, 1\\), got '1.5'"
                 ARGS --rhos 0.5,1.5)
  vbd_bench_test(contact_tiny bench_contact 0 "cubes +1029 +1 " FILE ${out}/contact.csv
                 ARGS --cases cubes --steps 1 --warmup 0 --iterations 2 --ccd-interval 1
                 --csv ${out}/contact.csv)
  vbd_bench_test(contact_steps_per_case bench_contact 2
                 "error: --steps: expected one count per case" ARGS --cases cubes --steps 1,2)
  vbd_bench_test(contact_bad_case bench_contact 2
                 "error: --cases: cube not in {cloth64,cloth256,cubes}"
                 ARGS --cases cube)
  vbd_bench_test(skip_tiny bench_skip 0 "half_pinned,.*,sweep,27," FILE ${out}/skip.csv
                 ARGS --reps 1 --sweeps 1 --size 27 --cloth 2 --pairs control,half_pinned
                 --csv ${out}/skip.csv)
  vbd_bench_test(skip_bad_size bench_skip 2 "error: --size: expected an integer >= 8, got '3'"
                 ARGS --size 3)
  vbd_bench_test(skip_unknown_option bench_skip 2 "error: unknown option '--bogus'" ARGS --bogus)
  # CLI11's grammar (--name=VALUE, no value for a flag) and the suggestion for a near miss.
  vbd_bench_test(skip_equals_form bench_skip 2 "error: --size: expected an integer >= 8, got '3'"
                 ARGS --size=3)
  vbd_bench_test(skip_suggestion bench_skip 2
                 "error: unknown option '--sweep' \\(did you mean '--sweeps'\\?\\)" ARGS --sweep 2)
  vbd_bench_test(error_time_flag_value bench_error_time 2 "error: quick was given a disallowed flag override\nusage: "
                 ARGS --quick=1)
  vbd_bench_test(coloring_extra_argument bench_coloring 2 "error: unexpected argument '7'" ARGS 5 7)
  vbd_bench_test(error_time_bad_scene bench_error_time 2
                 "error: --scenes: beam not in {beam_sag,.*}"
                 ARGS --scenes beam)
  vbd_bench_test(error_time_bad_reps bench_error_time 2
                 "error: --reps: expected a positive integer, got '0'" ARGS --reps 0)
  vbd_bench_test(coloring_bad_limit bench_coloring 2
                 "error: max_vertices: expected a positive integer, got '1e6'" ARGS 1e6)
  vbd_bench_test(incompressible_tiny bench_incompressible 0 "0.4999999,5e\\+06,0,20,.*,6,6"
                 ARGS --sweeps 20 --nu 0.4999999 --coarse 0 --seconds 0.1)
  vbd_bench_test(incompressible_bad_nu bench_incompressible 2
                 "error: --nu: expected a number in \\[0, 0.5\\), got '0.5'" ARGS --nu 0.5)
endif()
