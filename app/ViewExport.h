#pragma once
// Writing a rendered view: what `render -o FILE [--georef]` writes and what the
// viewer's snapshot key writes, from one place.

#include <string>

#include <terracast/core/Camera.h>
#include <terracast/core/Renderer.h>
#include <terracast/core/Terrain.h>
#include <terracast/io/Dataset.h>

#include "CameraFile.h"

namespace terracast::app {

/// The camera record of a view, as the camera file, the image metadata and the
/// georeferenced raster carry it; `image` is the file it was rendered to.
CameraRecord viewRecord(const io::Dataset& dataset, const Terrain& terrain,
                        const GeodeticPose& pose, const Camera& camera, const std::string& image);

/// Writes the shaded view to `path` (format by extension) with the camera as JSON
/// in the text metadata every format keeps (ImageDescription, terracast:camera),
/// and the GPS position and view direction as EXIF GPS tags where the format has
/// them (JPEG). Temporary name, then rename. Throws UserError.
void writeViewImage(const std::string& path, const io::Dataset& dataset, const Terrain& terrain,
                    const GeodeticPose& pose, const Camera& camera, const RgbImage& image,
                    const std::string& traversal);

/// Writes IMAGE.georef.tif (per pixel: longitude, latitude, elevation, distance;
/// Float64, NaN for sky) and IMAGE.camera.json beside the image `imagePath`.
/// Throws UserError.
void writeViewGeoref(const std::string& imagePath, const io::Dataset& dataset,
                     const Terrain& terrain, const GeodeticPose& pose, const Camera& camera,
                     const HitBuffer& hits);

}  // namespace terracast::app
