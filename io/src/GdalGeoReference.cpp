#include <terracast/io/GdalGeoReference.h>

#include <cmath>
#include <cstdlib>
#include <limits>

#include <cpl_string.h>
#include <ogr_spatialref.h>
#include <GeographicLib/Ellipsoid.hpp>

#include <terracast/io/GdalError.h>

namespace terracast::io {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;
}  // namespace

CrsDescription describeCrs(const std::string& crsWkt) {
    CrsDescription d;
    if (crsWkt.empty()) return d;
    ensureGdalRegistered();
    GdalErrorCapture quiet;
    OGRSpatialReference srs;
    if (srs.importFromWkt(crsWkt.c_str()) != OGRERR_NONE) return d;
    if (const char* name = srs.GetName()) d.name = name;
    d.geographic = srs.IsGeographic() != 0;
    auto epsgOf = [](const OGRSpatialReference& s) -> std::optional<int> {
        const char* authority = s.GetAuthorityName(nullptr);
        const char* code = s.GetAuthorityCode(nullptr);
        if (authority && code && EQUAL(authority, "EPSG")) return std::atoi(code);
        return std::nullopt;
    };
    if ((d.epsg = epsgOf(srs))) {
        d.epsgConfidence = 100;
        return d;
    }
    OGRSpatialReference identified(srs);
    if (identified.AutoIdentifyEPSG() == OGRERR_NONE && (d.epsg = epsgOf(identified))) {
        d.epsgConfidence = 100;
        return d;
    }
    int count = 0;
    int* confidence = nullptr;
    OGRSpatialReferenceH* matches = srs.FindMatches(nullptr, &count, &confidence);
    for (int k = 0; k < count; ++k) {
        const auto code = epsgOf(*OGRSpatialReference::FromHandle(matches[k]));
        if (!code || confidence[k] < 70) continue;
        if (confidence[k] > d.epsgConfidence ||
            (confidence[k] == d.epsgConfidence && *code < *d.epsg)) {
            d.epsg = code;
            d.epsgConfidence = confidence[k];
        }
    }
    OSRFreeSRSArray(matches);
    CPLFree(confidence);
    return d;
}

GdalGeoReference::~GdalGeoReference() = default;

