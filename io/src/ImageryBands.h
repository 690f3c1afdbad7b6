#pragma once
// Which bands of an imagery source become its colours (DrapedImagery.h).

#include <string>
#include <vector>

#include <gdal.h>

#include <terracast/core/Result.h>
#include <terracast/io/Mosaic.h>

namespace terracast::io::detail {

/// The bands to read from a source, and how they are interpreted.
struct BandChoice {
    std::vector<int> bands;  ///< 1-based
    bool palette = false;    ///< bands[0] is paletted: expand to RGBA
    bool alpha = false;      ///< the last band is alpha
    std::string note;        ///< a guess the user should hear about, or empty
};

/// "3,2,1".
std::string joinBands(const std::vector<int>& bands);

/// The bands `requested` (--bands: 1, 2, 3 or 4 of them, 1-based), or, when none
/// are, the bands whose colour interpretation is red/green/blue(/alpha), else bands
/// 1, 2, 3, else band 1 as grey (with a note when two uninterpreted bands make that a
/// guess). A single paletted band is expanded. Errors name `file`: no band, a band
/// it does not have (pointing a single-band file at --imagery-bands), complex
/// samples, and 2 or 4 requested bands whose last is not an alpha band (GCI_AlphaBand):
/// "3,2" would otherwise silently show band 3 as grey under band 2 as its alpha.
Result<BandChoice> chooseBands(GDALDatasetH ds, const std::string& file,
                               const std::vector<int>& requested);

/// Single-band files of one grid composed as the bands of one raster.
struct ComposedBands {
    Mosaic::MemFiles memFiles;  ///< the VRT's /vsimem/ name; unlinked after `dataset`
    GdalDatasetPtr dataset;     ///< band k is files[k], colour interpretation R, G, B or grey
    std::string name;           ///< for messages: "R.tif+G.tif+B.tif"
};

/// The VRT (GDALBuildVRT -separate) whose bands are `files`: 3 (R, G, B) or 1 (grey)
/// single-band rasters with the same size, geotransform and CRS. Errors name the
/// file: the wrong number of files, unreadable, not single-band, no geotransform, or
/// a grid or CRS other than the first file's.
Result<ComposedBands> composeBandFiles(const std::vector<std::string>& files);

/// "R.tif+G.tif+B.tif": how a composed source is named in messages.
std::string bandFilesName(const std::vector<std::string>& files);

}  // namespace terracast::io::detail
