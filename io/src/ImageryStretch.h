#pragma once
// How an imagery band's samples become 8-bit colour levels (DrapedImagery.h):
// 8-bit bands pass through; wider bands are stretched between two percentiles.

#include <cmath>
#include <cstdint>

#include <gdal.h>

namespace terracast::io::detail {

/// `v` rounded to the nearest level, clamped to 0..255 (NaN: 0).
inline std::uint8_t toByte(double v) {
    if (!(v > 0.0)) return 0;
    if (v >= 255.0) return 255;
    return std::uint8_t(std::lround(v));
}

/// Per colour band: value v becomes 255 · (v − lo) / (hi − lo), clamped; the
/// identity passes 8-bit samples through.
struct Stretch {
    bool identity = true;
    double lo = 0, hi = 255;
    std::uint8_t level(double v) const {
        return identity ? toByte(v) : toByte(255.0 * (v - lo) / (hi - lo));
    }
};

/// The lowPercent and highPercent percentiles of a band's valid samples (GDAL's mask:
/// nodata, alpha, NaN excluded). Exact up to 4 M pixels; larger bands are read
/// decimated to about 4 M pixels (GDAL's overviews or nearest subsampling). Reads
/// only: unlike GDAL's statistics, this writes no .aux.xml beside the source.
Stretch percentileStretch(GDALRasterBandH band, double lowPercent, double highPercent);

}  // namespace terracast::io::detail
