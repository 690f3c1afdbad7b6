#include <terracast/io/OrthoGrid.h>

#include <sys/stat.h>

#include <terracast/io/InputFile.h>

#include <cmath>
#include <limits>

#include <gdal.h>
#include <ogr_spatialref.h>

#include <terracast/io/GdalError.h>

#include "IoSupport.h"

namespace terracast::io {

namespace {

constexpr int kMaxSide = 65536;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using detail::toWkt;

bool sameCrs(const std::string& a, const std::string& b) {
    if (a == b) return true;
    OGRSpatialReference sa, sb;
    if (sa.importFromWkt(a.c_str()) != OGRERR_NONE || sb.importFromWkt(b.c_str()) != OGRERR_NONE)
        return false;
    const char* const options[] = {"IGNORE_DATA_AXIS_TO_SRS_AXIS_MAPPING=YES", nullptr};
    return sa.IsSame(&sb, options) != 0;
}

std::unique_ptr<OGRCoordinateTransformation> transformBetween(const std::string& from,
                                                              const std::string& to) {
    OGRSpatialReference a, b;
    a.importFromWkt(from.c_str());
    b.importFromWkt(to.c_str());
    a.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    b.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    return std::unique_ptr<OGRCoordinateTransformation>(OGRCreateCoordinateTransformation(&a, &b));
}

}  // namespace

Result<OrthoGrid> orthoGridFor(const Dataset& dem, const OrthoGridRequest& request) {
    using R = Result<OrthoGrid>;
    ensureGdalRegistered();
    GdalErrorCapture errors;
    const DatasetInfo& info = dem.info();
    OrthoGrid grid;
    grid.crsWkt = info.crsWkt;
    if (!request.targetCrs.empty()) {
        // GDAL would read a file named here itself, FIFOs and /dev/zero included:
        // a file is read as any text input, then GDAL sees only its text.
        std::string definition = request.targetCrs;
        struct stat st {};
        if (::stat(definition.c_str(), &st) == 0) {
            auto text = readTextInput(definition, "a CRS definition");
            if (!text) return R::failure("--t_srs: " + text.error());
            definition = std::move(text).value();
            const auto first = definition.find_first_not_of(" \t\r\n");
            const auto last = definition.find_last_not_of(" \t\r\n");
            definition = first == std::string::npos ? std::string()
                                                    : definition.substr(first, last - first + 1);
        }
        const char* const noAccess[] = {"ALLOW_FILE_ACCESS=NO", "ALLOW_NETWORK_ACCESS=NO", nullptr};
        OGRSpatialReference srs;
        if (srs.SetFromUserInput(definition.c_str(), noAccess) != OGRERR_NONE)
            return R::failure("--t_srs '" + request.targetCrs + "': not a CRS GDAL/PROJ knows" +
                              errors.detail());
        grid.crsWkt = toWkt(srs);
        if (info.crsWkt.empty())
            return R::failure("--t_srs: the DEM has no CRS, so it cannot be reprojected");
    }
    const bool same = sameCrs(grid.crsWkt, info.crsWkt);
    if (request.crsUnitsPerPixel &&
        !(*request.crsUnitsPerPixel > 0.0 && std::isfinite(*request.crsUnitsPerPixel)))
        return R::failure("--resolution must be a positive number");
    if (same && !request.crsUnitsPerPixel && !request.extent) {
        grid.width = info.width;
        grid.height = info.height;
        grid.geoTransform = info.geoTransform;
        grid.crsWkt = info.crsWkt;
        grid.demGrid = true;
        return R(grid);
    }
    // The DEM's extent in the output CRS (edges and inside, as a bounding box).
    std::array<double, 4> extent = info.extentCrs;
    double demResX = info.pixelSizeX, demResY = info.pixelSizeY;
    if (!same) {
        auto toOut = transformBetween(info.crsWkt, grid.crsWkt);
        if (!toOut)
            return R::failure("--t_srs: no transformation from the DEM's CRS" + errors.detail());
        constexpr int kSteps = 32;
        std::vector<double> xs, ys;
        const auto& e = info.extentCrs;
        for (int a = 0; a <= kSteps; ++a)
            for (int b = 0; b <= kSteps; ++b) {
                xs.push_back(e[0] + (e[2] - e[0]) * a / kSteps);
                ys.push_back(e[1] + (e[3] - e[1]) * b / kSteps);
            }
        std::vector<int> ok(xs.size(), 0);
        {
            GdalErrorCapture quiet;
            toOut->Transform(int(xs.size()), xs.data(), ys.data(), nullptr, ok.data());
        }
        extent = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                  -std::numeric_limits<double>::infinity(),
                  -std::numeric_limits<double>::infinity()};
        for (std::size_t k = 0; k < xs.size(); ++k) {
            if (!ok[k] || !std::isfinite(xs[k]) || !std::isfinite(ys[k])) continue;
            extent[0] = std::min(extent[0], xs[k]);
            extent[1] = std::min(extent[1], ys[k]);
            extent[2] = std::max(extent[2], xs[k]);
            extent[3] = std::max(extent[3], ys[k]);
        }
        if (!(extent[0] < extent[2] && extent[1] < extent[3]))
            return R::failure("--t_srs: the DEM's extent does not transform to that CRS");
        // The DEM's pixel size at its centre, in the output CRS (square pixels).
        const double cx = 0.5 * (e[0] + e[2]), cy = 0.5 * (e[1] + e[3]);
        double px[3] = {cx, cx + info.pixelSizeX, cx}, py[3] = {cy, cy, cy + info.pixelSizeY};
        int pok[3] = {0, 0, 0};
        toOut->Transform(3, px, py, nullptr, pok);
        const double rx = std::hypot(px[1] - px[0], py[1] - py[0]);
        const double ry = std::hypot(px[2] - px[0], py[2] - py[0]);
        if (!(pok[0] && pok[1] && pok[2] && rx > 0 && ry > 0))
            return R::failure(
                "--t_srs: cannot find the DEM's resolution in that CRS; give "
                "--resolution");
        demResX = demResY = std::sqrt(rx * ry);
    }
    if (request.extent) {
        extent = *request.extent;
        for (double v : extent)
            if (!std::isfinite(v)) return R::failure("--extent: values must be finite");
        if (!(extent[0] < extent[2] && extent[1] < extent[3]))
            return R::failure(
                "--extent: expected xmin,ymin,xmax,ymax with xmin < xmax and "
                "ymin < ymax");
    }
    const double resX = request.crsUnitsPerPixel ? *request.crsUnitsPerPixel : demResX;
    const double resY = request.crsUnitsPerPixel ? *request.crsUnitsPerPixel : demResY;
    const double w = std::ceil((extent[2] - extent[0]) / resX - 1e-9);
    const double h = std::ceil((extent[3] - extent[1]) / resY - 1e-9);
    if (!(w >= 1 && h >= 1 && w <= kMaxSide && h <= kMaxSide))
        return R::failure("the ortho map would be " + std::to_string(std::llround(w)) + "x" +
                          std::to_string(std::llround(h)) +
                          " pixels; at most 65536 a side (give a coarser --resolution)");
    grid.width = int(w);
    grid.height = int(h);
    grid.geoTransform = {extent[0], resX, 0.0, extent[3], 0.0, -resY};
    return R(grid);
}

