find_package(GTest REQUIRED)
include(GoogleTest)
# tests/io/test_png.cpp writes PNG variants with libpng itself and checks chunk CRCs with zlib.
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)

# Every tests/**/test_*.cpp goes into one executable (one link, fast CI); tests/stress/ into a
# second one labelled `stress`, tests/hostile/ (bad input, faults: seconds in all) into a third
# labelled `hostile`. New test files need no edit here.
file(GLOB_RECURSE VBD_UNIT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
file(GLOB_RECURSE VBD_STRESS_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/stress/test_*.cpp)
file(GLOB_RECURSE VBD_HOSTILE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hostile/test_*.cpp)
list(REMOVE_ITEM VBD_UNIT_TEST_SOURCES ${VBD_STRESS_TEST_SOURCES} ${VBD_HOSTILE_TEST_SOURCES})
file(GLOB VBD_TEST_FIXTURES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/*.cpp)

add_executable(vbd_tests ${VBD_UNIT_TEST_SOURCES} ${VBD_TEST_FIXTURES})
target_include_directories(vbd_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vbd_tests PRIVATE vbd::vbd vbd::io vbd::scene vbd::reference GTest::gtest GTest::gtest_main vbd_warnings)
target_link_libraries(vbd_tests PRIVATE vbd::png PNG::PNG ZLIB::ZLIB)  # tests/io/test_png.cpp
if(TARGET vbd_cholmod)
  target_link_libraries(vbd_tests PRIVATE vbd_cholmod)  # TunedNewton's CHOLMOD factorization
endif()
# Small committed sample files of the IO tests (tests may run from any working directory).
target_compile_definitions(vbd_tests PRIVATE VBD_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/io/data")
gtest_discover_tests(vbd_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

if(VBD_STRESS_TEST_SOURCES AND VBD_BUILD_STRESS_TESTS)
  add_executable(vbd_stress_tests ${VBD_STRESS_TEST_SOURCES} ${VBD_TEST_FIXTURES})
  target_include_directories(vbd_stress_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(vbd_stress_tests PRIVATE vbd::vbd vbd::io vbd::scene vbd::reference GTest::gtest GTest::gtest_main vbd_warnings)
  gtest_discover_tests(vbd_stress_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS stress)
endif()

if(VBD_HOSTILE_TEST_SOURCES)
  add_executable(vbd_hostile_tests ${VBD_HOSTILE_TEST_SOURCES})
  target_include_directories(vbd_hostile_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(vbd_hostile_tests PRIVATE vbd::vbd vbd::io vbd::scene vbd::reference vbd::png GTest::gtest GTest::gtest_main vbd_warnings)
  gtest_discover_tests(vbd_hostile_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS hostile TIMEOUT 60)
endif()
# The app under hostile conditions (signals, stale output, unwritable summary): a shell script.
if(TARGET vbd_app AND NOT WIN32)
  add_test(NAME hostile.app COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hostile/app_hostile.sh
                                    $<TARGET_FILE:vbd_app> ${CMAKE_CURRENT_BINARY_DIR}/hostile_app)
  set_tests_properties(hostile.app PROPERTIES LABELS hostile TIMEOUT 120)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/install/CMakeLists.txt)
  add_subdirectory(install)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cuda/CMakeLists.txt)
  add_subdirectory(cuda)
endif()
