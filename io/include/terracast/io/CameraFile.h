#pragma once
// The camera as JSON, in one place: view.camera.json (the camera of a rendered view,
// written by render --georef and the viewer, read back by --camera-file and the
// viewer's load-camera to reproduce the view exactly) and camera path files (render
// --path: a list of cameras in the same form, or orbit viewpoints).
//
//   geodetic  {"lat", "lon", "height", "heading"?, "pitch"?, "roll"?, "fov"?}
//   orbit     {"look_at": {"lat", "lon", "height"?}, "range", "heading"?, "pitch"?, "fov"?}
//
// degrees and metres as in GeodeticPose and OrbitPose; a camera file adds "size",
// "exaggeration", "earth", "refraction", "datasets", "crs", "height_unit", "image".

#include <optional>
#include <string>
#include <vector>

#include <terracast/core/Camera.h>
#include <terracast/core/CameraPlacement.h>
#include <terracast/core/Result.h>
#include <terracast/core/Terrain.h>
#include <terracast/core/World.h>
#include <terracast/io/Dataset.h>
#include <terracast/io/OutputSet.h>

namespace terracast::io {

/// What a camera file holds. The pose, fov, size and exaggeration reproduce the
/// view; datasets and CRS say what it was a view of.
struct CameraRecord {
    GeodeticPose pose;  ///< exactly the pose the camera was built from
    double fovDeg = 45;
    int width = 0;   ///< pixels
    int height = 0;  ///< pixels
    double exaggeration = 1;
    std::optional<EarthModel> earth;  ///< the view's Earth model (absent in older files)
    std::vector<std::string> datasets;
    std::string crsName;
    std::optional<int> epsg;
    std::string crsWkt;
    std::string heightUnit = "m";
    std::string image;  ///< the image file the camera rendered, if any
};

/// The record for a view of `dataset` cast against `terrain` (its exaggeration and
/// Earth model); the datasets become absolute paths.
CameraRecord cameraRecord(const Dataset& dataset, const Terrain& terrain, const GeodeticPose& pose,
                          double fovDeg, int width, int height);

/// The JSON document: the geodetic camera form plus "size" [W, H], "exaggeration",
/// "earth" ("round" or "flat"), "refraction", "datasets", "crs" {"name", "epsg",
/// "wkt"}, "height_unit", "image". Numbers round-trip exactly.
/// `indent` < 0: one line; `withWkt` false leaves the CRS WKT out (image metadata).
std::string cameraJson(const CameraRecord& record, int indent = 2, bool withWkt = true);

/// Writes cameraJson to `path` (writeTextFile: a safe temporary, then rename).
Status writeCameraFile(const std::string& path, const CameraRecord& record);

/// writeCameraFile into `outputs` (in place at outputs.commit()).
Status stageCameraFile(OutputSet& outputs, const std::string& path, const CameraRecord& record);

/// Reads a camera file (a regular file: never a FIFO or device; JSON of at most
/// kMaxTextInputBytes), or the camera in the metadata of an image terracast
/// rendered. Fails naming the file and what is wrong: not JSON, a camera path or an
/// orbit viewpoint instead of one geodetic camera, a field of the wrong type.
Result<CameraRecord> readCameraFile(const std::string& path);

/// Reads a camera path file: a JSON list of cameras, {"cameras": [...]}, or one
/// camera object (such as a view.camera.json), each geodetic or orbit; cameras
/// without "fov" get `defaultFovDeg`. At most 100 000 cameras. Fails naming the file
/// and the camera ("path.json: camera 3: missing \"lat\"").
Result<std::vector<CameraSpec>> readCameraPath(const std::string& path, double defaultFovDeg);

}  // namespace terracast::io
