#pragma once
// view.camera.json: the camera of a rendered view, written by render --georef and
// read back by --camera-file to reproduce the view exactly.

#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <terracast/core/Camera.h>
#include <terracast/io/Dataset.h>
#include <terracast/io/OutputSet.h>

#include "Options.h"

namespace terracast::app {

/// What a camera file holds. The pose, fov, size and exaggeration reproduce the
/// view; datasets and CRS say what it was a view of.
struct CameraRecord {
    GeodeticPose pose;  ///< exactly the pose the camera was built from
    double fovDeg = 45;
    int width = 0;
    int height = 0;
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
/// Earth model).
CameraRecord cameraRecord(const io::Dataset& dataset, const Terrain& terrain,
                          const GeodeticPose& pose, double fovDeg, int width, int height);

/// The JSON document: the --path camera form ("lat", "lon", "height", "heading",
/// "pitch", "roll", "fov") plus "size" [W, H], "exaggeration", "earth" ("round" or
/// "flat"), "refraction", "datasets", "crs" {"name", "epsg", "wkt"}, "height_unit",
/// "image". Numbers round-trip exactly.
/// `indent` < 0: one line; `withWkt` false leaves the CRS WKT out (image metadata).
std::string cameraJson(const CameraRecord& record, int indent = 2, bool withWkt = true);

/// Writes cameraJson to `path` (io::writeTextFile: a safe temporary, then rename);
/// throws UserError.
void writeCameraFile(const std::string& path, const CameraRecord& record);

/// writeCameraFile into `outputs` (in place at outputs.commit()); throws UserError.
void stageCameraFile(io::OutputSet& outputs, const std::string& path, const CameraRecord& record);

/// Reads a camera file (a regular file: never a FIFO or device; JSON of at most
/// io::kMaxTextInputBytes), or the camera in the metadata of an image terracast
/// rendered; throws UserError naming the file and what is wrong.
CameraRecord readCameraFile(const std::string& path);

/// The --camera-file option of render and pick.
struct CameraFileOption {
    std::string path;

    void add(CLI::App& cmd);
    /// With a file: its camera, and `view`'s --fov, --size, --exaggeration, --earth and
    /// --refraction set from it unless given on the command line; nullopt without a
    /// file. Throws
    /// UserError when combined with another way of placing the camera.
    std::optional<CameraSpec> apply(const CLI::App& cmd, ViewOptions& view) const;
};

}  // namespace terracast::app
