# terracast_io: DEM loading and mosaics (GDAL), cache files, image and GeoTIFF output.
file(GLOB TERRACAST_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(terracast_io STATIC ${TERRACAST_IO_SOURCES})
target_include_directories(terracast_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(terracast_io
  PUBLIC terracast_core
  PRIVATE GDAL::GDAL OpenImageIO::OpenImageIO GeographicLib::GeographicLib TBB::tbb PkgConfig::XXHASH
    nlohmann_json::nlohmann_json)
terracast_configure_target(terracast_io)
