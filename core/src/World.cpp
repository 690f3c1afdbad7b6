#include <terracast/core/World.h>

#include <cmath>

#include <terracast/core/Wgs84.h>

namespace terracast {

World World::flat(const GeoReference& geo, const GridFrame& frame) {
    World w;
    w._geo = &geo;
    w._frame = frame;
    return w;
}

World World::round(const GeoReference& geo, const Globe& globe, const GridFrame& frame) {
    World w;
    w._geo = &geo;
    w._globe = &globe;
    w._frame = frame;
    return w;
}

glm::dvec3 World::worldFromLonLatHeight(glm::dvec3 p) const {
    if (_globe) return wgs84::ecefFromLonLatHeight({p.x, p.y, p.z * _frame.exaggeration});
    glm::dvec3 w = _geo->worldFromLonLatHeight(p);
    w.z *= _frame.exaggeration;
    return w;
}

glm::dvec3 World::lonLatHeightFromWorld(glm::dvec3 w) const {
    if (_globe) {
        glm::dvec3 llh = wgs84::lonLatHeightFromEcef(w);
        llh.z /= _frame.exaggeration;
        return llh;
    }
    w.z /= _frame.exaggeration;
    return _geo->lonLatHeightFromWorld(w);
}

glm::dvec3 World::worldFromGrid(glm::dvec3 g) const {
    if (_globe) return _globe->ecefAt(glm::dvec2(g), g.z * _frame.exaggeration);
    return _frame.worldFromGrid(g);
}

glm::dvec3 World::gridFromWorld(glm::dvec3 w) const {
    if (_globe) {
        glm::dvec3 g = _globe->gridFromEcef(w, 0.5 * double(_globe->width() - 1));
        g.z /= _frame.exaggeration;
        return g;
    }
    return _frame.gridFromWorld(w);
}

LocalAxes World::axesAt(glm::dvec3 lonLatHeight) const {
    if (_globe) {
        const wgs84::Enu enu = wgs84::enuAt(lonLatHeight.x, lonLatHeight.y);
        return {enu.north, enu.east, enu.up};
    }
    if (!_geo->isGeographic()) return {};
    // True north is the world direction of a small step in latitude; this is where
    // the grid convergence of a projected CRS enters.
    const double step = lonLatHeight.y > 89.0 ? -1e-5 : 1e-5;
    const glm::dvec3 a = _geo->worldFromLonLatHeight(lonLatHeight);
    const glm::dvec3 b =
        _geo->worldFromLonLatHeight({lonLatHeight.x, lonLatHeight.y + step, lonLatHeight.z});
    glm::dvec2 n(b.x - a.x, b.y - a.y);
    if (step < 0) n = -n;
    const double len = glm::length(n);
    if (!(len > 0.0)) return {};
    n /= len;
    return {{n.x, n.y, 0.0}, {n.y, -n.x, 0.0}, {0.0, 0.0, 1.0}};
}

glm::dvec3 World::upAt(glm::dvec3 world) const {
    if (!_globe) return {0.0, 0.0, 1.0};
    const glm::dvec3 llh = wgs84::lonLatHeightFromEcef(world);
    return wgs84::normalAt(llh.x, llh.y);
}

namespace {

/// The map-frame position (height 0) of a longitude and latitude, if it maps.
std::optional<glm::dvec3> mapPointOf(const World& world, double lonDeg, double latDeg) {
    const glm::dvec3 w = world.geo().worldFromLonLatHeight(glm::dvec3(lonDeg, latDeg, 0.0));
    if (!std::isfinite(w.x) || !std::isfinite(w.y)) return std::nullopt;
    return w;
}

}  // namespace

std::optional<double> surfaceHeightAt(const HeightField& heights, const World& world, double lonDeg,
                                      double latDeg) {
    const auto w = mapPointOf(world, lonDeg, latDeg);
    if (!w) return std::nullopt;
    const glm::dvec3 g = world.mapFrame().gridFromWorld(*w);
    return surfaceHeight(heights, g.x, g.y);
}

std::optional<NearestSurface> nearestSurfaceAt(const HeightField& heights, const World& world,
                                               double lonDeg, double latDeg, int maxCells) {
    const auto mapped = mapPointOf(world, lonDeg, latDeg);
    if (!mapped) return std::nullopt;
    const glm::dvec3 w = *mapped;
    const glm::dvec3 g = world.mapFrame().gridFromWorld(w);
    const int width = heights.width(), height = heights.height();
    if (!(g.x >= 0.0 && g.y >= 0.0 && g.x <= width - 1 && g.y <= height - 1)) return std::nullopt;
    const int ci = int(std::lround(g.x)), cj = int(std::lround(g.y));
    std::optional<NearestSurface> best;
    double bestCells2 = 1e300;
    // Square rings around the nearest sample; once one holds a valid sample, rings
    // out to √2 times its distance may still hold a nearer one.
    for (int r = 0; r <= maxCells; ++r) {
        if (best && double(r - 1) * double(r - 1) > bestCells2) break;
        for (int dj = -r; dj <= r; ++dj) {
            const int j = cj + dj;
            if (j < 0 || j >= height) continue;
            const int step = (dj == -r || dj == r) ? 1 : 2 * r;
            for (int di = -r; di <= r; di += std::max(1, step)) {
                const int i = ci + di;
                if (i < 0 || i >= width) continue;
                const float z = heights.at(i, j);
                if (!std::isfinite(z)) continue;
                const double d2 = (i - g.x) * (i - g.x) + (j - g.y) * (j - g.y);
                if (d2 < bestCells2) {
                    bestCells2 = d2;
                    best = NearestSurface{{double(i), double(j)}, double(z), 0.0};
                }
            }
        }
    }
    if (best) {
        const glm::dvec3 p = world.mapFrame().worldFromGrid({best->grid.x, best->grid.y, 0.0});
        best->meters = glm::length(glm::dvec2(p.x - w.x, p.y - w.y));
    }
    return best;
}

}  // namespace terracast
