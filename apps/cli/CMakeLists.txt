# vbd_cli (alias vbd::cli): the command lines of the `vbd` app and the benchmark programs,
# declared with CLI11 (header-only), with the project's error messages and help layout
# (vbd_cli/cli.hpp).
# Not part of the libraries: neither installed nor exported.
find_package(CLI11 2.1 CONFIG REQUIRED)
add_library(vbd_cli STATIC cli.cpp)
add_library(vbd::cli ALIAS vbd_cli)
target_include_directories(vbd_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# vbd::vbd for vbd::printable (escaped control characters in messages). CLI11 PUBLIC: the
# programs declare their options on a CLI::App.
target_link_libraries(vbd_cli PUBLIC vbd::vbd CLI11::CLI11 PRIVATE vbd_warnings)
