// terracast_raster_agreement A B: how two viewsheds of the same grid agree, for
// scripts/bench-viewshed. A cell is visible when its value is above 0 and not its
// raster's nodata (terracast: 255/0, nodata 128; gdal_viewshed -vv 255 -iv 0;
// r.viewshed -b: 1/0, null); cells that either raster leaves out are not compared.
// B may be a window of A's grid (gdal_viewshed -md clips its output to the
// distance); cells outside it are not compared. Prints one JSON object: cells compared, agreeing fraction, each one's visible
// fraction, and the cells each alone sees.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <gdal_priv.h>

namespace {

struct Grid {
    int width = 0, height = 0;
    std::vector<double> values;
    bool hasNodata = false;
    double nodata = 0;
    double gt[6] = {};
};

bool read(const char* path, Grid& g) {
    std::unique_ptr<GDALDataset> ds(
        GDALDataset::Open(path, GDAL_OF_RASTER | GDAL_OF_VERBOSE_ERROR));
    if (!ds || ds->GetRasterCount() < 1) {
        std::fprintf(stderr, "terracast_raster_agreement: %s: not a raster\n", path);
        return false;
    }
    ds->GetGeoTransform(g.gt);
    g.width = ds->GetRasterXSize();
    g.height = ds->GetRasterYSize();
    GDALRasterBand* band = ds->GetRasterBand(1);
    int has = 0;
    g.nodata = band->GetNoDataValue(&has);
    g.hasNodata = has != 0;
    g.values.resize(std::size_t(g.width) * std::size_t(g.height));
    if (band->RasterIO(GF_Read, 0, 0, g.width, g.height, g.values.data(), g.width, g.height,
                       GDT_Float64, 0, 0) != CE_None) {
        std::fprintf(stderr, "terracast_raster_agreement: %s: cannot read\n", path);
        return false;
    }
    return true;
}

/// -1: left out, 0: not visible, 1: visible.
int classOf(const Grid& g, std::size_t p) {
    const double v = g.values[p];
    if (std::isnan(v) || (g.hasNodata && v == g.nodata)) return -1;
    return v > 0.0 ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: terracast_raster_agreement A.tif B.tif\n");
        return 2;
    }
    GDALAllRegister();
    Grid a, b;
    if (!read(argv[1], a) || !read(argv[2], b)) return 1;
    // B's sample (0, 0) in A's grid; the same cell size and orientation.
    const double di = (b.gt[0] - a.gt[0]) / a.gt[1], dj = (b.gt[3] - a.gt[3]) / a.gt[5];
    const int oi = int(std::lround(di)), oj = int(std::lround(dj));
    if (std::abs(di - oi) > 1e-3 || std::abs(dj - oj) > 1e-3 ||
        std::abs(b.gt[1] - a.gt[1]) > 1e-9 * std::abs(a.gt[1]) ||
        std::abs(b.gt[5] - a.gt[5]) > 1e-9 * std::abs(a.gt[5]) || b.gt[2] != 0 || a.gt[2] != 0 ||
        b.gt[4] != 0 || a.gt[4] != 0) {
        std::fprintf(stderr, "terracast_raster_agreement: %s and %s are not on one grid\n",
                     argv[1], argv[2]);
        return 1;
    }
    std::size_t cells = 0, agree = 0, visA = 0, visB = 0, onlyA = 0, onlyB = 0;
    for (std::size_t p = 0; p < a.values.size(); ++p) {
        const int i = int(p % std::size_t(a.width)), j = int(p / std::size_t(a.width));
        const int bi = i - oi, bj = j - oj;
        if (bi < 0 || bj < 0 || bi >= b.width || bj >= b.height) continue;
        const int ca = classOf(a, p),
                  cb = classOf(b, std::size_t(bj) * std::size_t(b.width) + std::size_t(bi));
        if (ca < 0 || cb < 0) continue;
        ++cells;
        agree += ca == cb;
        visA += ca == 1;
        visB += cb == 1;
        onlyA += ca == 1 && cb == 0;
        onlyB += cb == 1 && ca == 0;
    }
    const double n = cells ? double(cells) : 1.0;
    std::printf("{\"cells\": %zu, \"agree\": %.5f, \"visible_a\": %.5f, \"visible_b\": %.5f, "
                "\"only_a\": %.5f, \"only_b\": %.5f}\n",
                cells, double(agree) / n, double(visA) / n, double(visB) / n, double(onlyA) / n,
                double(onlyB) / n);
    return 0;
}
