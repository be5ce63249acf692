# Packaging tests (label `install`): the library is usable the two ways README.md gives
# (find_package and add_subdirectory), each library with only its own dependencies.
#
#   install_vbd                 cmake --install of this build tree into a scratch prefix
#   install_consumer_package    tests/install/consumer finds it with find_package(vbd CONFIG
#                               REQUIRED [COMPONENTS io scene reference]) and builds and runs
#                               a program for each library
#   install_consumer_core       the same project, core only, configured so that assimp cannot
#                               be found (CMAKE_DISABLE_FIND_PACKAGE_assimp): find_package(vbd)
#                               still succeeds, without vbd::io and vbd::scene
#   install_consumer_subdir     the same project pulls the source tree in with add_subdirectory
#
# They configure and build tests/install/consumer with `ctest --build-and-test` and run its
# tests (one per program) with ctest, so they need nothing beyond what this build already
# found (no download).
#
# And (label `deps`): deps.<program> checks that a program that only simulates has no assimp,
# libpng or Eigen code in it (check_linked.cmake: readelf -d and nm -C).

set(VBD_INSTALL_TEST_PREFIX ${CMAKE_CURRENT_BINARY_DIR}/prefix)
set(VBD_CONSUMER_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/consumer)

# Settings the consumer builds inherit so that they match this build (same compiler, same
# flags: a sanitized static libvbd needs a sanitized link, for one).
set(VBD_CONSUMER_OPTIONS
  -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
  "-DCMAKE_CXX_FLAGS=${CMAKE_CXX_FLAGS}"
  "-DCMAKE_EXE_LINKER_FLAGS=${CMAKE_EXE_LINKER_FLAGS}")
if(CMAKE_CXX_COMPILER_LAUNCHER)
  list(APPEND VBD_CONSUMER_OPTIONS "-DCMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}")
endif()
if(CMAKE_BUILD_TYPE)
  list(APPEND VBD_CONSUMER_OPTIONS -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE})
endif()
if(DEFINED CMAKE_MAKE_PROGRAM)
  list(APPEND VBD_CONSUMER_OPTIONS -DCMAKE_MAKE_PROGRAM=${CMAKE_MAKE_PROGRAM})
endif()

set(VBD_CONSUMER_GENERATOR_ARGS --build-generator ${CMAKE_GENERATOR})
if(CMAKE_GENERATOR_PLATFORM)
  list(APPEND VBD_CONSUMER_GENERATOR_ARGS --build-generator-platform ${CMAKE_GENERATOR_PLATFORM})
endif()
if(CMAKE_GENERATOR_TOOLSET)
  list(APPEND VBD_CONSUMER_GENERATOR_ARGS --build-generator-toolset ${CMAKE_GENERATOR_TOOLSET})
endif()

