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
#include <cstdlib>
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

/// B's sample (0, 0) in A's grid (oi, oj), when B is a window of A's grid (the same
/// cell size, north up).
bool windowOffset(const Grid& a, const Grid& b, int& oi, int& oj) {
    const double di = (b.gt[0] - a.gt[0]) / a.gt[1], dj = (b.gt[3] - a.gt[3]) / a.gt[5];
    oi = int(std::lround(di));
    oj = int(std::lround(dj));
    return std::abs(di - oi) <= 1e-3 && std::abs(dj - oj) <= 1e-3 &&
           std::abs(b.gt[1] - a.gt[1]) <= 1e-9 * std::abs(a.gt[1]) &&
           std::abs(b.gt[5] - a.gt[5]) <= 1e-9 * std::abs(a.gt[5]) && b.gt[2] == 0 &&
           a.gt[2] == 0 && b.gt[4] == 0 && a.gt[4] == 0;
}

/// -1: left out, 0: not visible, 1: visible.
int classOf(const Grid& g, std::size_t p) {
    const double v = g.values[p];
    if (std::isnan(v) || (g.hasNodata && v == g.nodata)) return -1;
    return v > 0.0 ? 1 : 0;
}

}  // namespace

/// --count A B1 B2 ...: A a cumulative viewshed (terracast --mode count, UInt16,
/// nodata 65535), the Bs single viewsheds on A's grid or windows of it: on how many
/// of A's cells its count equals the number of Bs that see the cell (a cell a B
/// leaves out, beyond its distance, is one that B does not see).
int compareCount(int n, char** paths) {
    Grid a;
    if (!read(paths[0], a)) return 1;
    std::vector<int> count(a.values.size(), 0);
    for (int k = 1; k < n; ++k) {
        Grid b;
        if (!read(paths[k], b)) return 1;
        int oi = 0, oj = 0;
        if (!windowOffset(a, b, oi, oj)) {
            std::fprintf(stderr, "terracast_raster_agreement: %s is not on %s's grid\n",
                         paths[k], paths[0]);
            return 1;
        }
        for (int bj = 0; bj < b.height; ++bj)
            for (int bi = 0; bi < b.width; ++bi) {
                const int i = bi + oi, j = bj + oj;
                if (i < 0 || j < 0 || i >= a.width || j >= a.height) continue;
                count[std::size_t(j) * std::size_t(a.width) + std::size_t(i)] +=
                    classOf(b, std::size_t(bj) * std::size_t(b.width) + std::size_t(bi)) > 0;
            }
    }
    std::size_t cells = 0, agree = 0, within1 = 0;
    for (std::size_t p = 0; p < a.values.size(); ++p) {
        const double v = a.values[p];
        if ((a.hasNodata && v == a.nodata) || std::isnan(v)) continue;
        ++cells;
        agree += int(v) == count[p];
        within1 += std::abs(int(v) - count[p]) <= 1;
    }
    const double d = cells ? double(cells) : 1.0;
    std::printf("{\"cells\": %zu, \"agree\": %.5f, \"within_one\": %.5f}\n", cells,
                double(agree) / d, double(within1) / d);
    return 0;
}

int main(int argc, char** argv) {
    GDALAllRegister();
    if (argc >= 4 && std::string(argv[1]) == "--count") return compareCount(argc - 2, argv + 2);
    if (argc != 3) {
        std::fprintf(stderr, "usage: terracast_raster_agreement A.tif B.tif\n"
                             "       terracast_raster_agreement --count COUNT.tif B1.tif B2.tif ...\n");
        return 2;
    }
    Grid a, b;
    if (!read(argv[1], a) || !read(argv[2], b)) return 1;
    int oi = 0, oj = 0;
    if (!windowOffset(a, b, oi, oj)) {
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
