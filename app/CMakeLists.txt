file(GLOB TERRACAST_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(terracast ${TERRACAST_APP_SOURCES})
target_link_libraries(terracast PRIVATE terracast_core terracast_io CLI11::CLI11
  nlohmann_json::nlohmann_json TBB::tbb)
if(TARGET terracast_gpu)
  target_link_libraries(terracast PRIVATE terracast_gpu)
  target_compile_definitions(terracast PRIVATE TERRACAST_HAVE_GPU=1)
endif()
terracast_configure_target(terracast)
