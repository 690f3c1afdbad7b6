file(GLOB TERRACAST_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# The viewer needs the GL layer (GLFW window) and Dear ImGui.
set(TERRACAST_VIEWER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/Viewer.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/ViewCommand.cpp)
if(NOT TARGET terracast_gpu)
  list(REMOVE_ITEM TERRACAST_APP_SOURCES ${TERRACAST_VIEWER_SOURCES})
endif()
add_executable(terracast ${TERRACAST_APP_SOURCES})
target_link_libraries(terracast PRIVATE terracast_core terracast_io terracast_frames terracast_bench CLI11::CLI11
  nlohmann_json::nlohmann_json TBB::tbb)
if(TARGET terracast_gpu)
  # Debian's libimgui-dev ships a pkg-config file (no CMake package); its static
  # library holds the GLFW and OpenGL 3 backends.
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
  find_package(glfw3 CONFIG REQUIRED)
  find_package(OpenGL REQUIRED COMPONENTS OpenGL)
  target_link_libraries(terracast PRIVATE terracast_gpu PkgConfig::IMGUI glfw OpenGL::OpenGL
    ${CMAKE_DL_LIBS})
  target_compile_definitions(terracast PRIVATE TERRACAST_HAVE_GPU=1)
endif()
terracast_configure_target(terracast)
