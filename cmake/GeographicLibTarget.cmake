# Debian's GeographicLib ships only a find module (no package config), so wrap
# what it finds in an imported target like the other dependencies.
list(APPEND CMAKE_MODULE_PATH /usr/share/cmake/geographiclib /usr/share/cmake/GeographicLib)
find_package(GeographicLib MODULE REQUIRED)
if(NOT TARGET GeographicLib::GeographicLib)
  add_library(GeographicLib::GeographicLib UNKNOWN IMPORTED)
  set_target_properties(GeographicLib::GeographicLib PROPERTIES
    IMPORTED_LOCATION "${GeographicLib_LIBRARIES}"
    INTERFACE_INCLUDE_DIRECTORIES "${GeographicLib_INCLUDE_DIRS}")
endif()