# (a) install into the scratch prefix (emptied first, so a stale install cannot pass).
add_test(NAME install_vbd
  COMMAND ${CMAKE_COMMAND}
    -DVBD_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DVBD_PREFIX=${VBD_INSTALL_TEST_PREFIX}
    -DVBD_CONFIG=$<CONFIG>
    -DVBD_LIBDIR=${CMAKE_INSTALL_LIBDIR}
    -DVBD_INCLUDEDIR=${CMAKE_INSTALL_INCLUDEDIR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_install.cmake)
set_tests_properties(install_vbd PROPERTIES
  FIXTURES_SETUP vbd_installed
  LABELS install
  TIMEOUT 120)

# The consumer's tests: one per program it built.
set(VBD_CONSUMER_TEST_COMMAND
  --test-command ${CMAKE_CTEST_COMMAND} --output-on-failure -C $<CONFIG>)
# The components this build installs that the consumer asks for by name and builds a program
# for (comma-separated: a list would split the command line).
set(VBD_CONSUMER_COMPONENTS io,scene)
if(TARGET vbd_reference)
  string(APPEND VBD_CONSUMER_COMPONENTS ",reference")
endif()
# readelf and nm (ELF binaries): the consumer's simulate-only program is checked too.
set(VBD_CHECK_LINKED_OPTION)
if(CMAKE_READELF AND CMAKE_NM AND NOT APPLE AND NOT WIN32)
  set(VBD_CHECK_LINKED_OPTION -DVBD_CHECK_LINKED=${CMAKE_CURRENT_SOURCE_DIR}/check_linked.cmake)
endif()

add_test(NAME install_consumer_package
  COMMAND ${CMAKE_CTEST_COMMAND}
    --build-and-test ${VBD_CONSUMER_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/consumer-package
    ${VBD_CONSUMER_GENERATOR_ARGS}
    --build-config $<CONFIG>
    --build-noclean
    --build-options ${VBD_CONSUMER_OPTIONS}
      -DVBD_CONSUMER_MODE=package
      -DVBD_CONSUMER_PARTS=all
      -DVBD_CONSUMER_COMPONENTS=${VBD_CONSUMER_COMPONENTS}
      ${VBD_CHECK_LINKED_OPTION}
      -DCMAKE_PREFIX_PATH=${VBD_INSTALL_TEST_PREFIX}
      -DVBD_EXPECTED_PREFIX=${VBD_INSTALL_TEST_PREFIX}
      -DCMAKE_FIND_PACKAGE_NO_PACKAGE_REGISTRY=ON
      -DVBD_EXPECTED_VERSION=${PROJECT_VERSION}
    ${VBD_CONSUMER_TEST_COMMAND})
set_tests_properties(install_consumer_package PROPERTIES
  FIXTURES_REQUIRED vbd_installed
  LABELS install
  TIMEOUT 600)

# A user of the core alone where assimp is not installed: find_package(vbd) must not need it.
add_test(NAME install_consumer_core
  COMMAND ${CMAKE_CTEST_COMMAND}
    --build-and-test ${VBD_CONSUMER_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/consumer-core
    ${VBD_CONSUMER_GENERATOR_ARGS}
    --build-config $<CONFIG>
    --build-noclean
    --build-options ${VBD_CONSUMER_OPTIONS}
      -DVBD_CONSUMER_MODE=package
      -DVBD_CONSUMER_PARTS=core
      -DCMAKE_DISABLE_FIND_PACKAGE_assimp=ON
      ${VBD_CHECK_LINKED_OPTION}
      -DCMAKE_PREFIX_PATH=${VBD_INSTALL_TEST_PREFIX}
      -DVBD_EXPECTED_PREFIX=${VBD_INSTALL_TEST_PREFIX}
      -DCMAKE_FIND_PACKAGE_NO_PACKAGE_REGISTRY=ON
      -DVBD_EXPECTED_VERSION=${PROJECT_VERSION}
    ${VBD_CONSUMER_TEST_COMMAND})
set_tests_properties(install_consumer_core PROPERTIES
  FIXTURES_REQUIRED vbd_installed
  LABELS install
  TIMEOUT 300)

# (b) add_subdirectory on the source tree: builds its own copy of the library (tests, apps and
# benchmarks must default to OFF there; the consumer checks that they did).
add_test(NAME install_consumer_subdir
  COMMAND ${CMAKE_CTEST_COMMAND}
    --build-and-test ${VBD_CONSUMER_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/consumer-subdir
    ${VBD_CONSUMER_GENERATOR_ARGS}
    --build-config $<CONFIG>
    --build-noclean
    --build-options ${VBD_CONSUMER_OPTIONS}
      -DVBD_CONSUMER_MODE=subdirectory
      -DVBD_SOURCE_DIR=${PROJECT_SOURCE_DIR}
      -DVBD_WITH_OPENMP=${VBD_WITH_OPENMP}
      -DVBD_WITH_FCL=${VBD_WITH_FCL}
      -DVBD_WITH_ASSIMP=${VBD_WITH_ASSIMP}
      -DVBD_CONSUMER_PARTS=all
      ${VBD_CHECK_LINKED_OPTION}
    ${VBD_CONSUMER_TEST_COMMAND})
set_tests_properties(install_consumer_subdir PROPERTIES
  LABELS install
  TIMEOUT 900)

# (c) programs of this build that only simulate: no assimp, libpng or Eigen code in them.
if(CMAKE_READELF AND CMAKE_NM AND NOT APPLE AND NOT WIN32)
  set(VBD_SIMULATE_ONLY_PROGRAMS)
  if(TARGET vbd_engine_loop)
    list(APPEND VBD_SIMULATE_ONLY_PROGRAMS vbd_engine_loop)
  endif()
  # bench/ is added after tests/: its targets are not defined yet, but will be.
  if(VBD_BUILD_BENCHMARKS)
    list(APPEND VBD_SIMULATE_ONLY_PROGRAMS bench_vertex_update)
  endif()
  foreach(program ${VBD_SIMULATE_ONLY_PROGRAMS})
    add_test(NAME deps.${program}
      COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:${program}>
              -DREADELF=${CMAKE_READELF} -DNM=${CMAKE_NM}
              -P ${CMAKE_CURRENT_SOURCE_DIR}/check_linked.cmake)
    set_tests_properties(deps.${program} PROPERTIES LABELS deps TIMEOUT 120)
  endforeach()
endif()
