#pragma once
// Writing a rendered view: what `render -o FILE [--georef]` writes and what the
// viewer's snapshot key writes, from one place.

#include <string>

#include <terracast/core/Camera.h>
#include <terracast/core/FrameCast.h>
#include <terracast/core/Result.h>
#include <terracast/core/Shading.h>
#include <terracast/core/Terrain.h>
#include <terracast/io/CameraFile.h>
#include <terracast/io/Dataset.h>
#include <terracast/io/OutputSet.h>

namespace terracast::io {

/// The camera record of a view, as the camera file, the image metadata and the
/// georeferenced raster carry it; `image` is the file it was rendered to.
CameraRecord viewRecord(const Dataset& dataset, const Terrain& terrain, const GeodeticPose& pose,
                        const Camera& camera, const std::string& image);

/// Stages the shaded view at `path` (format by extension) into `outputs`, with the
/// camera as JSON in the text metadata every format keeps (ImageDescription,
/// terracast:camera), and the GPS position and view direction as EXIF GPS tags
/// where the format has them (JPEG). Written and checked now, in place at
/// commitView.
Status stageViewImage(OutputSet& outputs, const std::string& path, const Dataset& dataset,
                      const Terrain& terrain, const GeodeticPose& pose, const Camera& camera,
                      const RgbImage& image, const std::string& traversal);

/// Stages IMAGE.georef.tif (per pixel: longitude, latitude, elevation, distance;
/// Float64, NaN for sky) and IMAGE.camera.json beside the image `imagePath` into
/// `outputs`.
Status stageViewGeoref(OutputSet& outputs, const std::string& imagePath, const Dataset& dataset,
                       const Terrain& terrain, const GeodeticPose& pose, const Camera& camera,
                       const HitBuffer& hits);

/// Puts a view's outputs in place, all or none, once the mapped caches they were
/// computed from are known to be intact (checkMappedFiles: a cache truncated or
/// rewritten meanwhile discards them).
Status commitView(OutputSet& outputs);

}  // namespace terracast::io