Result<std::shared_ptr<GdalGeoReference>> GdalGeoReference::create(const std::string& name,
                                                                   const std::string& crsWkt,
                                                                   const std::array<double, 6>& gt,
                                                                   int width, int height) {
    using R = Result<std::shared_ptr<GdalGeoReference>>;
    ensureGdalRegistered();
    GdalErrorCapture errors;
    // A non-finite or singular geotransform has no world frame (a corrupt header).
    const double det = gt[1] * gt[5] - gt[2] * gt[4];
    for (double g : gt)
        if (!std::isfinite(g))
            return R::failure(name + ": its geotransform holds a non-finite number (corrupt?)");
    if (!(std::abs(det) > 0.0) || !std::isfinite(det))
        return R::failure(name + ": its geotransform is degenerate (zero pixel size)");
    std::shared_ptr<GdalGeoReference> geo(new GdalGeoReference());
    geo->_gt = gt;
    geo->_origin = glm::dvec2(gt[0] + gt[1] * 0.5 * width + gt[2] * 0.5 * height,
                              gt[3] + gt[4] * 0.5 * width + gt[5] * 0.5 * height);
    if (crsWkt.empty()) return R(std::move(geo));

    auto crs = std::make_unique<OGRSpatialReference>();
    if (crs->importFromWkt(crsWkt.c_str()) != OGRERR_NONE)
        return R::failure(name + ": cannot parse its CRS" + errors.detail());
    crs->SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    auto wgs84 = std::make_unique<OGRSpatialReference>();
    wgs84->SetWellKnownGeogCS("WGS84");
    wgs84->SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);

    geo->_hasCrs = true;
    geo->_geographicCrs = crs->IsGeographic() != 0;
    if (geo->_geographicCrs) {
        // Degrees per CRS unit (1 unless the CRS counts in grads or radians).
        const double degPerUnit = crs->GetAngularUnits(nullptr) * 180.0 / kPi;
        const double lat0Deg = geo->_origin.y * degPerUnit;
        geo->_unitsPerTurn = 360.0 / degPerUnit;
        // A latitude past a pole is a wrong geotransform, not a place on Earth
        // (one pixel of slack for grids whose pixel centres sit on the pole).
        const double slackDeg = (std::abs(gt[4]) + std::abs(gt[5])) * degPerUnit + 1e-9;
        for (const double px : {0.0, double(width)})
            for (const double py : {0.0, double(height)}) {
                const double latDeg = (gt[3] + gt[4] * px + gt[5] * py) * degPerUnit;
                if (!(std::abs(latDeg) <= 90.0 + slackDeg))
                    return R::failure(name + ": its grid reaches latitude " +
                                      std::to_string(latDeg) +
                                      ", beyond the poles (is the geotransform right?)");
            }
        const auto& ellipsoid = GeographicLib::Ellipsoid::WGS84();
        const double perDeg = kPi / 180.0;
        geo->_scale =
            glm::dvec2(ellipsoid.CircleRadius(lat0Deg) * perDeg * degPerUnit,
                       ellipsoid.MeridionalCurvatureRadius(lat0Deg) * perDeg * degPerUnit);
    } else {
        const double unit = crs->GetLinearUnits(nullptr);
        geo->_scale = glm::dvec2(unit, unit);
    }

    // WGS84 itself needs no transformation (and round-trips exactly without one).
    const char* const sameOptions[] = {"IGNORE_DATA_AXIS_TO_SRS_AXIS_MAPPING=YES", nullptr};
    if (!crs->IsSame(wgs84.get(), sameOptions)) {
        // The way back is the same operation inverted (one search of PROJ's
        // database for the operations between the two, 8 ms on Mt Hood's NAD83 /
        // UTM; the inverse of it takes 0.1 ms where a second search took 4).
        geo->_fromCrs.reset(OGRCreateCoordinateTransformation(crs.get(), wgs84.get()));
        if (geo->_fromCrs) geo->_toCrs.reset(geo->_fromCrs->GetInverse());
        if (!geo->_toCrs || !geo->_fromCrs)
            return R::failure(name + ": no transformation between its CRS and WGS84" +
                              errors.detail());
    }
    geo->_crs = std::move(crs);
    geo->_wgs84 = std::move(wgs84);
    if (geo->_geographicCrs && gt[2] == 0.0 && gt[4] == 0.0) {
        // Plain lon/lat axes when the CRS's longitudes and latitudes are WGS84's
        // (WGS84 itself, or a datum PROJ maps onto it unchanged such as NAD83's
        // ballpark): checked at the grid's corners and centre.
        const double degPerUnit = 360.0 / geo->_unitsPerTurn;
        LonLatAxes axes;
        axes.lon0Deg = (gt[0] + 0.5 * gt[1]) * degPerUnit;
        axes.dLonDeg = gt[1] * degPerUnit;
        axes.lat0Deg = (gt[3] + 0.5 * gt[5]) * degPerUnit;
        axes.dLatDeg = gt[5] * degPerUnit;
        bool same = true;
        for (const glm::dvec2 g : {glm::dvec2(0, 0), glm::dvec2(width - 1, 0),
                                   glm::dvec2(0, height - 1), glm::dvec2(width - 1, height - 1),
                                   glm::dvec2(0.5 * (width - 1), 0.5 * (height - 1))}) {
            const glm::dvec2 ll = geo->lonLatFromCrs(geo->crsFromGrid(g));
            const double lon = axes.lon0Deg + axes.dLonDeg * g.x,
                         lat = axes.lat0Deg + axes.dLatDeg * g.y;
            const double dLon = std::remainder(ll.x - lon, 360.0);
            same = same && std::abs(dLon) <= 1e-9 && std::abs(ll.y - lat) <= 1e-9;
        }
        if (same) geo->_lonLatAxes = axes;
    }
    return R(std::move(geo));
}