OrthoMapper::OrthoMapper(OrthoMapper&&) noexcept = default;
OrthoMapper& OrthoMapper::operator=(OrthoMapper&&) noexcept = default;
OrthoMapper::~OrthoMapper() = default;

Result<OrthoMapper> OrthoMapper::create(const Dataset& dem, const OrthoGrid& grid) {
    using R = Result<OrthoMapper>;
    GdalErrorCapture errors;
    OrthoMapper m;
    m._grid = grid;
    const DatasetInfo& info = dem.info();
    if (!GDALInvGeoTransform(const_cast<double*>(info.geoTransform.data()), m._demInverse.data()))
        return R::failure("the DEM's geotransform is not invertible");
    if (!grid.demGrid && !sameCrs(grid.crsWkt, info.crsWkt)) {
        m._toDem = transformBetween(grid.crsWkt, info.crsWkt);
        if (!m._toDem)
            return R::failure("no transformation from the output CRS to the DEM's" +
                              errors.detail());
    }
    return R(std::move(m));
}

void OrthoMapper::demGridOfRow(int row, std::vector<glm::dvec2>& out) const {
    const int w = _grid.width;
    out.resize(std::size_t(w));
    if (_grid.demGrid) {
        for (int c = 0; c < w; ++c) out[std::size_t(c)] = glm::dvec2(double(c), double(row));
        return;
    }
    const auto& gt = _grid.geoTransform;
    std::vector<double> xs(static_cast<std::size_t>(w)), ys(static_cast<std::size_t>(w));
    std::vector<int> ok(static_cast<std::size_t>(w), 1);
    for (int c = 0; c < w; ++c) {
        const double px = c + 0.5, py = row + 0.5;
        xs[std::size_t(c)] = gt[0] + gt[1] * px + gt[2] * py;
        ys[std::size_t(c)] = gt[3] + gt[4] * px + gt[5] * py;
    }
    if (_toDem) {
        GdalErrorCapture quiet;
        _toDem->Transform(w, xs.data(), ys.data(), nullptr, ok.data());
    }
    const auto& inv = _demInverse;
    for (int c = 0; c < w; ++c) {
        const double x = xs[std::size_t(c)], y = ys[std::size_t(c)];
        if (!ok[std::size_t(c)] || !std::isfinite(x) || !std::isfinite(y)) {
            out[std::size_t(c)] = glm::dvec2(kNaN);
            continue;
        }
        // GDAL pixel coordinates; sample (i, j) is the centre of pixel (i + ½, j + ½).
        out[std::size_t(c)] = glm::dvec2(inv[0] + inv[1] * x + inv[2] * y - 0.5,
                                         inv[3] + inv[4] * x + inv[5] * y - 0.5);
    }
}

}  // namespace terracast::io
