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

std::optional<double> surfaceHeightAt(const HeightField& heights, const World& world, double lonDeg,
                                      double latDeg) {
    const glm::dvec3 w = world.geo().worldFromLonLatHeight(glm::dvec3(lonDeg, latDeg, 0.0));
    if (!std::isfinite(w.x) || !std::isfinite(w.y)) return std::nullopt;
    const glm::dvec3 g = world.mapFrame().gridFromWorld(w);
    return surfaceHeight(heights, g.x, g.y);
}

}  // namespace terracast
