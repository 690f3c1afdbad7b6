# Replays a frame dumped by `terracast bench --dump-frames` through the CPU cast with
# only terracast_core (no GDAL, no GL), for callgrind's instruction counts.
add_executable(terracast_castcost src/CastCost.cpp)
target_link_libraries(terracast_castcost PRIVATE terracast_core nlohmann_json::nlohmann_json)
terracast_configure_target(terracast_castcost)

# How two viewsheds agree, for scripts/bench-viewshed (terracast beside gdal_viewshed
# and GRASS r.viewshed).
add_executable(terracast_raster_agreement src/RasterAgreement.cpp)
target_link_libraries(terracast_raster_agreement PRIVATE GDAL::GDAL)
terracast_configure_target(terracast_raster_agreement)

# Peers for `terracast bench`: what a user would otherwise pick for CPU ray casting.
# Built when Embree 3 is installed (Debian: libembree-dev, installed by scripts/setup).
find_package(embree 3 CONFIG QUIET)
if(NOT embree_FOUND)
  message(STATUS "terracast: Embree 3 not found; the benchmark runs without its peer")
  return()
endif()
add_library(terracast_embree_peer STATIC src/EmbreePeer.cpp)
target_include_directories(terracast_embree_peer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(terracast_embree_peer PUBLIC terracast_core PRIVATE embree TBB::tbb)
terracast_configure_target(terracast_embree_peer)
