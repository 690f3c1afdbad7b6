#pragma once
// Where an imagery source lies over the DEM and how it is warped there
// (DrapedImagery.h): its CRS against the DEM's, the warped grid at the source's own
// resolution over the DEM's extent, and the GDAL warp into RGBA8.

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <gdal.h>
#include <ogr_spatialref.h>

#include <terracast/core/Result.h>
#include <terracast/io/Dataset.h>
#include <terracast/io/DrapedImagery.h>

#include "ImageryBands.h"

namespace terracast::io::detail {

/// The warped grid is capped: a 1 m image over a continent would not fit anywhere.
inline constexpr int kMaxImagerySide = 16384;
inline constexpr double kMaxImageryPixels = double(1 << 28);

/// How a source's CRS relates to the DEM's.
struct SourcePlacement {
    std::string srcWkt;    ///< the source's CRS (the DEM's when it has none)
    bool sameCrs = false;  ///< the DEM's CRS, or one that transforms as the identity over it
    std::unique_ptr<OGRCoordinateTransformation> demToSrc, srcToDem;  ///< null when sameCrs
};

/// The source's CRS (with one `warn`ing when it has none: the DEM's is assumed) and
/// the transformations to and from the DEM's. Two spellings of one CRS (a BOUNDCRS
/// with +towgs84=0 and its EPSG code) count as the same. Fails naming `file` when no
/// transformation exists. @attention info.hasCrs.
Result<SourcePlacement> placeSource(GDALDatasetH ds, const std::string& file,
                                    const DatasetInfo& info,
                                    const std::function<void(const std::string&)>& warn);

/// The warped grid of one source in the DEM's CRS.
struct TargetGrid {
    int width = 0, height = 0;
    std::array<double, 6> gt{};
    std::array<double, 4> extent{};  ///< xmin, ymin, xmax, ymax (DEM CRS)
    /// GDAL's -r: near when the CRS is the same (the grid is the source's own pixels,
    /// so the warp copies them, whatever their offset and size against the DEM's
    /// grid), cubic across CRSs, average when downsampled past kMaxImagerySide.
    std::string resampling;
    bool downsampled = false;  ///< coarser than the source (kMaxImagerySide)
    double ownResolution = 0;  ///< the source's resolution in the DEM's CRS units
};

/// The grid over the DEM's extent (plus one image pixel) where the source covers
/// it, at the source's own resolution (square pixels of the same area when the CRS
/// differs), snapped to the source's pixels when the CRS is the same; coarser, with
/// one `warn`ing, past kMaxImagerySide. Nullopt when the source does not overlap
/// the DEM. Fails naming `file` when its resolution cannot be found there.
Result<std::optional<TargetGrid>> planTargetGrid(
    GDALDatasetH ds, const std::string& file, const std::array<double, 6>& srcGt,
    const DatasetInfo& info, const SourcePlacement& placement,
    const std::function<void(const std::string&)>& warn);

/// How the warp treats the source, for --stats: "copied to WxH (same CRS: its own
/// pixels, no resampling)", "cubic to WxH" or "average to WxH (coarser than its own
/// pixels)".
std::string describeWarp(const TargetGrid& grid);

/// What warpToRgba reads: the bands, the CRS and the grid.
struct SourcePlan {
    BandChoice bands;
    bool expand = false;  ///< a paletted band, expanded to RGBA
    int colourBands = 3;  ///< 1 (grey) or 3
    std::string srcWkt;
    TargetGrid grid;
};

/// Selects (or expands) the source's bands in a /vsimem/ VRT, warps it to `plan`'s
/// grid in the DEM's CRS, and writes it as RGBA8 into `rgba` (4 · width · height
/// bytes), stretching bands wider than 8 bits. `covered` counts samples with alpha >
/// 0; `description` gets the stretch ranges. `intact` is asked after every strip
/// whether `rgba`'s storage is still sound (a cache temporary truncated by someone
/// else is not); its failure ends the warp.
Status warpToRgba(GDALDatasetH ds, const std::string& file, const SourcePlan& plan,
                  const std::string& demWkt, const ImageryLoadOptions& options, std::uint8_t* rgba,
                  std::uint64_t& covered, std::string& description,
                  const std::function<Status()>& intact);

}  // namespace terracast::io::detail
