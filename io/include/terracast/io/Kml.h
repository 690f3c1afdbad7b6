#pragma once

#include <filesystem>
#include <string>

#include <terracast/core/Camera.h>
#include <terracast/core/Result.h>
#include <terracast/io/OutputSet.h>

namespace terracast::io {

/// A KML PhotoOverlay: an image placed in Google Earth as seen from its camera.
struct PhotoOverlay {
    std::string name;
    std::string imageHref;  ///< the image, usually its file name relative to the KML
    GeodeticPose pose;      ///< the camera (heights: KML "absolute", above sea level)
    double fovYDeg = 45;    ///< vertical field of view
    int width = 1;          ///< image size in pixels (for the horizontal field of view)
    int height = 1;
    double nearMeters = 1000;  ///< where the photo is drawn along the view direction
};

/// The KML document: <Camera> (longitude, latitude, altitude, heading, tilt =
/// pitch + 90, roll; altitudeMode absolute), <ViewVolume> (left/right/bottom/top
/// half-angles from the vertical field of view and the aspect ratio), <Icon>.
std::string photoOverlayKml(const PhotoOverlay& overlay);

/// Writes photoOverlayKml to `path` (writeTextFile: a safe temporary, then rename).
Status writePhotoOverlayKml(const std::filesystem::path& path, const PhotoOverlay& overlay);

/// writePhotoOverlayKml into `outputs`, in place at outputs.commit().
Status stagePhotoOverlayKml(OutputSet& outputs, const std::filesystem::path& path,
                            const PhotoOverlay& overlay);

}  // namespace terracast::io
