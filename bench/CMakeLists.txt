# terracast_framedump: a frame of `terracast bench --dump-frames`, written by the bench
# and read by terracast_castcost; core and terracast_files only (no GDAL, no GL).
add_library(terracast_framedump STATIC src/FrameDump.cpp)
target_include_directories(terracast_framedump PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(terracast_framedump PUBLIC terracast_core terracast_files
  PRIVATE nlohmann_json::nlohmann_json)
terracast_configure_target(terracast_framedump)

# Replays a frame dumped by `terracast bench --dump-frames` through the CPU cast with
# only terracast_core and terracast_files (no GDAL, no GL), for callgrind's
# instruction counts.
add_executable(terracast_castcost src/CastCost.cpp)
target_link_libraries(terracast_castcost PRIVATE terracast_framedump terracast_files terracast_core)
terracast_configure_target(terracast_castcost)

# terracast_bench: the harness of `terracast bench` (cameras, timing, peers, the
# report); the command only opens the dataset and prints.
add_library(terracast_bench STATIC src/BenchRun.cpp src/BenchReport.cpp)
target_include_directories(terracast_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(terracast_bench PUBLIC terracast_core terracast_framedump
  PRIVATE terracast_files nlohmann_json::nlohmann_json)
terracast_configure_target(terracast_bench)

# How two viewsheds agree, for scripts/bench-viewshed (terracast beside gdal_viewshed
# and GRASS r.viewshed).
add_executable(terracast_raster_agreement src/RasterAgreement.cpp)
target_link_libraries(terracast_raster_agreement PRIVATE GDAL::GDAL)
terracast_configure_target(terracast_raster_agreement)

# Peers for `terracast bench`: what a user would otherwise pick for CPU ray casting.
# Built when Embree 3 is installed (Debian: libembree-dev, installed by scripts/setup);
# without it openPeers (NoPeers.cpp) says so in the table.
find_package(embree 3 CONFIG QUIET)
if(NOT embree_FOUND)
  message(STATUS "terracast: Embree 3 not found; the benchmark runs without its peer")
  target_sources(terracast_bench PRIVATE src/NoPeers.cpp)
  return()
endif()
add_library(terracast_embree_peer STATIC src/EmbreePeer.cpp)
target_include_directories(terracast_embree_peer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(terracast_embree_peer PUBLIC terracast_core PRIVATE embree TBB::tbb)
terracast_configure_target(terracast_embree_peer)
target_sources(terracast_bench PRIVATE src/EmbreePeers.cpp)
target_link_libraries(terracast_bench PRIVATE terracast_embree_peer)
