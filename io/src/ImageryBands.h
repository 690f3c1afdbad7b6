#pragma once
// Which bands of an imagery source become its colours (DrapedImagery.h).

#include <string>
#include <vector>

#include <gdal.h>

#include <terracast/core/Result.h>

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
/// it does not have, complex samples.
Result<BandChoice> chooseBands(GDALDatasetH ds, const std::string& file,
                               const std::vector<int>& requested);

}  // namespace terracast::io::detail
