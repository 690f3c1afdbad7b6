#pragma once
// Imagery draped over a DEM (DESIGN.md's data flow: imagery ──GDAL warp to the DEM
// extent──► RGB cache): each source's bands chosen (ImageryBands), stretched
// (ImageryStretch), warped to the DEM's CRS over its extent (ImageryWarp) and cached
// (ImageryCache, on MappedCache.h) beside the DEM's cache. The layers it gives are
// core's ImageryLayer views, which the shading composites.

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <terracast/core/ImageryLayer.h>
#include <terracast/core/Result.h>
#include <terracast/io/Dataset.h>

namespace terracast::io {

/// How imagery is read.
struct ImageryLoadOptions {
    /// 1-based source bands: 1 (grey), 2 (grey + alpha), 3 (R, G, B) or 4 (R, G, B,
    /// alpha). Empty: the bands whose colour interpretation is red/green/blue(/alpha),
    /// else bands 1, 2, 3, else band 1 as grey. A paletted band is expanded to RGBA.
    std::vector<int> bands;
    /// Bands wider than 8 bits are stretched per band from this percentile to that
    /// one of their valid samples onto 0..255 (exact up to 4 M pixels, from a
    /// decimated read above); 8-bit bands pass through.
    double stretchLowPercent = 2.0;
    double stretchHighPercent = 98.0;
    /// Cache the warped RGBA beside the DEM's cache file (none when the DEM has none).
    bool useCache = true;
    /// Whether a missing or stale imagery cache may be written there (else only an
    /// existing one is used): DatasetInfo::cacheWritable.
    bool cacheWritable = true;
    bool showProgress = true;
    /// One-line notices: a source that does not overlap the DEM, a missing CRS, ...
    std::function<void(const std::string&)> warn;
};

/// One imagery source: a raster file, or band files composed into one raster.
struct ImagerySource {
    /// One raster; with bandFiles, 3 single-band rasters of one grid (size,
    /// geotransform, CRS) as R, G, B, or 1 as grey (Landsat and Sentinel-2 ship one
    /// band per file). ImageryLoadOptions::bands does not apply to band files.
    std::vector<std::string> files;
    bool bandFiles = false;
};

/// What became of one imagery source.
struct ImagerySourceInfo {
    std::string file;       ///< band files: "R.tif+G.tif+B.tif"
    bool overlaps = false;  ///< false: skipped, the tint shows
    int width = 0;          ///< warped grid, samples
    int height = 0;
    std::array<double, 6> geoTransform{0, 1, 0, 0, 0, -1};  ///< in the DEM's CRS
    std::string description;  ///< bands, stretch and resampling, one line
    std::string cachePath;    ///< empty without cache
    bool cacheHit = false;
};

/// Imagery over a DEM: each source warped (GDAL) to the DEM's CRS over the DEM's
/// extent at the source's own resolution, as RGBA8, memory-mapped from a cache
/// beside the DEM's (or in memory). One ImageryLayer per source that overlaps the
/// DEM, in the order given (later ones on top). Move-only.
class DrapedImagery {
  public:
    /// Loads `sources` over `dem`. Never throws. Errors (a file missing, unreadable or
    /// corrupt, bad --bands, no georeferencing, band files of different grids) name the
    /// file; a source that overlaps no part of the DEM is not an error: one warning,
    /// and no layer for it. A source that a later one hides completely over the DEM
    /// gets one warning naming both (pointing at --imagery-bands when both are
    /// single-band files of one grid).
    static Result<DrapedImagery> load(const std::vector<ImagerySource>& sources, const Dataset& dem,
                                      const ImageryLoadOptions& options);
    /// One source per file.
    static Result<DrapedImagery> load(const std::vector<std::string>& files, const Dataset& dem,
                                      const ImageryLoadOptions& options);

    DrapedImagery();
    DrapedImagery(DrapedImagery&&) noexcept;
    DrapedImagery& operator=(DrapedImagery&&) noexcept;
    ~DrapedImagery();

    /// Views for ShadingOptions::imageryLayers; valid while this object lives.
    const std::vector<ImageryLayer>& layers() const;
    const std::vector<ImagerySourceInfo>& sources() const;
    double prepareSeconds() const;

    struct Impl;

  private:
    std::unique_ptr<Impl> _impl;
};

/// The GDAL geotransform of an ImageryLayer's grid → the layer's world mapping,
/// given the DEM's geotransform and world frame (both north-up affine).
ImageryLayer imageryLayerFor(int width, int height, const std::uint8_t* rgba,
                             const std::array<double, 6>& imageGeoTransform,
                             const std::array<double, 6>& demGeoTransform,
                             const GridFrame& demFrame);

}  // namespace terracast::io
