# Examples of embedding vbd in an engine (docs/embedding.md), built with the tests or the apps
# and run as tests: they exit non-zero when what they demonstrate does not hold. They link the
# core library alone (vbd::vbd), so they build without the apps' packages.
add_executable(vbd_engine_loop engine_loop.cpp)
target_link_libraries(vbd_engine_loop PRIVATE vbd::vbd vbd_warnings)
find_package(Threads REQUIRED)
target_link_libraries(vbd_engine_loop PRIVATE Threads::Threads)
if(VBD_BUILD_TESTS)
  add_test(NAME example.engine_loop COMMAND vbd_engine_loop 120 2)
  set_tests_properties(example.engine_loop PROPERTIES LABELS example TIMEOUT 300)
endif()
