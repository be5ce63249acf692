# vbd_png (alias vbd::png): PNG pictures through libpng, for the programs that draw or check
# them: the `vbd` app (render), bench_error_time and the tests of this code. Not part of the
# libraries: not installed, not exported, so the installed vbd package and every program that
# only simulates need no libpng (third_party_notes.md). Static: nothing to install beside the
# programs that use it.
find_package(PNG REQUIRED)
add_library(vbd_png STATIC png.cpp)
add_library(vbd::png ALIAS vbd_png)
target_include_directories(vbd_png PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# vbd::vbd for vbd::InvalidInput, vbd::io for read_input_file (the regular-file and size checks
# every reader shares). libpng stays out of the header: PRIVATE.
target_link_libraries(vbd_png PUBLIC vbd::vbd PRIVATE vbd::io PNG::PNG vbd_warnings)
