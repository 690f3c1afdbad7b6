#include "ViewExport.h"

#include <filesystem>
#include <map>

#include <terracast/core/Picking.h>
#include <terracast/io/GeorefExport.h>
#include <terracast/io/ImageOutput.h>
#include <terracast/io/MappedFile.h>

#include "Options.h"

namespace terracast::app {

namespace fs = std::filesystem;

CameraRecord viewRecord(const io::Dataset& dataset, const Terrain& terrain,
                        const GeodeticPose& pose, const Camera& camera, const std::string& image) {
    CameraRecord r =
        cameraRecord(dataset, terrain, pose, camera.fovYDeg, camera.width, camera.height);
    r.image = fs::path(image).filename().string();
    return r;
}

void stageViewImage(io::OutputSet& outputs, const std::string& path, const io::Dataset& dataset,
                    const Terrain& terrain, const GeodeticPose& pose, const Camera& camera,
                    const RgbImage& image, const std::string& traversal) {
    const std::string cameraText =
        cameraJson(viewRecord(dataset, terrain, pose, camera, path), -1, false);
    const std::map<std::string, std::string> metadata{
        {"ImageDescription", cameraText},
        {"terracast:camera", cameraText},
        {"terracast:fov", std::to_string(camera.fovYDeg)},
        {"terracast:traversal", traversal}};
    const io::ImageGeotag geotag{pose.latDeg, pose.lonDeg, pose.heightMeters, pose.headingDeg};
    if (auto ok = io::stageRgbImage(outputs, path, image, metadata, &geotag); !ok)
        throw UserError{ok.error()};
}

void stageViewGeoref(io::OutputSet& outputs, const std::string& imagePath,
                     const io::Dataset& dataset, const Terrain& terrain, const GeodeticPose& pose,
                     const Camera& camera, const HitBuffer& hits) {
    const CameraRecord record = viewRecord(dataset, terrain, pose, camera, imagePath);
    const GeorefBands bands = georefBands(terrain, dataset.world(terrain), camera, hits);
    const std::map<std::string, std::string> metadata{
        {"CAMERA", cameraJson(record, -1, false)},
        {"DEM_CRS", dataset.info().crsWkt},
        {"ELEVATION", "terrain surface height, not exaggerated, unit " + dataset.info().heightUnit},
        {"DISTANCE", "metres from the camera to the point, heights not exaggerated"},
        {"EARTH", terrain.round()
                      ? "round (WGS84), refraction " + std::to_string(terrain.refraction)
                      : "flat (the DEM's map plane)"},
        {"IMAGE", record.image}};
    const fs::path tif = io::besideImage(imagePath, ".georef.tif");
    if (auto ok = io::stageGeorefRaster(outputs, tif, bands, metadata, dataset.info().heightUnit,
                                        dataset.geo().isGeographic());
        !ok)
        throw UserError{ok.error()};
    stageCameraFile(outputs, io::besideImage(imagePath, ".camera.json").string(), record);
}

void commitView(io::OutputSet& outputs) {
    if (auto ok = io::checkMappedFiles(); !ok) throw UserError{ok.error()};
    if (auto ok = outputs.commit(); !ok) throw UserError{ok.error()};
}

}  // namespace terracast::app
