#pragma once
// Helpers shared by the io tests: temporary directories and small generated rasters.

#include <atomic>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <gdal.h>
#include <ogr_srs_api.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include <terracast/io/GdalError.h>

#include <TestData.h>

namespace terracast::test {

/// A fresh directory under the system temp dir, removed with its contents.
class TempDir {
  public:
    TempDir() {
        static std::atomic<int> counter{0};
        _path =
            std::filesystem::temp_directory_path() /
            ("terracast-io-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
        std::filesystem::remove_all(_path);
        std::filesystem::create_directories(_path);
    }
    ~TempDir() {
        std::error_code ec;
        std::filesystem::remove_all(_path, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    const std::filesystem::path& path() const { return _path; }
    std::string file(const std::string& name) const { return (_path / name).string(); }

  private:
    std::filesystem::path _path;
};

/// The Gabon SRTM tile's zip (../shared/data) copied into a test directory, and
/// the /vsizip/ path of its one member.
struct ZippedTile {
    std::filesystem::path zip;
    std::string member;
};
/// nullopt when the shared data is absent (dataFile has said SKIPPED).
inline std::optional<ZippedTile> copyZippedTile(const TempDir& dir) {
    const std::string zipped = dataFile("hgt/gabon/N00E011.hgt.zip");
    if (zipped.empty()) return std::nullopt;
    ZippedTile t;
    t.zip = dir.path() / "tiles.zip";
    std::filesystem::copy_file(zipped, t.zip);
    t.member = "/vsizip/" + t.zip.string() + "/N00E011.hgt";
    return t;
}

/// Writes a Float32 GeoTIFF of `width` x `height` row-major `values`. `epsg` 0: no
/// CRS; `geoTransform` null: none.
inline void writeGeoTiff(const std::string& path, int width, int height,
                         const std::vector<float>& values, int epsg, const double* geoTransform,
                         const double* nodata = nullptr) {
    io::ensureGdalRegistered();
    GDALDriverH driver = GDALGetDriverByName("GTiff");
    REQUIRE(driver);
    GDALDatasetH ds = GDALCreate(driver, path.c_str(), width, height, 1, GDT_Float32, nullptr);
    REQUIRE(ds);
    if (geoTransform) GDALSetGeoTransform(ds, const_cast<double*>(geoTransform));
    if (epsg) {
        OGRSpatialReferenceH srs = OSRNewSpatialReference(nullptr);
        OSRImportFromEPSG(srs, epsg);
        GDALSetSpatialRef(ds, srs);
        OSRDestroySpatialReference(srs);
    }
    GDALRasterBandH band = GDALGetRasterBand(ds, 1);
    if (nodata) GDALSetRasterNoDataValue(band, *nodata);
    REQUIRE(GDALRasterIO(band, GF_Write, 0, 0, width, height, const_cast<float*>(values.data()),
                         width, height, GDT_Float32, 0, 0) == CE_None);
    GDALClose(ds);
}

/// Collects OpenOptions::warn lines.
struct Warnings {
    std::vector<std::string> lines;
    std::function<void(const std::string&)> sink() {
        return [this](const std::string& line) { lines.push_back(line); };
    }
    bool contains(const std::string& text) const {
        for (const auto& l : lines)
            if (l.find(text) != std::string::npos) return true;
        return false;
    }
};

}  // namespace terracast::test
