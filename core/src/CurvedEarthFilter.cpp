// The round Earth viewshed's filter (CurvedEarthFilter.h).
#include "CurvedEarthFilter.h"

#include <terracast/core/LargeBuffer.h>

namespace terracast::detail {

CurvedEarthFilter::Window CurvedEarthFilter::windowOf(const Terrain& terrain, glm::dvec2 observer,
                                                      double maxDistanceMeters) {
    const int w = terrain.heights.width(), h = terrain.heights.height();
    const double spacing = terrain.globe->minSampleSpacingMeters();
    if (!(maxDistanceMeters > 0.0) || !(spacing > 0.0)) return {0, 0, w - 1, h - 1};
    const double cells = std::min(1.01 * maxDistanceMeters / spacing + 2.0, 1e9);
    auto span = [&](double centre, int samples, int& lo, int& hi) {
        lo = std::clamp(int(std::floor(centre - cells)), 0, samples - 2);
        hi = std::clamp(int(std::ceil(centre + cells)), lo + 1, samples - 1);
    };
    Window window{};
    span(observer.x, w, window.i0, window.i1);
    span(observer.y, h, window.j0, window.j1);
    return window;
}

CurvedEarthFilter::CurvedEarthFilter(const Terrain& terrain, const HoleTiles& holes,
                                     const World& world, const SightOrigin& origin,
                                     glm::dvec2 observerGrid, double observerHeight,
                                     double maxDistanceMeters)
    : _window(windowOf(terrain, observerGrid, maxDistanceMeters)),
      _holes(holes),
      _globe(*terrain.globe),
      _world(world),
      _true(terrain.heights),
      _origin(origin),
      _gridA(observerGrid),
      _zA(observerHeight),
      _foot(world.worldFromGrid(glm::dvec3(observerGrid, 0.0))),
      _drop((1.0 - origin.refraction) / (2.0 * wgs84::kMeanRadiusMeters)),
      _heights(correctedHeights(terrain.heights)),
      _pyramid(_heights.view(), terrain.pyramid.tileLog2()),
      _horizon(_heights.view(), observerGrid - glm::dvec2(_window.i0, _window.j0), observerHeight,
               SightHorizon::kViewshedBins) {
    _flat.heights = _heights.view();
    _flat.pyramid = _pyramid.view();
    _flat.frame = terrain.frame;
    auto metersTo = [&](glm::dvec2 step) {
        return glm::length(world.worldFromGrid(glm::dvec3(observerGrid + step, 0.0)) - _foot);
    };
    _cellMeters = {metersTo({1.0, 0.0}), metersTo({0.0, 1.0})};
}

std::optional<CurvedEarthFilter::Bound> CurvedEarthFilter::boundAt(glm::dvec2 grid, double z,
                                                                   glm::dvec3 to) const {
    const CurvedRay arc = detail::sightArc(_origin, to);
    const double length = arc.dirLength;
    if (!(length > 1.0) || !covers(int(grid.x), int(grid.y))) return std::nullopt;
    const glm::dvec2 ab = grid - _gridA;
    const glm::dvec3 mid = _globe.gridFromEcef(arc.at(0.5), _origin.nearI);
    const glm::dvec2 abMeters = ab * _cellMeters;
    const double tm =
        glm::dot((glm::dvec2(mid) - _gridA) * _cellMeters, abMeters) / glm::dot(abMeters, abMeters);
    if (!(tm > 0.25 && tm < 0.75)) return std::nullopt;  // NaN too
    const glm::dvec2 q = _gridA + tm * ab;
    const glm::dvec2 off = glm::abs(glm::dvec2(mid) - q);
    // Far off the segment (the other way round a wrapping grid): no parabola.
    if (!(off.x + off.y < 1.0 + 0.01 * (std::abs(ab.x) + std::abs(ab.y)))) return std::nullopt;
    const double ez = mid.z - (_zA + tm * (zBOf(grid, z) - _zA) + dropAt(q));
    Bound b;
    b.sag = KnotSchedule::sagBound(1.0, length, KnotSchedule::Use::Sight);
    b.e = 1.5 * (std::abs(ez) + _slope.x * off.x + _slope.y * off.y) / (4.0 * tm * (1.0 - tm)) +
          b.sag * (1.0 + _slope.x / _cellMeters.x + _slope.y / _cellMeters.y) +
          _drop * glm::dot(_cellMeters, _cellMeters) * 0.5 + 0.05;
    // The exact line's own stop: the same arithmetic on the same ends.
    b.tEndLow = b.tEndHigh = detail::endFractionOf(length, glm::length(grid - _origin.grid),
                                                   detail::ownTriangleCells(grid));
    b.length = length;
    if (!std::isfinite(b.e)) return std::nullopt;
    return b;
}

CurvedEarthFilter::CornerLines CurvedEarthFilter::cornerLines(int i, int j, double zLo,
                                                              double zHi) const {
    CornerLines c;
    c.zLo = zLo, c.zHi = zHi;
    const glm::dvec2 g(i, j);
    for (int k = 0; k < 2; ++k) {
        const double z = k == 0 ? zLo : zHi;
        if (const auto b = boundAt(g, z, _world.worldFromGrid(glm::dvec3(g, z))))
            c.e[k] = b->e, c.length[k] = b->length;
    }
    return c;
}

std::optional<CurvedEarthFilter::Bound> CurvedEarthFilter::blockBound(int i0, int j0, int i1,
                                                                      int j1, double zLo,
                                                                      double zHi) const {
    std::array<CornerLines, 4> lines;
    for (int c = 0; c < 4; ++c)
        lines[std::size_t(c)] = cornerLines(c % 2 ? i1 : i0, c / 2 ? j1 : j0, zLo, zHi);
    return blockBound(i0, j0, i1, j1, {&lines[0], &lines[1], &lines[2], &lines[3]});
}

std::optional<CurvedEarthFilter::Bound> CurvedEarthFilter::blockBound(
    int i0, int j0, int i1, int j1, const std::array<const CornerLines*, 4>& corners) const {
    double eLo = std::numeric_limits<double>::infinity(), eHi = -eLo, lLo = eLo, lHi = -eLo;
    double heights = 0.0;
    for (const CornerLines* c : corners) {
        for (int k = 0; k < 2; ++k) {
            if (!std::isfinite(c->e[k])) return std::nullopt;
            eLo = std::min(eLo, c->e[k]), eHi = std::max(eHi, c->e[k]);
            lLo = std::min(lLo, c->length[k]), lHi = std::max(lHi, c->length[k]);
        }
        heights = std::max(heights, c->zHi - c->zLo);
    }
    // Widely spread corners (large cells, lines of similar length): each target's
    // own bound is tighter, and the undecided lines would cost more than it. The
    // spread is weighed against the least envelope as it was when this was tuned,
    // with the polyline's sag floor at 2 cm (KnotSchedule::sagBound): the 5 mm floor
    // takes 1.1 · 1.5 cm times the slope factor off every envelope, and a quarter of
    // the smaller ones turned most blocks of 33 m cells away.
    const double tunedLo =
        eLo + 1.1 * 0.015 * (1.0 + _slope.x / _cellMeters.x + _slope.y / _cellMeters.y);
    if (!(eHi - eLo < 0.25 * tunedLo + 0.02)) return std::nullopt;
    const double reach = blockReachMeters(i0, j0, i1, j1) + 0.5 * heights + 1.0;
    lLo -= reach, lHi += reach;
    if (!(lLo > 1.0) || !std::isfinite(lHi)) return std::nullopt;
    // The targets' distances from A over the grid: from the box's nearest point to
    // its farthest corner (a part in 10^12 to spare for the rounding).
    const glm::dvec2 a = _origin.grid;
    const glm::dvec2 off(std::max({double(i0) - a.x, 0.0, a.x - double(i1)}),
                         std::max({double(j0) - a.y, 0.0, a.y - double(j1)}));
    const glm::dvec2 far(std::max(std::abs(double(i0) - a.x), std::abs(double(i1) - a.x)),
                         std::max(std::abs(double(j0) - a.y), std::abs(double(j1) - a.y)));
    const double own = detail::ownTriangleCells(glm::dvec2(i0, j0));  // every sample's
    Bound b;
    b.sag = KnotSchedule::sagBound(1.0, lHi, KnotSchedule::Use::Sight);
    b.e = eHi + (eHi - eLo) + 0.01;
    b.tEndLow = detail::endFractionOf(lHi, glm::length(far) * (1.0 + 1e-12), own);
    b.tEndHigh = detail::endFractionOf(lLo, glm::length(off) * (1.0 - 1e-12), own);
    return b;
}

double CurvedEarthFilter::blockReachMeters(int i0, int j0, int i1, int j1) const {
    auto at = [&](int i, int j) { return _world.worldFromGrid(glm::dvec3(i, j, 0.0)); };
    return 1.05 * 0.5 *
           std::max(glm::length(at(i1, j1) - at(i0, j0)), glm::length(at(i0, j1) - at(i1, j0)));
}

CurvedEarthFilter::Verdict CurvedEarthFilter::decide(glm::dvec2 grid, double z, const Bound& bound,
                                                     bool hiddenLikely, TraversalStats& stats,
                                                     glm::dvec2* witness,
                                                     std::span<const glm::dvec2> also) const {
    if (!covers(int(grid.x), int(grid.y))) return Verdict::Undecided;
    const glm::dvec2 ab = grid - _gridA;
    const double zB = zBOf(grid, z), e = bound.e, sag = bound.sag;
    if (!std::isfinite(zB)) return Verdict::Undecided;
    // The first crossing before tEnd of the segment moved by (side, lift), where it
    // is above the straight line from A of slope `slope`: over the span where the
    // horizon has the surface under that line (SightHorizon::clearSpan) there is
    // none, so only the rest is walked (SightHorizon::walkOutside). The lowered line
    // is above zA + t (dz − 4E) (its envelope is at most E · 4t), the raised one
    // above zA + t dz.
    const double length = glm::length(ab);
    auto crossingPast = [&](double side, double lift, double slope, double tEnd) {
        if (length > 4.0 * SightHorizon::kNear) {
            const auto span = _horizon.clearSpan(ab, slope, tEnd * length);
            if (span.to > span.from) {
                ++stats.horizonSpans;
                return SightHorizon::walkOutside(
                    span, length, tEnd, [&](double t0, double t1, int level) {
                        return crossing(grid, zB, side, lift, t1, stats, t0, level);
                    });
            }
        }
        return crossing(grid, zB, side, lift, tEnd, stats);
    };
    auto lowClear = [&] {
        return !crossingPast(-e, 0.0, (zB - _zA - 4.0 * e) / length, bound.tEndLow).valid();
    };
    // The raised line's height (crossing()'s three pieces) and its depth under
    // the filled surface at fraction t.
    auto raisedAt = [&](double t) {
        return _zA + sag + e * std::min({4.0 * t, 1.0, 4.0 * (1.0 - t)}) + t * (zB - _zA);
    };
    auto depthAt = [&](double t) {
        const glm::dvec2 at = _gridA + t * ab - glm::dvec2(_window.i0, _window.j0);
        return filledHeight(at) - raisedAt(t);
    };
    auto highBlocked = [&] {
        const Hit hit = crossingPast(e, sag, (zB - _zA) / length, bound.tEndHigh);
        const bool blocked = hit.valid() && !holeCell(hit.i + _window.i0, hit.j + _window.j0);
        if (blocked && witness) {
            // The obstruction the next targets try first: the deepest point of
            // the line's next cells under the surface (a deeper one serves more
            // of them), else the crossing itself.
            double best = double(hit.t), deepest = depthAt(best);
            const double step = 1.0 / std::max(length, 1.0);
            for (int k = 1; k <= kWitnessSearch; ++k) {
                const double t = double(hit.t) + k * step;
                if (!(t < bound.tEndHigh)) break;
                const double depth = depthAt(t);
                if (depth > deepest) best = t, deepest = depth;
            }
            *witness = _gridA + best * ab;
        }
        return blocked;
    };
    // A neighbour's obstruction: where the raised line passes it, is it under the
    // surface (by a millimetre more than the walk's float rounding)? Then the
    // raised line crosses the surface before it, the first time in a cell without
    // a hole when no hole lies along the way: the walk's verdict, without the walk.
    auto witnessBlocks = [&](glm::dvec2 point) {
        if (!std::isfinite(point.x)) return false;
        const double tw = glm::dot(point - _gridA, ab) / glm::dot(ab, ab);
        if (!(tw > 0.0 && tw < bound.tEndHigh)) return false;
        return depthAt(tw) > 1e-3 && !_holes.nearSegment(_gridA, _gridA + tw * ab, 1.0);
    };
    if (witness) {
        if (witnessBlocks(*witness)) return Verdict::Hidden;
        for (const glm::dvec2 other : also)
            if (witnessBlocks(other)) {
                *witness = other;
                return Verdict::Hidden;
            }
    }
    if (hiddenLikely) {
        if (highBlocked()) return Verdict::Hidden;
        if (lowClear()) return Verdict::Visible;
    } else {
        if (lowClear()) return Verdict::Visible;
        if (highBlocked()) return Verdict::Hidden;
    }
    return Verdict::Undecided;
}

bool CurvedEarthFilter::blockHidden(int i0, int j0, int i1, int j1, double slope,
                                    const Bound& bound, glm::dvec2 w) const {
    if (!std::isfinite(w.x) || !covers(i0, j0) || !covers(i1, j1)) return false;
    const double r = glm::length(w - _gridA);
    const glm::dvec2 off(std::max({double(i0) - _gridA.x, 0.0, _gridA.x - double(i1)}),
                         std::max({double(j0) - _gridA.y, 0.0, _gridA.y - double(j1)}));
    const double dMin = glm::length(off);
    if (!(r > 0.0 && r < dMin * bound.tEndHigh)) return false;
    // The corners' lines at radius r: the extreme directions of the block's.
    glm::dvec2 at[4];
    for (int c = 0; c < 4; ++c) {
        const glm::dvec2 corner(c % 2 ? i1 : i0, c / 2 ? j1 : j0);
        at[c] = _gridA + (r / glm::length(corner - _gridA)) * (corner - _gridA);
    }
    // The extreme crossings: the farthest apart.
    glm::dvec2 p = at[0], q = at[0];
    for (int a = 0; a < 4; ++a)
        for (int b = a + 1; b < 4; ++b)
            if (glm::length(at[a] - at[b]) > glm::length(p - q)) p = at[a], q = at[b];
    const double chord = glm::length(p - q);
    if (!(chord < std::min(0.5 * r, 64.0))) return false;  // near the observer: a wide arc
    // The arc from p to q in n pieces, each straying from its chord by at most
    // a thousandth of a cell (its sagitta). Along a chord the surface is linear
    // between its crossings of the cells' edges and diagonals: its least value is
    // at one of them or at an end. Over the sagitta the surface changes by at most
    // S_i + S_j per cell.
    const double turn =
        std::atan2(cross2(p - _gridA, q - _gridA), glm::dot(p - _gridA, q - _gridA));
    const double sagitta = r * (1.0 - std::cos(0.5 * turn));
    const int pieces = std::clamp(int(std::ceil(std::sqrt(sagitta / 1e-3))), 1, 64);
    const double pieceSagitta = r * (1.0 - std::cos(0.5 * turn / pieces));
    const glm::dvec2 origin(_window.i0, _window.j0);
    auto onArc = [&](int k) {  // in the window's grid
        const double a = turn * k / pieces, c = std::cos(a), sn = std::sin(a);
        const glm::dvec2 u = p - _gridA;
        return _gridA + glm::dvec2(c * u.x - sn * u.y, sn * u.x + c * u.y) - origin;
    };
    double ground = std::numeric_limits<double>::infinity();
    glm::dvec2 from = onArc(0);
    for (int k = 1; k <= pieces; ++k) {
        const glm::dvec2 to = onArc(k), d = to - from;
        const double hFrom = filledHeight(from), hTo = filledHeight(to);
        if (std::isnan(hFrom) || std::isnan(hTo)) return false;  // off the grid
        ground = std::min({ground, hFrom, hTo});
        detail::forEachCellCrossing(from, d, 0.0, 1.0, [&](double t) {
            ground = std::min(ground, filledHeight(from + t * d));
        });
        from = to;
    }
    ground -= (_slope.x + _slope.y) * (pieceSagitta + 1e-9);
    const double line = _zA + bound.sag + bound.e + r * slope;
    // Every crossing lies within an arc's length (under 1.6 chords) of at[0]'s.
    return line < ground - 1e-3 && !_holes.nearSegment(_gridA, at[0], 1.0 + 1.6 * chord);
}

double CurvedEarthFilter::steepestLine(int i0, int i1, int j, double targetHeight) const {
    // The largest rise |rise| / d², d the distance from A: the steepest slope's sign
    // and square (monotone in it), a division per target where the slope took a root
    // too, kRun samples at a time with kRun independent maxima. The root's and the
    // division's rounding (parts in 10^16) are covered by a part in 10^12.
    constexpr int kRun = 16;
    const double dy = double(j) - _gridA.y, dy2 = dy * dy, base = targetHeight - _zA;
    std::array<double, kRun> keys;
    keys.fill(-std::numeric_limits<double>::infinity());
    std::array<float, kRun> heights;
    for (int i = i0; i <= i1; i += kRun) {
        const int count = std::min(kRun, i1 + 1 - i);
        _flat.heights.copyRow(j - _window.j0, i - _window.i0, count, heights.data());
        for (int k = 0; k < count; ++k) {
            const double rise = double(heights[std::size_t(k)]) + base;
            const double dx = double(i + k) - _gridA.x;
            const double key = rise * std::abs(rise) / (dx * dx + dy2);
            keys[std::size_t(k)] = key > keys[std::size_t(k)] ? key : keys[std::size_t(k)];
        }
    }
    double key = keys[0];
    for (const double k : keys) key = k > key ? k : key;
    const double slope = std::copysign(std::sqrt(std::abs(key)), key);
    return std::isfinite(slope) ? slope + 1e-12 * std::abs(slope) : slope;
}

template <class Get>
glm::dvec2 CurvedEarthFilter::steepest(const Get& get, int w, int rows) {
    std::vector<glm::dvec2> perRow(std::size_t(rows), glm::dvec2(0.0));
    tbb::parallel_for(0, rows, [&](int j) {
        glm::dvec2 m(0.0);
        for (int i = 0; i < w; ++i) {
            const double here = double(get(i, j));
            if (i + 1 < w) m.x = std::max(m.x, std::abs(double(get(i + 1, j)) - here));
            if (j + 1 < rows) m.y = std::max(m.y, std::abs(double(get(i, j + 1)) - here));
        }
        perRow[std::size_t(j)] = m;
    });
    glm::dvec2 s(0.0);
    for (const glm::dvec2& m : perRow) s = glm::max(s, m);
    return s;
}

void CurvedEarthFilter::fillHoles(std::vector<float>& h, int w, int rows) {
    const glm::dvec2 s = steepest(  // over the true neighbours
        [&](int i, int j) { return h[std::size_t(j) * std::size_t(w) + std::size_t(i)]; }, w, rows);
    // The holes as runs of samples along rows, in row-major order: the sweeps visit
    // only them (a DEM's holes are a small part of it).
    struct Run {
        int j, i0, i1;  ///< samples [i0, i1] of row j
    };
    std::vector<Run> runs;
    for (int j = 0; j < rows; ++j) {
        const float* row = h.data() + std::size_t(j) * std::size_t(w);
        for (int i = 0; i < w; ++i) {
            if (!std::isnan(row[i])) continue;
            const int i0 = i;
            while (i + 1 < w && std::isnan(row[i + 1])) ++i;
            runs.push_back({j, i0, i});
        }
    }
    for (const Run& r : runs)
        std::fill_n(h.begin() + std::ptrdiff_t(r.j) * w + r.i0, r.i1 - r.i0 + 1,
                    -std::numeric_limits<float>::infinity());
    auto relax = [&](std::size_t p, std::size_t from, double step) {
        h[p] = std::max(h[p], float(double(h[from]) - step));
    };
    // A pair of sweeps fills every hole sample with a monotone path to the border;
    // a winding hole takes more.
    for (bool unfilled = !runs.empty(); unfilled;) {
        for (const Run& r : runs)
            for (int i = r.i0; i <= r.i1; ++i) {
                const std::size_t p = std::size_t(r.j) * std::size_t(w) + std::size_t(i);
                if (i > 0) relax(p, p - 1, s.x);
                if (r.j > 0) relax(p, p - std::size_t(w), s.y);
            }
        unfilled = false;
        for (auto r = runs.rbegin(); r != runs.rend(); ++r)
            for (int i = r->i1; i >= r->i0; --i) {
                const std::size_t p = std::size_t(r->j) * std::size_t(w) + std::size_t(i);
                if (i + 1 < w) relax(p, p + 1, s.x);
                if (r->j + 1 < rows) relax(p, p + std::size_t(w), s.y);
                unfilled = unfilled || std::isinf(h[p]);
            }
    }
}

HeightGrid CurvedEarthFilter::correctedHeights(const HeightField& hf) {
    const int i0 = _window.i0, j0 = _window.j0;
    const int w = _window.i1 - i0 + 1, rows = _window.j1 - j0 + 1;
    std::vector<float> filled;
    if (_holes.holeSamples() > 0) {
        filled = largeBuffer(std::size_t(w) * std::size_t(rows), 0.0f);
        for (int j = 0; j < rows; ++j)
            hf.copyRow(j0 + j, i0, w, filled.data() + std::size_t(j) * std::size_t(w));
        fillHoles(filled, w, rows);
    }
    // Row j of the (filled) samples into `into`.
    auto load = [&](int j, std::vector<float>& into) {
        if (filled.empty())
            hf.copyRow(j0 + j, i0, w, into.data());
        else
            std::copy_n(filled.begin() + std::ptrdiff_t(j) * w, w, into.begin());
    };
    HeightGrid out(w, rows);
    // S (steepest() over the filled samples) in the same pass: each row's rises.
    std::vector<glm::dvec2> rises(std::size_t(rows), glm::dvec2(0.0));
    tbb::parallel_for(tbb::blocked_range<int>(0, rows), [&](const tbb::blocked_range<int>& js) {
        // One each per range: the row's squared distances from the foot, its
        // samples, the next row's samples and the row's h'.
        const std::size_t n = std::size_t(w);
        std::vector<double> distances(n);
        std::vector<float> here(n), below(n), lowered(n);
        load(js.begin(), here);
        for (int j = js.begin(); j < js.end(); ++j) {
            const bool last = j + 1 >= rows;
            if (!last) load(j + 1, below);
            _globe.squaredDistanceRow(j0 + j, i0, w, _foot, distances.data());
            glm::dvec2 rise(0.0);
            for (int i = 0; i < w; ++i) {
                const std::size_t k = std::size_t(i);
                const double h = double(here[k]);
                if (i + 1 < w) rise.x = std::max(rise.x, std::abs(double(here[k + 1]) - h));
                if (!last) rise.y = std::max(rise.y, std::abs(double(below[k]) - h));
                lowered[k] = float(h - _drop * distances[k]);
            }
            out.setRow(j, 0, lowered);
            rises[std::size_t(j)] = rise;
            std::swap(here, below);
        }
    });
    for (const glm::dvec2& rise : rises) _slope = glm::max(_slope, rise);
    return out;
}

Hit CurvedEarthFilter::crossing(glm::dvec2 grid, double zB, double side, double lift, double tEnd,
                                TraversalStats& stats, double tStart, int startLevel) const {
    const glm::dvec2 ab = grid - _gridA;
    const glm::dvec2 a = _gridA - glm::dvec2(_window.i0, _window.j0);  // the window's grid
    const double dz = zB - _zA;
    const double z0 = _zA + lift;
    struct Piece {
        double originZ, dirZ, t0, t1;
    };
    const Piece pieces[] = {{z0, dz + 4.0 * side, 0.0, 0.25},
                            {z0 + side, dz, 0.25, 0.75},
                            {z0 + 4.0 * side, dz - 4.0 * side, 0.75, tEnd}};
    for (std::size_t n = 0; n < 3; ++n) {
        const Piece& p = pieces[n];
        const double from = std::max(p.t0, tStart), to = std::min(p.t1, tEnd);
        if (!(from < to)) continue;
        const GridRay ray{glm::vec3(float(a.x), float(a.y), float(p.originZ)),
                          glm::vec3(float(ab.x), float(ab.y), float(p.dirZ))};
        // The joint with the piece before: a crossing there can fall between the
        // two pieces' float roundings (PathWalk::crossingAtKnot).
        if (n > 0 && from == p.t0) {
            const glm::dvec3 q = glm::dvec3(ray.origin) + p.t0 * glm::dvec3(ray.dir);
            const double before =
                double(float(pieces[n - 1].originZ)) + p.t0 * double(float(pieces[n - 1].dirZ));
            const auto ground = surfaceHeight(_flat.heights, q.x, q.y);
            if (ground && q.z <= *ground && before > *ground) {
                const int i = std::min(int(q.x), _flat.heights.cellsX() - 1),
                          j = std::min(int(q.y), _flat.heights.cellsY() - 1);
                return {float(p.t0), i, j, 0};
            }
        }
        const Hit hit =
            castRay(_flat, ray, Traversal::Pyramid, float(from), stats, startLevel, float(to));
        if (hit.valid()) return hit;
    }
    return {};
}

}  // namespace terracast::detail
