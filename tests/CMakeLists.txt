# One test executable, one file per module (tests/<layer>/Test<Module>.cpp).
file(GLOB TERRACAST_TEST_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
if(NOT TARGET terracast_gpu)
  # The viewer is built with the GL layer only.
  list(REMOVE_ITEM TERRACAST_TEST_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/app/TestViewer.cpp)
endif()
if(TARGET terracast_gpu)
  file(GLOB TERRACAST_GPU_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gpu/*.cpp)
  list(APPEND TERRACAST_TEST_SOURCES ${TERRACAST_GPU_TEST_SOURCES})
endif()
if(NOT TARGET terracast_embree_peer)
  list(REMOVE_ITEM TERRACAST_TEST_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/bench/TestEmbreePeer.cpp)
endif()
# The viewer's script parser is app code with no dependencies of its own.
list(APPEND TERRACAST_TEST_SOURCES ${PROJECT_SOURCE_DIR}/app/viewer/ViewerScript.cpp)
add_executable(terracast_tests main.cpp ${TERRACAST_TEST_SOURCES})
# core/src too: a few tests check core's internal headers (TestCurvedEarthFilter).
target_include_directories(terracast_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                                   ${PROJECT_SOURCE_DIR}/core/src)
target_link_libraries(terracast_tests PRIVATE terracast_core terracast_io terracast_frames terracast_bench Catch2::Catch2
  GDAL::GDAL OpenImageIO::OpenImageIO GeographicLib::GeographicLib nlohmann_json::nlohmann_json TBB::tbb)
if(TARGET terracast_gpu)
  target_link_libraries(terracast_tests PRIVATE terracast_gpu)
  target_compile_definitions(terracast_tests PRIVATE TERRACAST_HAVE_GPU=1)
endif()
if(TARGET terracast_embree_peer)
  target_link_libraries(terracast_tests PRIVATE terracast_embree_peer)
endif()
target_compile_definitions(terracast_tests PRIVATE
  TERRACAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  TERRACAST_BINARY="$<TARGET_FILE:terracast>")
add_dependencies(terracast_tests terracast)
terracast_configure_target(terracast_tests)

include(Catch)
# --warn NoTests: a ctest name that matches no case (CMake splits names at ";")
# fails instead of passing with nothing run.
catch_discover_tests(terracast_tests
  EXTRA_ARGS --warn NoTests
  PROPERTIES
  ENVIRONMENT "TERRACAST_SHARED_DATA=${PROJECT_SOURCE_DIR}/../shared/data"
  SKIP_RETURN_CODE 77)
