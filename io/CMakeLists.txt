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
#   GeoTIFF output (OpenImageIO through terracast_oiio, GDAL), the ortho render and
#   view export.
file(GLOB TERRACAST_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
foreach(_source IN LISTS TERRACAST_FILES_SOURCES)
  list(REMOVE_ITEM TERRACAST_IO_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${_source})
endforeach()
add_library(terracast_io STATIC ${TERRACAST_IO_SOURCES})
target_include_directories(terracast_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(terracast_io
  PUBLIC terracast_core terracast_files
  PRIVATE GDAL::GDAL GeographicLib::GeographicLib TBB::tbb nlohmann_json::nlohmann_json
    ${CMAKE_DL_LIBS})
terracast_configure_target(terracast_io)

# terracast_oiio: every OpenImageIO call (oiio/OiioBackend.cpp behind src/ImageBackend.h),
#   a module terracast_io opens with dlopen on its first image: OpenImageIO's ~150
#   shared libraries cost 0.4 s at start-up, which commands without images skip.
#   It links OpenImageIO alone (none of our static libraries and their global state)
#   and lands in build/lib, which every executable's RUNPATH names ($ORIGIN/../lib).
#   terracast_io depends on it, so that `ninja terracast` builds it too.
add_library(terracast_oiio MODULE oiio/OiioBackend.cpp)
target_include_directories(terracast_oiio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src
  $<TARGET_PROPERTY:terracast_core,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(terracast_oiio PRIVATE OpenImageIO::OpenImageIO)
if(TERRACAST_SANITIZE STREQUAL "" AND NOT TERRACAST_FUZZ)
  # Everything it needs is linked (sanitizer runtimes are the executable's).
  target_link_options(terracast_oiio PRIVATE LINKER:--no-undefined)
endif()
set_target_properties(terracast_oiio PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
terracast_configure_target(terracast_oiio)
add_dependencies(terracast_io terracast_oiio)
