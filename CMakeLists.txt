cmake_minimum_required(VERSION 3.25)
project(terracast VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TERRACAST_WERROR "Treat warnings as errors (on in CI)" OFF)
option(TERRACAST_BUILD_TESTS "Build the Catch2 test suite" ON)
option(TERRACAST_WITH_GPU "Build the OpenGL start-point pass (EGL/GLFW)" ON)
option(TERRACAST_FUZZ "Build the libFuzzer targets in fuzz/ (clang only)" OFF)

# Executables find terracast's image module (libterracast_oiio.so, see io/CMakeLists.txt)
# through their RUNPATH, relative to themselves: build/app, build/tests, build/fuzz, ...
# all have it in build/lib.
set(CMAKE_BUILD_RPATH "$ORIGIN/../lib")

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(TerracastWarnings)

find_package(glm CONFIG REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(GDAL CONFIG REQUIRED)
find_package(OpenImageIO CONFIG REQUIRED)
# Debian 12's OpenImageIO config lists /usr/include/opencv4 even when OpenCV's
# headers are not installed; drop include paths that do not exist.
get_target_property(_oiio_includes OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
set(_oiio_existing)
foreach(_dir IN LISTS _oiio_includes)
  if(EXISTS "${_dir}")
    list(APPEND _oiio_existing "${_dir}")
  endif()
endforeach()
set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_existing}")
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
include(GeographicLibTarget)
# xxHash (libxxhash-dev): the cache files' block checksums.
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(gpu)
add_subdirectory(bench)
add_subdirectory(app)
if(TERRACAST_FUZZ)
  add_subdirectory(fuzz)
endif()

if(TERRACAST_BUILD_TESTS)
  find_package(Catch2 2 CONFIG REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