glm::dvec2 GdalGeoReference::gridFromCrs(glm::dvec2 crs) const {
    // Inverse of crsFromGrid: (px, py) = A⁻¹ (crs − t), grid = pixel − ½.
    const double det = _gt[1] * _gt[5] - _gt[2] * _gt[4];
    const double dx = crs.x - _gt[0], dy = crs.y - _gt[3];
    const double px = (_gt[5] * dx - _gt[2] * dy) / det, py = (-_gt[4] * dx + _gt[1] * dy) / det;
    return {px - 0.5, py - 0.5};
}

glm::dvec2 GdalGeoReference::lonLatFromGrid(glm::dvec2 grid) const {
    return lonLatFromCrs(crsFromGrid(grid));
}

glm::dvec2 GdalGeoReference::gridFromLonLat(glm::dvec2 lonLatDeg) const {
    return gridFromCrs(crsFromLonLat(lonLatDeg));
}

glm::dvec2 GdalGeoReference::worldFromCrs(glm::dvec2 crs) const { return (crs - _origin) * _scale; }

glm::dvec2 GdalGeoReference::crsFromWorld(glm::dvec2 world) const {
    return world / _scale + _origin;
}

glm::dvec2 GdalGeoReference::crsFromLonLat(glm::dvec2 lonLat) const {
    if (!_hasCrs) return crsFromWorld(lonLat);
    double x = lonLat.x, y = lonLat.y;
    if (_toCrs) {
        std::lock_guard lock(_mutex);
        GdalErrorCapture quiet;
        if (!_toCrs->Transform(1, &x, &y)) return glm::dvec2(kNaN);
    }
    // Longitudes near the DEM's: a DEM across the antimeridian (lon 179.5 .. 180.8)
    // is one grid, and lon -179.9 lies inside it.
    if (_unitsPerTurn > 0 && std::isfinite(x))
        x += _unitsPerTurn * std::round((_origin.x - x) / _unitsPerTurn);
    return {x, y};
}

glm::dvec2 GdalGeoReference::lonLatFromCrs(glm::dvec2 crs) const {
    if (!_hasCrs) return worldFromCrs(crs);
    if (!_fromCrs) return crs;
    double x = crs.x, y = crs.y;
    std::lock_guard lock(_mutex);
    GdalErrorCapture quiet;
    if (!_fromCrs->Transform(1, &x, &y)) return glm::dvec2(kNaN);
    return {x, y};
}

glm::dvec2 GdalGeoReference::crsFromGrid(glm::dvec2 ij) const {
    const double px = ij.x + 0.5, py = ij.y + 0.5;
    return {_gt[0] + _gt[1] * px + _gt[2] * py, _gt[3] + _gt[4] * px + _gt[5] * py};
}

glm::dvec3 GdalGeoReference::worldFromLonLatHeight(glm::dvec3 p) const {
    if (!_hasCrs) return p;  // "lon/lat" are world coordinates
    const glm::dvec2 xy = worldFromCrs(crsFromLonLat(glm::dvec2(p.x, p.y)));
    return {xy.x, xy.y, p.z};
}

glm::dvec3 GdalGeoReference::lonLatHeightFromWorld(glm::dvec3 w) const {
    if (!_hasCrs) return w;
    const glm::dvec2 ll = lonLatFromCrs(crsFromWorld(glm::dvec2(w.x, w.y)));
    return {ll.x, ll.y, w.z};
}

GridFrame GdalGeoReference::gridFrame(double exaggeration) const {
    // world = S · (A · (i + ½, j + ½) + t − origin), A = the geotransform's linear part.
    GridFrame frame;
    frame.xyFromGrid = glm::dmat2(glm::dvec2(_gt[1], _gt[4]) * _scale,   // column: d/di
                                  glm::dvec2(_gt[2], _gt[5]) * _scale);  // column: d/dj
    frame.xyOffset = worldFromCrs(crsFromGrid(glm::dvec2(0.0)));
    frame.exaggeration = exaggeration;
    return frame;
}

}  // namespace terracast::io
