#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <terracast/core/GeoReference.h>
#include <terracast/core/MinMaxPyramid.h>
#include <terracast/core/Result.h>
#include <terracast/core/Terrain.h>
#include <terracast/core/World.h>

namespace terracast::io {
using terracast::Result;
using terracast::Status;

/// How a dataset is opened.
struct OpenOptions {
    /// Cache directory; default $XDG_CACHE_HOME/terracast, else ~/.cache/terracast,
    /// else $TMPDIR/terracast-cache-<uid> (see CacheDirectory.h).
    std::optional<std::filesystem::path> cacheDir;
    bool useCache = true;  ///< false: --no-cache, everything in memory
    int pyramidTileLog2 = kDefaultPyramidTileLog2;
    /// Progress bar on stderr when it is a terminal and the work takes over ~1 s.
    bool showProgress = true;
    /// One-line notices (e.g. "tile X is in EPSG:32632, warped to EPSG:4326").
    std::function<void(const std::string&)> warn;
    /// --fill-voids: > 0 fills voids from valid samples within this many cells
    /// (GDAL FillNodata, as gdal_fillnodata -md) when the samples are read; part of
    /// the cache's name and fingerprint, so filled and unfilled caches coexist.
    double fillVoidsCells = 0;
    /// Build a mosaic of far-apart files (under 10 % of its extent covered) anyway
    /// instead of failing (see openMosaic, kSparseMosaicErrorCoverage).
    bool allowSparseMosaic = false;
};

/// What `terracast info` reports about the dataset some files form.
struct DatasetInfo {
    std::vector<std::string> sources;
    int width = 0;   ///< samples
    int height = 0;  ///< samples
    bool hasCrs = false;
    std::string crsName;      ///< e.g. "WGS 84" (empty without CRS)
    std::optional<int> epsg;  ///< when the CRS has an EPSG identification
    int epsgConfidence = 0;   ///< 100 when declared; EPSG-database match confidence (%) otherwise
    std::string crsWkt;
    bool geographicCrs = false;  ///< degrees (SRTM, EPSG:4326) vs projected metres
    std::array<double, 6> geoTransform{0, 1, 0, 0, 0, -1};  ///< GDAL convention
    double pixelSizeX = 1;                                  ///< CRS units per pixel (positive)
    double pixelSizeY = 1;                                  ///< CRS units per pixel (positive)
    std::array<double, 4> extentCrs{};     ///< minX, minY, maxX, maxY (pixel edges)
    std::array<double, 4> extentLonLat{};  ///< minLon, minLat, maxLon, maxLat (WGS84)
    double minHeight = 0;
    double maxHeight = 0;
    std::optional<double> nodata;  ///< declared nodata value of the first source
    double nodataFraction = 0;     ///< fraction of samples that are holes (nodata or NaN)
    std::string heightUnit = "m";
    std::string cachePath;       ///< empty with --no-cache, or when no cache could be saved
    bool cacheHit = false;       ///< true when an existing cache was mapped
    bool cacheWritable = false;  ///< whether new caches (imagery) may go beside it
    double prepareSeconds = 0;   ///< load + cache + pyramid
};

/// An opened elevation dataset: a memory-mapped (or in-memory) height field with
/// its min/max pyramid, georeference and description. Move-only.
class Dataset {
  public:
    /// Opens the mosaic that `files` form (GDAL: GeoTIFF, .hgt, .hgt.zip, DTED,
    /// ASCII grid, VRT, ...; local paths or GDAL virtual ones such as
    /// /vsizip/A.zip/N00E011.hgt or /vsicurl/URL). First open converts it to a cache
    /// file; later opens map the cache. Never throws; errors name the file and the
    /// problem.
    static Result<Dataset> open(const std::vector<std::string>& files, const OpenOptions& options);

    Dataset(Dataset&&) noexcept;
    Dataset& operator=(Dataset&&) noexcept;
    ~Dataset();

    const HeightField& heights() const;
    const MinMaxPyramid& pyramid() const;
    const DatasetInfo& info() const;
    /// lon/lat/height ↔ world (see GridFrame); for a DEM without CRS, "lon/lat"
    /// are pixel-unit world coordinates.
    const GeoReference& geo() const;
    /// Grid ↔ map frame (the flat Earth's world frame) for the given exaggeration.
    GridFrame gridFrame(double exaggeration) const;
    /// The round Earth of the grid, built on first use (a few thousand PROJ calls
    /// for a grid that is not a plain lon/lat grid); null for a DEM without CRS.
    const Globe* globe() const;
    /// What a view casts against: samples, pyramid, map frame and, on the round
    /// Earth, the Globe and refraction. A DEM without CRS is always flat.
    Terrain terrain(double exaggeration, const EarthModel& earth = {}) const;
    /// The world frame of a view cast against `terrain` (from terrain()).
    World world(const Terrain& terrain) const;
    /// Height of the terrain surface (the two-triangle surface of DESIGN.md) at a
    /// lon/lat, in the DEM unit; nullopt outside the grid or in a hole.
    std::optional<double> heightAt(double lonDeg, double latDeg) const;

    struct Impl;

  private:
    explicit Dataset(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> _impl;
};

}  // namespace terracast::io
