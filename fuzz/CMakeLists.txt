# libFuzzer targets (TERRACAST_FUZZ=ON, clang only; scripts/fuzz builds and runs
# them). The libraries get -fsanitize=fuzzer-no-link through
# terracast_configure_target; each target links libFuzzer's main.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TERRACAST_FUZZ needs clang (CXX=clang++): libFuzzer is part of clang")
endif()

function(terracast_fuzz_target name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_link_libraries(${name} PRIVATE terracast_core terracast_io GDAL::GDAL TBB::tbb
    nlohmann_json::nlohmann_json CLI11::CLI11)
  terracast_configure_target(${name})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

terracast_fuzz_target(fuzz_cache_reader)
terracast_fuzz_target(fuzz_camera_path ${PROJECT_SOURCE_DIR}/app/Options.cpp)
terracast_fuzz_target(fuzz_color_ramp)
terracast_fuzz_target(fuzz_dem_loader)
terracast_fuzz_target(fuzz_viewer_script ${PROJECT_SOURCE_DIR}/app/viewer/ViewerScript.cpp)
