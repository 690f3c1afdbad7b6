#include "ImageryBands.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>

#include <unistd.h>

#include <cpl_string.h>
#include <gdal_utils.h>
#include <ogr_spatialref.h>

#include <terracast/io/GdalError.h>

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
                                  std::to_string(count) + " band" + (count == 1 ? "" : "s") +
                                  (count == 1 ? std::string(" (for one band per file: "
                                                            "--imagery-bands R.tif G.tif B.tif)")
                                              : std::string()));
        c.bands = requested;
        c.alpha = requested.size() == 2 || requested.size() == 4;
        // The last of 2 or 4 bands is alpha only when the file says so: "--bands 3,2" is
        // far more often a mistake than grey under an alpha GDAL does not know of.
        const int last = requested.back();
        if (c.alpha &&
            GDALGetRasterColorInterpretation(GDALGetRasterBand(ds, last)) != GCI_AlphaBand) {
            std::vector<int> colour(requested.begin(), requested.end() - 1);
            return R::failure(
                file + ": --bands " + joinBands(requested) + " would show " +
                (colour.size() == 1 ? "band " + joinBands(colour) + " as grey"
                                    : "bands " + joinBands(colour) + " as R,G,B") +
                " with band " + std::to_string(last) + " as alpha, but band " +
                std::to_string(last) +
                " is not an alpha band (give 1 band: grey, 2: grey + alpha, 3: R,G,B, 4: "
                "R,G,B + alpha)");
        }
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

std::string bandFilesName(const std::vector<std::string>& files) {
    std::string name;
    for (const auto& f : files) name += (name.empty() ? "" : "+") + f;
    return name;
}

namespace {

/// One band file's grid, as composeBandFiles compares them.
struct BandGrid {
    int width = 0, height = 0;
    std::array<double, 6> gt{};
    std::string wkt;
    std::string text() const {
        return CPLSPrintf("%dx%d pixels of %.10g x %.10g from %.10g, %.10g", width, height, gt[1],
                          std::abs(gt[5]), gt[0], gt[3]);
    }
};

bool sameGrid(const BandGrid& a, const BandGrid& b) {
    if (a.width != b.width || a.height != b.height) return false;
    const double tolerance = 1e-6 * std::min(std::abs(a.gt[1]), std::abs(a.gt[5]));
    for (std::size_t k = 0; k < 6; ++k)
        if (!(std::abs(a.gt[k] - b.gt[k]) <= tolerance)) return false;
    return true;
}

bool sameCrs(const std::string& a, const std::string& b) {
    if (a.empty() || b.empty()) return a.empty() && b.empty();
    OGRSpatialReference sa, sb;
    if (sa.importFromWkt(a.c_str()) != OGRERR_NONE || sb.importFromWkt(b.c_str()) != OGRERR_NONE)
        return a == b;
    const char* const options[] = {"IGNORE_DATA_AXIS_TO_SRS_AXIS_MAPPING=YES",
                                   "CRITERION=EQUIVALENT_EXCEPT_AXIS_ORDER_GEOGCRS", nullptr};
    return sa.IsSame(&sb, options) != 0;
}

}  // namespace

Result<ComposedBands> composeBandFiles(const std::vector<std::string>& files) {
    using R = Result<ComposedBands>;
    GdalErrorCapture errors;
    if (files.size() != 3 && files.size() != 1)
        return R::failure("--imagery-bands " + bandFilesName(files) +
                          ": give 3 single-band files (R G B) or 1 (grey), not " +
                          std::to_string(files.size()));
    std::vector<BandGrid> grids;
    CPLStringList names;
    for (const auto& file : files) {
        const std::string path = gdalPathFor(file);
        GdalDatasetPtr src(GDALOpenEx(path.c_str(),
                                      GDAL_OF_RASTER | GDAL_OF_READONLY | GDAL_OF_VERBOSE_ERROR,
                                      nullptr, nullptr, nullptr));
        auto* ds = static_cast<GDALDatasetH>(src.get());
        if (!ds) return R::failure(file + ": not a raster GDAL can read" + errors.detail());
        const int count = GDALGetRasterCount(ds);
        if (count != 1)
            return R::failure(file + ": has " + std::to_string(count) +
                              " bands; --imagery-bands takes one band per file (for a "
                              "multi-band file: --imagery " +
                              file + " --bands ...)");
        BandGrid g;
        g.width = GDALGetRasterXSize(ds);
        g.height = GDALGetRasterYSize(ds);
        if (GDALGetGeoTransform(ds, g.gt.data()) != CE_None)
            return R::failure(file +
                              ": has no georeferencing (no geotransform, world file or "
                              "GCPs GDAL can use); terracast cannot place it over the DEM");
        if (const char* wkt = GDALGetProjectionRef(ds)) g.wkt = wkt;
        if (!grids.empty()) {
            const BandGrid& first = grids.front();
            if (!sameGrid(first, g))
                return R::failure(file + ": its grid (" + g.text() + ") is not " + files.front() +
                                  "'s (" + first.text() +
                                  "); --imagery-bands composes bands of one grid (warp them "
                                  "onto one first, e.g. with gdalwarp)");
            if (!sameCrs(first.wkt, g.wkt))
                return R::failure(file + ": its CRS (" +
                                  (g.wkt.empty() ? std::string("none") : crsLabel(g.wkt)) +
                                  ") is not " + files.front() + "'s (" +
                                  (first.wkt.empty() ? std::string("none") : crsLabel(first.wkt)) +
                                  "); --imagery-bands composes bands of one grid");
        }
        grids.push_back(g);
        names.AddString(path.c_str());
    }
    static std::atomic<unsigned> counter{0};
    ComposedBands out;
    out.name = bandFilesName(files);
    out.memFiles.names.push_back("/vsimem/terracast/imagery-bands-" + std::to_string(::getpid()) +
                                 "-" + std::to_string(counter++) + ".vrt");
    CPLStringList args;
    args.AddString("-separate");
    GDALBuildVRTOptions* options = GDALBuildVRTOptionsNew(args.List(), nullptr);
    int usageError = 0;
    out.dataset.reset(GDALBuildVRT(out.memFiles.names.back().c_str(), int(files.size()), nullptr,
                                   names.List(), options, &usageError));
    GDALBuildVRTOptionsFree(options);
    auto* ds = static_cast<GDALDatasetH>(out.dataset.get());
    if (!ds || GDALGetRasterCount(ds) != int(files.size()))
        return R::failure(out.name + ": cannot compose the band files" + errors.detail());
    if (files.size() == 3) {
        const GDALColorInterp rgb[3] = {GCI_RedBand, GCI_GreenBand, GCI_BlueBand};
        for (int k = 0; k < 3; ++k)
            GDALSetRasterColorInterpretation(GDALGetRasterBand(ds, k + 1), rgb[k]);
    }
    return R(std::move(out));
}

}  // namespace terracast::io::detail
