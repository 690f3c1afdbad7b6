#pragma once

#include <filesystem>
#include <map>
#include <string>

#include <terracast/core/Picking.h>
#include <terracast/core/Result.h>
#include <terracast/io/OutputSet.h>

namespace terracast::io {

/// "dir/view.png" → "dir/view.georef.tif" (and "view.camera.json" for suffix
/// ".camera.json"): a file beside an image, named after it.
std::filesystem::path besideImage(const std::filesystem::path& image, const std::string& suffix);

/// Writes a perspective view's per-pixel georeference as a GeoTIFF through GDAL:
/// the same size as the image, 4 Float64 bands "longitude", "latitude" (degrees,
/// WGS84 / EPSG:4326, GIS order), "elevation" (`elevationUnit`, not exaggerated)
/// and "distance" (metres from the camera), NaN (the declared nodata) for sky.
///
/// A perspective image has no geotransform, so the dataset has no CRS either
/// (GDAL and QGIS would place pixel indices as degrees): EPSG:4326 is recorded in
/// the metadata (LONLAT_CRS, and each band's own CRS item), with `metadata` (the
/// camera). `wgs84` false (a DEM without CRS): bands 1-2 hold world x/y in the
/// DEM's pixel units, and the metadata says so instead. Written by GDAL in a private
/// temporary directory beside `path`, checked (re-opened, read back) and renamed.
Status writeGeorefRaster(const std::filesystem::path& path, const GeorefBands& bands,
                         const std::map<std::string, std::string>& metadata,
                         const std::string& elevationUnit = "m", bool wgs84 = true);

/// writeGeorefRaster into `outputs`: written and checked, in place at outputs.commit().
Status stageGeorefRaster(OutputSet& outputs, const std::filesystem::path& path,
                         const GeorefBands& bands,
                         const std::map<std::string, std::string>& metadata,
                         const std::string& elevationUnit = "m", bool wgs84 = true);

}  // namespace terracast::io
