#include "ImageryStretch.h"

#include <algorithm>
#include <vector>

#include <terracast/io/GdalError.h>

namespace terracast::io::detail {

Stretch percentileStretch(GDALRasterBandH band, double lowPercent, double highPercent) {
    Stretch s;
    s.identity = false;
    GdalErrorCapture quiet;
    const int w = GDALGetRasterBandXSize(band), h = GDALGetRasterBandYSize(band);
    constexpr double kMaxSamples = 4.0 * 1024 * 1024;
    const double f = std::max(1.0, std::sqrt(double(w) * double(h) / kMaxSamples));
    const int ow = std::max(1, int(w / f)), oh = std::max(1, int(h / f));
    std::vector<float> values(std::size_t(ow) * std::size_t(oh));
    std::vector<std::uint8_t> mask(values.size(), 255);
    if (GDALRasterIO(band, GF_Read, 0, 0, w, h, values.data(), ow, oh, GDT_Float32, 0, 0) !=
        CE_None) {
        s.hi = 1;
        return s;
    }
    if (GDALGetMaskFlags(band) != GMF_ALL_VALID &&
        GDALRasterIO(GDALGetMaskBand(band), GF_Read, 0, 0, w, h, mask.data(), ow, oh, GDT_Byte, 0,
                     0) != CE_None)
        std::fill(mask.begin(), mask.end(), std::uint8_t(255));
    std::size_t n = 0;
    for (std::size_t k = 0; k < values.size(); ++k)
        if (mask[k] != 0 && std::isfinite(values[k])) values[n++] = values[k];
    values.resize(n);
    if (n == 0) {
        s.hi = 1;
        return s;
    }
    auto percentile = [&](double p) {
        const auto at = std::min(n - 1, std::size_t(std::max(0.0, p / 100.0 * double(n))));
        std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(at), values.end());
        return double(values[at]);
    };
    s.lo = percentile(lowPercent);
    s.hi = percentile(highPercent);
    if (!(s.hi > s.lo)) s.hi = s.lo + 1.0;
    return s;
}

}  // namespace terracast::io::detail
