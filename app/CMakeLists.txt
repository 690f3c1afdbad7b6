file(GLOB TERRACAST_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/viewer/*.cpp)
# The viewer (app/viewer/: window, render worker, input, HUD, script runner) needs
# the GL layer (GLFW window) and Dear ImGui; its script parser does not.
file(GLOB TERRACAST_VIEWER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/viewer/*.cpp)
list(REMOVE_ITEM TERRACAST_VIEWER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/viewer/ViewerScript.cpp)
list(APPEND TERRACAST_VIEWER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/ViewCommand.cpp)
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
