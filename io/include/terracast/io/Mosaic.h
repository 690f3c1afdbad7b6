#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <terracast/core/Result.h>

namespace terracast::io {

/// Closes a GDALDatasetH.
struct GdalDatasetCloser {
    void operator()(void* dataset) const;
};
using GdalDatasetPtr = std::unique_ptr<void, GdalDatasetCloser>;

/// The single raster a list of DEM files forms: the file itself, or an in-memory
/// VRT mosaic (GDALBuildVRT) of them, where files in another CRS than the first
/// were warped (bilinear) to the first's CRS and grid. Band 1 is the elevation.
///
/// A mosaic holds no source open: each file is opened once to be described, then
/// closed, and the VRT names it; GDAL opens the sources as they are read, through
/// its dataset pool (GDAL_MAX_DATASET_POOL_SIZE, sized from `ulimit -n` when not
/// set), so thousands of tiles need no more file descriptors than the pool holds.
struct Mosaic {
    /// /vsimem/ files holding the per-source VRTs (GDALBuildVRT refers to sources
    /// by name); unlinked last.
    struct MemFiles {
        std::vector<std::string> names;
        MemFiles() = default;
        MemFiles(MemFiles&& other) noexcept : names(std::move(other.names)) { other.names.clear(); }
        MemFiles& operator=(MemFiles&&) = delete;
        ~MemFiles();
    } memFiles;
    GdalDatasetPtr dataset;  ///< the raster to read
    std::string name;        ///< for messages: the file, or "FIRST (mosaic of N files)"
    int width = 0;
    int height = 0;
    std::array<double, 6> geoTransform{0, 1, 0, 0, 0, -1};  ///< GDAL's; pixel units if none
    std::string crsWkt;                                     ///< WKT2; empty without CRS
    std::optional<double> declaredNodata;                   ///< as the first source declares it
    std::optional<double> nodata;  ///< band 1 nodata of `dataset` (read as NaN)
    std::string heightUnit = "m";
    std::vector<std::string> notes;  ///< one-line warnings (warps, far-apart files)

    Mosaic() = default;
    Mosaic(Mosaic&&) noexcept = default;
    Mosaic& operator=(Mosaic&&) = delete;
    ~Mosaic();  ///< closes `dataset`, then unlinks `memFiles`
};

/// How GDAL should open `file`: `.zip` archives (local, virtual such as
/// `/vsicurl/.../N00E011.hgt.zip`, or `/vsizip/A.zip` itself) become
/// `/vsizip/ARCHIVE/MEMBER` for the raster member (a `.hgt.zip` holds one `.hgt`),
/// anything else is unchanged.
std::string gdalPathFor(const std::string& file);

/// Far-apart files: a mosaic whose files cover less than this fraction of its extent
/// (the bounding box of them all) gets a note listing each file's extent.
inline constexpr double kSparseMosaicWarnCoverage = 0.5;
/// ... and under this fraction (over 90 % of its samples outside every file) it is
/// an error suggesting one run per group of neighbouring files, unless allowed.
inline constexpr double kSparseMosaicErrorCoverage = 0.1;

/// How openMosaic treats far-apart files.
struct MosaicOptions {
    /// Build a mosaic under kSparseMosaicErrorCoverage anyway (with the note).
    bool allowSparse = false;
};

/// Opens `files` as one raster. Errors name the file: missing, a directory, not a
/// raster, no band, a CRS that does not mix with the first file's, a header that
/// declares more samples than an uncompressed file holds, ... The coverage check
/// runs on the files' extents before any sample is read, so a refused mosaic costs
/// no memory and leaves no cache.
Result<Mosaic> openMosaic(const std::vector<std::string>& files, const MosaicOptions& options = {});

/// "EPSG:4326", else the CRS name, else "an unknown CRS".
std::string crsLabel(const std::string& crsWkt);

}  // namespace terracast::io
