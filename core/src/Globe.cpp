#include <terracast/core/Globe.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <terracast/core/Check.h>
#include <terracast/core/Wgs84.h>

namespace terracast {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// Lattice spacing aimed at on the ground, and the most nodes per side.
constexpr double kLatticeSpacingMeters = 1000.0;
constexpr int kMaxLatticeNodes = 257;
/// Extra margin of the stereographic lattice around the grid, per side (fraction).
constexpr double kInverseMargin = 0.1;

bool finite(glm::dvec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
}  // namespace

glm::dvec3 Globe::Lattice::at(glm::dvec2 p) const {
    const glm::dvec2 u = (p - origin) / step;
    // Clamped to the last cell, which extends linearly beyond the lattice.
    const int a = std::clamp(int(std::floor(u.x)), 0, nx - 2);
    const int b = std::clamp(int(std::floor(u.y)), 0, ny - 2);
    const double fx = u.x - double(a), fy = u.y - double(b);
    const std::size_t k = std::size_t(b) * std::size_t(nx) + std::size_t(a);
    const glm::dvec3 v00 = values[k], v10 = values[k + 1];
    const glm::dvec3 v01 = values[k + std::size_t(nx)], v11 = values[k + std::size_t(nx) + 1];
    return (v00 * (1.0 - fx) + v10 * fx) * (1.0 - fy) + (v01 * (1.0 - fx) + v11 * fx) * fy;
}

std::shared_ptr<const Globe> Globe::create(const GridGeography& geography, int width, int height) {
    TERRACAST_CHECK(width >= 2 && height >= 2);
    std::shared_ptr<Globe> g(new Globe());
    g->_width = width;
    g->_height = height;
    g->_axes = geography.lonLatAxes();
    if (g->_axes) {
        const double span = std::abs(g->_axes->dLonDeg) * double(width - 1);
        if (std::abs(span - 360.0) <= 1e-9 * 360.0) g->_columnsPerTurn = double(width - 1);
        g->_columnTrig.resize(std::size_t(width));
        for (int i = 0; i < width; ++i) {
            const double lam = glm::radians(g->lonLatAt(glm::dvec2(i, 0.0)).x);
            g->_columnTrig[std::size_t(i)] = {std::cos(lam), std::sin(lam)};
        }
    } else {
        g->buildLattices(geography);
    }
    // Latitude reach over the border, spacing at the corners and the centre.
    const double w = double(width - 1), h = double(height - 1);
    for (int k = 0; k <= 64; ++k) {
        const double f = double(k) / 64.0;
        for (const glm::dvec2 p : {glm::dvec2(f * w, 0), glm::dvec2(f * w, h), glm::dvec2(0, f * h),
                                   glm::dvec2(w, f * h)}) {
            const double lat = g->lonLatAt(p).y;
            if (std::isfinite(lat)) g->_maxAbsLatDeg = std::max(g->_maxAbsLatDeg, std::abs(lat));
        }
    }
    g->_minSpacingMeters = std::numeric_limits<double>::infinity();
    for (const glm::dvec2 p :
         {glm::dvec2(0, 0), glm::dvec2(w - 1, 0), glm::dvec2(0, h - 1), glm::dvec2(w - 1, h - 1),
          glm::dvec2(std::floor(w / 2), std::floor(h / 2))}) {
        const glm::dvec3 e = g->ecefAt(p, 0.0);
        for (const glm::dvec2 d : {glm::dvec2(1, 0), glm::dvec2(0, 1)}) {
            const double s = glm::length(g->ecefAt(p + d, 0.0) - e);
            // Rows at a pole have no extent along them.
            if (s > 1e-3) g->_minSpacingMeters = std::min(g->_minSpacingMeters, s);
        }
    }
    if (!std::isfinite(g->_minSpacingMeters)) g->_minSpacingMeters = 1.0;
    return g;
}

glm::dvec2 Globe::stereographic(glm::dvec3 n) const {
    const double d = 1.0 + glm::dot(n, _centreNormal);
    return glm::dvec2(glm::dot(n, _east), glm::dot(n, _north)) / d;
}

glm::dvec3 Globe::normalFromStereographic(glm::dvec2 s) const {
    const double q = glm::dot(s, s);
    return ((2.0 * s.x) * _east + (2.0 * s.y) * _north + (1.0 - q) * _centreNormal) / (1.0 + q);
}

void Globe::buildLattices(const GridGeography& geo) {
    const double w = double(_width - 1), h = double(_height - 1);
    auto exactNormal = [&](glm::dvec2 grid) {
        const glm::dvec2 ll = geo.lonLatFromGrid(grid);
        if (!std::isfinite(ll.x) || !std::isfinite(ll.y)) return glm::dvec3(kNaN);
        return wgs84::normalAt(ll.x, ll.y);
    };
    const glm::dvec2 centre(0.5 * w, 0.5 * h);
    const glm::dvec2 centreLonLat = geo.lonLatFromGrid(centre);
    const wgs84::Enu enu = wgs84::enuAt(centreLonLat.x, centreLonLat.y);
    _centreNormal = enu.up;
    _east = enu.east;
    _north = enu.north;

    // Grid → normal, nodes every `stride` samples, about a kilometre apart (at most
    // kMaxLatticeNodes a side). On a grid of samples coarser than a kilometre that is
    // a fraction of a sample: the lattices' errors grow with the square of their
    // spacing, and nodes at the samples of a grid of 25 km cells (an EEA tile in LAEA
    // Europe) put points inside its cells 6 m off (a grazing ray's hit on a 4 % slope
    // 10 m off along it).
    const glm::dvec3 e0 = wgs84::ellipsoidPointFromNormal(exactNormal(centre));
    const double spacing = std::max(
        glm::length(wgs84::ellipsoidPointFromNormal(exactNormal(centre + glm::dvec2(1, 0))) - e0),
        1e-3);
    const double perKilometre = kLatticeSpacingMeters / spacing;
    const double fewest = std::max(w, h) / double(kMaxLatticeNodes - 1);
    const double stride = std::max(perKilometre >= 1.0 ? std::floor(perKilometre) : perKilometre,
                                   fewest > 1.0 ? std::ceil(fewest) : fewest);
    _normals.nx = int(std::ceil(w / stride)) + 1;
    _normals.ny = int(std::ceil(h / stride)) + 1;
    _normals.origin = glm::dvec2(0.0);
    _normals.step = glm::dvec2(stride);
    _normals.values.resize(std::size_t(_normals.nx) * std::size_t(_normals.ny));
    for (int b = 0; b < _normals.ny; ++b)
        for (int a = 0; a < _normals.nx; ++a)
            _normals.values[std::size_t(b) * std::size_t(_normals.nx) + std::size_t(a)] =
                exactNormal(glm::dvec2(a, b) * stride);

    // Stereographic plane about the centre → grid, over the grid's border plus a margin.
    glm::dvec2 lo(std::numeric_limits<double>::infinity()), hi(-lo);
    for (int k = 0; k <= 256; ++k) {
        const double f = double(k) / 256.0;
        for (const glm::dvec2 p : {glm::dvec2(f * w, 0), glm::dvec2(f * w, h), glm::dvec2(0, f * h),
                                   glm::dvec2(w, f * h)}) {
            const glm::dvec3 n = exactNormal(p);
            if (!finite(n)) continue;
            const glm::dvec2 s = stereographic(n);
            lo = glm::min(lo, s);
            hi = glm::max(hi, s);
        }
    }
    const glm::dvec2 size = glm::max(hi - lo, glm::dvec2(1e-9));
    lo -= kInverseMargin * size;
    hi += kInverseMargin * size;
    _gridOf.nx = _normals.nx;
    _gridOf.ny = _normals.ny;
    _gridOf.origin = lo;
    _gridOf.step = (hi - lo) / glm::dvec2(_gridOf.nx - 1, _gridOf.ny - 1);
    _gridOf.values.resize(std::size_t(_gridOf.nx) * std::size_t(_gridOf.ny));
    auto exactGrid = [&](glm::dvec2 s) {
        const glm::dvec2 g =
            geo.gridFromLonLat(wgs84::lonLatFromNormal(normalFromStereographic(s)));
        return glm::dvec3(g, 0.0);
    };
    for (int b = 0; b < _gridOf.ny; ++b)
        for (int a = 0; a < _gridOf.nx; ++a)
            _gridOf.values[std::size_t(b) * std::size_t(_gridOf.nx) + std::size_t(a)] =
                exactGrid(_gridOf.origin + glm::dvec2(a, b) * _gridOf.step);

    // The error of both lattices at cell centres (a subset of at most 48 × 48 cells,
    // where bilinear interpolation errs most), in metres on the ground.
    double worst = 0;
    const int sx = std::max(1, (_normals.nx - 1) / 48), sy = std::max(1, (_normals.ny - 1) / 48);
    for (int b = 0; b + 1 < _normals.ny; b += sy)
        for (int a = 0; a + 1 < _normals.nx; a += sx) {
            const glm::dvec2 grid = (glm::dvec2(a, b) + 0.5) * stride;
            const glm::dvec3 exact = exactNormal(grid);
            if (!finite(exact)) continue;
            const glm::dvec3 fast = glm::normalize(_normals.at(grid));
            if (finite(fast))
                worst = std::max(worst, glm::length(fast - exact) * wgs84::kSemiMajorMeters);
        }
    const int tx = std::max(1, (_gridOf.nx - 1) / 48), ty = std::max(1, (_gridOf.ny - 1) / 48);
    for (int b = 0; b + 1 < _gridOf.ny; b += ty)
        for (int a = 0; a + 1 < _gridOf.nx; a += tx) {
            const glm::dvec2 s = _gridOf.origin + (glm::dvec2(a, b) + 0.5) * _gridOf.step;
            const glm::dvec3 exact = exactGrid(s);
            const glm::dvec3 fast = _gridOf.at(s);
            // Only where the cell lies on the grid: beyond it the map only has to
            // keep points off the grid.
            if (!finite(exact) || !finite(fast) || exact.x < -1 || exact.y < -1 ||
                exact.x > w + 1 || exact.y > h + 1)
                continue;
            worst = std::max(worst, glm::length(glm::dvec2(fast - exact)) * spacing);
        }
    _mapErrorMeters = 2.0 * worst + 1e-3;
}

glm::dvec2 Globe::lonLatAt(glm::dvec2 grid) const {
    if (_axes)
        return {_axes->lon0Deg + _axes->dLonDeg * grid.x, _axes->lat0Deg + _axes->dLatDeg * grid.y};
    return wgs84::lonLatFromNormal(normalAt(grid));
}

glm::dvec3 Globe::normalAt(glm::dvec2 grid) const {
    if (_axes) {
        const glm::dvec2 ll = lonLatAt(grid);
        return wgs84::normalAt(ll.x, ll.y);
    }
    return glm::normalize(_normals.at(grid));
}

glm::dvec3 Globe::ecefAt(glm::dvec2 grid, double heightMeters) const {
    const glm::dvec3 n = normalAt(grid);
    return wgs84::ellipsoidPointFromNormal(n) + heightMeters * n;
}

void Globe::ecefRow(int j, int i0, int count, glm::dvec3* out) const {
    if (_axes) {
        // The row's point on the meridian of longitude 0, turned to each column's.
        const double phi = glm::radians(lonLatAt(glm::dvec2(0.0, j)).y);
        const glm::dvec3 meridian =
            wgs84::ellipsoidPointFromNormal(glm::dvec3(std::cos(phi), 0.0, std::sin(phi)));
        for (int k = 0; k < count; ++k) {
            const int i = i0 + k;
            // Columns beyond the grid (none in the viewshed's use) the slow way.
            if (i < 0 || i >= _width) {
                out[k] = ecefAt(glm::dvec2(i, j), 0.0);
                continue;
            }
            const glm::dvec2 lon = _columnTrig[std::size_t(i)];
            out[k] = {meridian.x * lon.x, meridian.x * lon.y, meridian.z};
        }
        return;
    }
    // The normals' bilinear interpolation is linear along a row within a lattice
    // cell: a + f · b, f the fraction across the cell. Its point on the ellipsoid,
    // ellipsoidPointFromNormal(normalize(m)) for the interpolated m, is in one root:
    // a (m_x, m_y, (1 − e²) m_z) / √(m_x² + m_y² + (1 − e²) m_z²).
    const Lattice& l = _normals;
    const double v = (double(j) - l.origin.y) / l.step.y;
    const int b = std::clamp(int(std::floor(v)), 0, l.ny - 2);
    const double fy = v - double(b);
    constexpr double kPolar = 1.0 - wgs84::kEccentricitySquared;
    for (int k = 0; k < count;) {
        const double u = (double(i0 + k) - l.origin.x) / l.step.x;
        const int a = std::clamp(int(std::floor(u)), 0, l.nx - 2);
        const std::size_t n = std::size_t(b) * std::size_t(l.nx) + std::size_t(a);
        const glm::dvec3 v00 = l.values[n], v10 = l.values[n + 1];
        const glm::dvec3 v01 = l.values[n + std::size_t(l.nx)],
                         v11 = l.values[n + std::size_t(l.nx) + 1];
        const glm::dvec3 base = v00 * (1.0 - fy) + v01 * fy;
        const glm::dvec3 slope = (v10 * (1.0 - fy) + v11 * fy) - base;
        // The samples in this cell (the last cell extends beyond the lattice).
        const double cellEnd = a + 2 < l.nx ? l.origin.x + double(a + 1) * l.step.x
                                            : std::numeric_limits<double>::infinity();
        const double perColumn = 1.0 / l.step.x, fx0 = (l.origin.x) / l.step.x + double(a);
        do {
            const double fx = double(i0 + k) * perColumn - fx0;
            const glm::dvec3 m = base + fx * slope;
            const double scale =
                wgs84::kSemiMajorMeters / std::sqrt(m.x * m.x + m.y * m.y + kPolar * m.z * m.z);
            out[k] = {scale * m.x, scale * m.y, scale * kPolar * m.z};
            ++k;
        } while (k < count && double(i0 + k) < cellEnd);
    }
}

void Globe::squaredDistanceRow(int j, int i0, int count, glm::dvec3 from, double* out) const {
    auto exact = [&](int k0, int n) {  // through ecefRow, a few hundred points at a time
        std::array<glm::dvec3, 256> points;
        for (int k = k0; k < k0 + n; k += int(points.size())) {
            const int m = std::min(int(points.size()), k0 + n - k);
            ecefRow(j, i0 + k, m, points.data());
            for (int q = 0; q < m; ++q) {
                const glm::dvec3 d = points[std::size_t(q)] - from;
                out[k + q] = glm::dot(d, d);
            }
        }
    };
    if (_axes) return exact(0, count);
    const Lattice& l = _normals;
    for (int k = 0; k < count;) {
        // The run of samples in one lattice cell (the last cell extends beyond the
        // lattice), at most two cells long.
        const double u = (double(i0 + k) - l.origin.x) / l.step.x;
        const int a = std::clamp(int(std::floor(u)), 0, l.nx - 2);
        const double cellEnd = a + 2 < l.nx ? l.origin.x + double(a + 1) * l.step.x
                                            : std::numeric_limits<double>::infinity();
        int n = 1;
        while (k + n < count && double(i0 + k + n) < cellEnd && n < 2 * int(l.step.x) + 2) ++n;
        if (n < 4) {
            exact(k, n);
            k += n;
            continue;
        }
        // Newton's form through the run's first, middle and last points.
        const int m = n / 2;
        exact(k, 1), exact(k + m, 1), exact(k + n - 1, 1);
        const double f0 = out[k], fm = out[k + m], f1 = out[k + n - 1];
        const double d01 = (fm - f0) / double(m), d12 = (f1 - fm) / double(n - 1 - m);
        const double d2 = (d12 - d01) / double(n - 1);
        for (int q = 1; q < n - 1; ++q)
            if (q != m) out[k + q] = f0 + double(q) * (d01 + double(q - m) * d2);
        k += n;
    }
}

glm::dvec3 Globe::gridFromEcef(glm::dvec3 ecef, double nearI) const {
    const wgs84::NormalHeight nh = wgs84::normalHeightFromEcef(ecef);
    if (_axes) {
        const glm::dvec2 ll = wgs84::lonLatFromNormal(nh.normal);
        double i = (ll.x - _axes->lon0Deg) / _axes->dLonDeg;
        const double perTurn = 360.0 / std::abs(_axes->dLonDeg);
        if (_columnsPerTurn > 0) {
            i += perTurn * std::round((nearI - i) / perTurn);
        } else {
            // Within half a turn of the grid's centre (a grid across the antimeridian).
            const double centre = 0.5 * double(_width - 1);
            i += perTurn * std::round((centre - i) / perTurn);
        }
        return {i, (ll.y - _axes->lat0Deg) / _axes->dLatDeg, nh.heightMeters};
    }
    const glm::dvec3 g = _gridOf.at(stereographic(nh.normal));
    return {g.x, g.y, nh.heightMeters};
}

}  // namespace terracast
