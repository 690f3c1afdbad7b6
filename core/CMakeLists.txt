# terracast_core: height field, pyramid, camera, camera controls, ray caster, shading,
# picking, measurement.
# No GDAL, no GL, no files: testable anywhere.
add_library(terracast_core STATIC
  src/HeightField.cpp
  src/MinMaxPyramid.cpp
  src/Camera.cpp
  src/DepthCompare.cpp
  src/RayCaster.cpp
  src/FrameCast.cpp
  src/FrameLoop.cpp
  src/Shading.cpp
  src/VoidFloor.cpp
  src/Voids.cpp
  src/ImageryLayer.cpp
  src/Picking.cpp
  src/CameraControls.cpp
  src/GeoCoordinates.cpp
  src/Measurement.cpp
  src/Wgs84.cpp
  src/GridGeography.cpp
  src/Globe.cpp
  src/EarthRays.cpp
  src/PrimaryEarthRays.cpp
  src/World.cpp
  src/Visibility.cpp
  src/Viewshed.cpp
  src/CurvedEarthFilter.cpp
  src/SightHorizon.cpp
  src/LargeBuffer.cpp
  src/Peaks.cpp
  src/Labels.cpp
  src/ViewshedOverlay.cpp
  src/CameraPlacement.cpp
  src/CameraFlight.cpp
)
target_include_directories(terracast_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(terracast_core PUBLIC glm::glm TBB::tbb PRIVATE GeographicLib::GeographicLib)
terracast_configure_target(terracast_core)
