#include <terracast/core/Measurement.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/Geodesic.hpp>

#include <terracast/core/Camera.h>

namespace terracast {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDegPerRad = 180.0 / std::numbers::pi;

/// An angle in degrees reduced to [0, 360).
double normalizedDeg(double deg) {
    double a = std::fmod(deg, 360.0);
    if (a < 0.0) a += 360.0;
    return a >= 360.0 ? a - 360.0 : a;
}

/// Geodesic distance on WGS84, metres (NaN for positions outside the globe).
double geodesicMeters(double lat1, double lon1, double lat2, double lon2) {
    double s12 = kNaN;
    GeographicLib::Geodesic::WGS84().Inverse(lat1, lon1, lat2, lon2, s12);
    return s12;
}

MeasuredSegment segmentBetween(const MeasuredPoint& p, const MeasuredPoint& q) {
    MeasuredSegment s;
    double azi1 = kNaN, azi2 = kNaN;
    GeographicLib::Geodesic::WGS84().Inverse(p.latDeg, p.lonDeg, q.latDeg, q.lonDeg,
                                             s.geodesicMeters, azi1, azi2);
    s.azimuthDeg = normalizedDeg(azi1);
    const auto& earth = GeographicLib::Geocentric::WGS84();
    glm::dvec3 a, b;
    earth.Forward(p.latDeg, p.lonDeg, p.elevation, a.x, a.y, a.z);
    earth.Forward(q.latDeg, q.lonDeg, q.elevation, b.x, b.y, b.z);
    s.slantMeters = glm::length(b - a);
    s.heightDifference = q.elevation - p.elevation;
    return s;
}

/// Appends x to a CSV row with the shortest text that reads back to the same double;
/// nothing for NaN or infinity.
void appendNumber(std::string& row, double x) {
    if (!std::isfinite(x)) return;
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, x);
    row.append(buf, r.ptr);
}

}  // namespace

SurfaceReadout surfaceReadout(const Terrain& terrain, const World& world,
                              const SurfacePoint& point) {
    SurfaceReadout r;
    r.sampleHeight = r.slopeDeg = r.aspectDeg = kNaN;
    const HeightField& hf = terrain.heights;
    if (hf.cellsX() < 1 || hf.cellsY() < 1 || !std::isfinite(point.grid.x) ||
        !std::isfinite(point.grid.y))
        return r;
    r.sampleI = std::clamp(int(std::lround(point.grid.x)), 0, hf.width() - 1);
    r.sampleJ = std::clamp(int(std::lround(point.grid.y)), 0, hf.height() - 1);
    r.sampleHeight = hf.at(r.sampleI, r.sampleJ);

    // The hit triangle; a point that did not come from a hit finds its own.
    int i = point.cellI, j = point.cellJ, triangle = point.triangle;
    if (i < 0 || j < 0 || i >= hf.cellsX() || j >= hf.cellsY() || triangle < 0 || triangle > 1) {
        const double x = std::clamp(point.grid.x, 0.0, double(hf.cellsX()));
        const double y = std::clamp(point.grid.y, 0.0, double(hf.cellsY()));
        i = std::min(int(x), hf.cellsX() - 1);
        j = std::min(int(y), hf.cellsY() - 1);
        triangle = x - i >= y - j ? 0 : 1;
    }
    const TrianglePlane plane = trianglePlane(hf, i, j, triangle);
    // The gradient over grid (u, v) is (a, b); over metres east and north it is the
    // inverse transpose of the map from grid steps to (east, north) metres applied to
    // it: on a flat Earth the frame's xyFromGrid turned to true north (grid
    // convergence), on the round Earth the ellipsoid's own metric at the point.
    // Heights are samples, never exaggerated.
    const LocalAxes axes = world.axesAt(glm::dvec3(point.lonDeg, point.latDeg, point.elevation));
    glm::dmat2 metersFromGrid;
    if (const Globe* globe = world.globe()) {
        const glm::dvec2 g = point.grid;
        const glm::dvec3 di = globe->ecefAt(g + glm::dvec2(0.5, 0.0), 0.0) -
                              globe->ecefAt(g - glm::dvec2(0.5, 0.0), 0.0);
        const glm::dvec3 dj = globe->ecefAt(g + glm::dvec2(0.0, 0.5), 0.0) -
                              globe->ecefAt(g - glm::dvec2(0.0, 0.5), 0.0);
        metersFromGrid = glm::dmat2(glm::dvec2(glm::dot(di, axes.east), glm::dot(di, axes.north)),
                                    glm::dvec2(glm::dot(dj, axes.east), glm::dot(dj, axes.north)));
    } else {
        const glm::dmat2 xy = terrain.frame.xyFromGrid;
        const glm::dvec2 e(axes.east), n(axes.north);
        metersFromGrid = glm::dmat2(glm::dvec2(glm::dot(xy[0], e), glm::dot(xy[0], n)),
                                    glm::dvec2(glm::dot(xy[1], e), glm::dot(xy[1], n)));
    }
    const glm::dvec2 gradient =
        glm::transpose(glm::inverse(metersFromGrid)) * glm::dvec2(plane.a, plane.b);
    const double rise = glm::length(gradient);  // DEM unit per metre
    if (!std::isfinite(rise)) return r;
    r.slopeDeg = std::atan(rise) * kDegPerRad;
    if (rise == 0.0) return r;  // flat: no aspect
    // Downhill, as a compass bearing (east, north components of the gradient).
    const glm::dvec2 downhill = -gradient;
    r.aspectDeg = normalizedDeg(std::atan2(downhill.x, downhill.y) * kDegPerRad);
    return r;
}

