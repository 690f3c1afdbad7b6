# Two libraries under io/, one namespace (terracast::io):
# terracast_files: how terracast reads and writes files of its own, with no GDAL or
#   OpenImageIO: safe staging and output sets, text inputs, mapped caches
#   (MappedCache.h) and the DEM cache format. terracast_castcost links it alone.
set(TERRACAST_FILES_SOURCES
  src/BlockChecksum.cpp
  src/CacheDirectory.cpp
  src/CacheFile.cpp
  src/InputFile.cpp
  src/Limits.cpp
  src/MappedCache.cpp
  src/MappedFile.cpp
  src/OutputSet.cpp
  src/StagedFile.cpp
  src/TempRegistry.cpp
  src/TextFile.cpp
)
add_library(terracast_files STATIC ${TERRACAST_FILES_SOURCES})
target_include_directories(terracast_files PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(terracast_files PUBLIC terracast_core PRIVATE TBB::tbb PkgConfig::XXHASH)
terracast_configure_target(terracast_files)

# terracast_io: DEM loading and mosaics (GDAL), imagery, georeference, image and
#   GeoTIFF output (OpenImageIO, GDAL), the ortho render and view export.
file(GLOB TERRACAST_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
foreach(_source IN LISTS TERRACAST_FILES_SOURCES)
  list(REMOVE_ITEM TERRACAST_IO_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${_source})
endforeach()
add_library(terracast_io STATIC ${TERRACAST_IO_SOURCES})
target_include_directories(terracast_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(terracast_io
  PUBLIC terracast_core terracast_files
  PRIVATE GDAL::GDAL OpenImageIO::OpenImageIO GeographicLib::GeographicLib TBB::tbb
    nlohmann_json::nlohmann_json)
terracast_configure_target(terracast_io)
