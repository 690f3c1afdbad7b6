#include "ImageryBands.h"

#include <algorithm>

namespace terracast::io::detail {

std::string joinBands(const std::vector<int>& bands) {
    std::string s;
    for (int b : bands) {
        if (!s.empty()) s += ',';
        s += std::to_string(b);
    }
    return s;
}

Result<BandChoice> chooseBands(GDALDatasetH ds, const std::string& file,
                               const std::vector<int>& requested) {
    using R = Result<BandChoice>;
    const int count = GDALGetRasterCount(ds);
    if (count < 1) return R::failure(file + ": has no raster band");
    BandChoice c;
    if (!requested.empty()) {
        if (requested.size() > 4 || requested.size() == 0)
            return R::failure("--bands " + joinBands(requested) +
                              ": give 1 (grey), 2 (grey, alpha), 3 (R,G,B) or 4 (R,G,B,A) bands");
        for (int b : requested)
            if (b < 1 || b > count)
                return R::failure(file + ": --bands " + joinBands(requested) + ": it has " +
                                  std::to_string(count) + " band" + (count == 1 ? "" : "s"));
        c.bands = requested;
        c.alpha = requested.size() == 2 || requested.size() == 4;
    } else {
        int red = 0, green = 0, blue = 0, alpha = 0, gray = 0;
        for (int b = count; b >= 1; --b) {
            switch (GDALGetRasterColorInterpretation(GDALGetRasterBand(ds, b))) {
                case GCI_RedBand:
                    red = b;
                    break;
                case GCI_GreenBand:
                    green = b;
                    break;
                case GCI_BlueBand:
                    blue = b;
                    break;
                case GCI_AlphaBand:
                    alpha = b;
                    break;
                case GCI_GrayIndex:
                    gray = b;
                    break;
                default:
                    break;
            }
        }
        if (red && green && blue) {
            c.bands = {red, green, blue};
        } else if (count >= 3 && !(gray && alpha && count == 2)) {
            c.bands = {1, 2, 3};
        } else {
            c.bands = {gray ? gray : 1};
            if (count == 2 && !alpha)
                c.note = file + ": 2 bands and no colour interpretation: showing band " +
                         std::to_string(c.bands[0]) + " as grey (choose with --bands)";
        }
        if (alpha && std::find(c.bands.begin(), c.bands.end(), alpha) == c.bands.end()) {
            c.bands.push_back(alpha);
            c.alpha = true;
        }
    }
    if (c.bands.size() == 1 && GDALGetRasterColorTable(GDALGetRasterBand(ds, c.bands[0])))
        c.palette = true;
    for (int b : c.bands) {
        const GDALDataType type = GDALGetRasterDataType(GDALGetRasterBand(ds, b));
        if (GDALDataTypeIsComplex(type))
            return R::failure(file + ": band " + std::to_string(b) +
                              " holds complex numbers, not colours");
    }
    return R(std::move(c));
}

}  // namespace terracast::io::detail