MeasuredPoint measuredPoint(const SurfacePoint& point) {
    MeasuredPoint p;
    p.lonDeg = point.lonDeg;
    p.latDeg = point.latDeg;
    p.elevation = point.elevation;
    p.crs = point.crs;
    p.grid = point.grid;
    return p;
}

void Measurement::add(const MeasuredPoint& point) {
    if (!_points.empty()) _segments.push_back(segmentBetween(_points.back(), point));
    _points.push_back(point);
}

void Measurement::undo() {
    if (_points.empty()) return;
    _points.pop_back();
    if (!_segments.empty()) _segments.pop_back();
}

void Measurement::clear() {
    _points.clear();
    _segments.clear();
}

double Measurement::totalGeodesicMeters() const {
    double total = 0.0;
    for (const MeasuredSegment& s : _segments) total += s.geodesicMeters;
    return total;
}

std::string Measurement::text() const {
    std::string out;
    char line[256];
    for (std::size_t k = 0; k < _points.size(); ++k) {
        const MeasuredPoint& p = _points[k];
        std::snprintf(line, sizeof line, "point %zu: lat %.6f, lon %.6f, elevation %.2f\n", k + 1,
                      p.latDeg, p.lonDeg, p.elevation);
        out += line;
    }
    for (std::size_t k = 0; k < _segments.size(); ++k) {
        const MeasuredSegment& s = _segments[k];
        std::snprintf(line, sizeof line,
                      "segment %zu-%zu: geodesic %.2f m, azimuth %.2f deg, slant %.2f m, "
                      "height difference %+.2f\n",
                      k + 1, k + 2, s.geodesicMeters, s.azimuthDeg, s.slantMeters,
                      s.heightDifference);
        out += line;
    }
    std::snprintf(line, sizeof line, "total geodesic: %.2f m\n", totalGeodesicMeters());
    out += line;
    return out;
}

