#include <terracast/io/ViewExport.h>

#include <filesystem>
#include <map>

#include <terracast/core/Picking.h>
#include <terracast/io/GeorefExport.h>
#include <terracast/io/ImageOutput.h>
#include <terracast/io/MappedFile.h>

namespace terracast::io {

namespace fs = std::filesystem;

CameraRecord viewRecord(const Dataset& dataset, const Terrain& terrain, const GeodeticPose& pose,
                        const Camera& camera, const std::string& image) {
    CameraRecord r =
        cameraRecord(dataset, terrain, pose, camera.fovYDeg, camera.width, camera.height);
    r.image = fs::path(image).filename().string();
    return r;
}

Status stageViewImage(OutputSet& outputs, const std::string& path, const Dataset& dataset,
                      const Terrain& terrain, const GeodeticPose& pose, const Camera& camera,
                      const RgbImage& image, const std::string& traversal) {
    const std::string cameraText =
        cameraJson(viewRecord(dataset, terrain, pose, camera, path), -1, false);
    const std::map<std::string, std::string> metadata{
        {"ImageDescription", cameraText},
        {"terracast:camera", cameraText},
        {"terracast:fov", std::to_string(camera.fovYDeg)},
        {"terracast:traversal", traversal}};
    const ImageGeotag geotag{pose.latDeg, pose.lonDeg, pose.heightMeters, pose.headingDeg};
    return stageRgbImage(outputs, path, image, metadata, &geotag);
}

Status stageViewGeoref(OutputSet& outputs, const std::string& imagePath, const Dataset& dataset,
                       const Terrain& terrain, const GeodeticPose& pose, const Camera& camera,
                       const HitBuffer& hits) {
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
    const fs::path tif = besideImage(imagePath, ".georef.tif");
    if (auto ok = stageGeorefRaster(outputs, tif, bands, metadata, dataset.info().heightUnit,
                                    dataset.geo().isGeographic());
        !ok)
        return ok;
    return stageCameraFile(outputs, besideImage(imagePath, ".camera.json").string(), record);
}

Status commitView(OutputSet& outputs) {
    if (auto ok = checkMappedFiles(); !ok) return ok;
    return outputs.commit();
}

}  // namespace terracast::io