std::vector<ProfileSample> elevationProfile(const Terrain& terrain, const GeoReference& geo,
                                            const std::vector<MeasuredPoint>& points) {
    std::vector<ProfileSample> profile;
    if (points.size() < 2) return profile;
    const HeightField& hf = terrain.heights;

    auto sampleAt = [&](glm::dvec2 g) {
        ProfileSample s;
        s.elevation = surfaceHeight(hf, g.x, g.y).value_or(kNaN);
        const glm::dvec3 w = terrain.frame.worldFromGrid(glm::dvec3(g, 0.0));
        // GeoReference takes heights not exaggerated; only x, y matter here.
        const glm::dvec3 lonLat = geo.lonLatHeightFromWorld(
            glm::dvec3(w.x, w.y, std::isfinite(s.elevation) ? s.elevation : 0.0));
        s.lonDeg = lonLat.x;
        s.latDeg = lonLat.y;
        s.crs = geo.crsFromWorld(glm::dvec2(w.x, w.y));
        return s;
    };
    // Distance between consecutive samples: geodesic, or world metres for a DEM
    // without geography (its "lon/lat" are not degrees).
    auto step = [&](const ProfileSample& a, glm::dvec2 ga, const ProfileSample& b, glm::dvec2 gb) {
        if (geo.isGeographic()) return geodesicMeters(a.latDeg, a.lonDeg, b.latDeg, b.lonDeg);
        return glm::length(terrain.frame.xyFromGrid * (gb - ga));
    };

    // Where a leg crosses a grid line: its parameter t and the point, with the
    // coordinate of the line exact so the point lies on the cell edge.
    struct Crossing {
        double t;
        glm::dvec2 grid;
    };
    std::vector<Crossing> crossings;
    // Crossings closer than this (in t) are one point: a corner, or a leg's end.
    constexpr double kSamePoint = 1e-12;
    glm::dvec2 prevGrid = points.front().grid;
    profile.push_back(sampleAt(prevGrid));
    for (std::size_t k = 0; k + 1 < points.size(); ++k) {
        const glm::dvec2 a = points[k].grid, b = points[k + 1].grid;
        const glm::dvec2 d = b - a;
        crossings.clear();
        for (int axis = 0; axis < 2; ++axis) {
            if (d[axis] == 0.0) continue;
            const double lo = std::min(a[axis], b[axis]), hi = std::max(a[axis], b[axis]);
            for (double line = std::floor(lo) + 1.0; line < hi; line += 1.0) {
                const double t = (line - a[axis]) / d[axis];
                if (!(t > kSamePoint && t < 1.0 - kSamePoint)) continue;
                glm::dvec2 g = a + t * d;
                g[axis] = line;
                crossings.push_back({t, g});
            }
        }
        std::sort(crossings.begin(), crossings.end(),
                  [](const Crossing& p, const Crossing& q) { return p.t < q.t; });
        // A leg through a grid corner crosses both lines at one point (one cell less):
        // keep one, on both lines.
        std::size_t kept = 0;
        for (std::size_t n = 0; n < crossings.size(); ++n) {
            if (kept > 0 && crossings[n].t - crossings[kept - 1].t <= kSamePoint) {
                crossings[kept - 1].grid = glm::round(crossings[kept - 1].grid);
                continue;
            }
            crossings[kept++] = crossings[n];
        }
        crossings.resize(kept);
        crossings.push_back({1.0, b});  // the leg's end, once
        for (const Crossing& c : crossings) {
            ProfileSample s = sampleAt(c.grid);
            s.distanceMeters =
                profile.back().distanceMeters + step(profile.back(), prevGrid, s, c.grid);
            profile.push_back(s);
            prevGrid = c.grid;
        }
    }
    return profile;
}

std::string profileCsv(const std::vector<ProfileSample>& profile) {
    std::string csv = "distance_m,lon,lat,x,y,elevation\n";
    for (const ProfileSample& s : profile) {
        const double fields[] = {s.distanceMeters, s.lonDeg, s.latDeg,
                                 s.crs.x,          s.crs.y,  s.elevation};
        for (std::size_t f = 0; f < std::size(fields); ++f) {
            if (f > 0) csv += ',';
            appendNumber(csv, fields[f]);
        }
        csv += '\n';
    }
    return csv;
}

}  // namespace terracast
