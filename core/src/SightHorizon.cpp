// The horizon around an eye (SightHorizon.h).
#include <terracast/core/SightHorizon.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <terracast/core/LargeBuffer.h>

namespace terracast {

namespace {
// f(t) = a t − c t², t ∈ [0, 1]: a monotone stand-in for atan(t) · 4 / π.
constexpr double kA = 1.2732, kC = kA - 1.0;
double octantOf(double t) { return t * (kA - kC * t); }
double octantInverse(double f) {
    return (kA - std::sqrt(std::max(kA * kA - 4.0 * kC * f, 0.0))) / (2.0 * kC);
}

}  // namespace

double pseudoAngle(glm::dvec2 d) {
    const double ax = std::abs(d.x), ay = std::abs(d.y);
    // Each octant from its start: the ratio of the smaller to the larger component,
    // run backwards in the octants that end on an axis.
    const bool steep = ay > ax;
    const double f = steep ? octantOf(ax / ay) : octantOf(ay / ax);
    if (d.x > 0.0 && d.y >= 0.0) return steep ? 2.0 - f : f;
    if (d.x <= 0.0 && d.y > 0.0) return steep ? 2.0 + f : 4.0 - f;
    if (d.x < 0.0 && d.y <= 0.0) return steep ? 6.0 - f : 4.0 + f;
    return steep ? 6.0 + f : (f > 0.0 ? 8.0 - f : 0.0);
}

glm::dvec2 directionOfPseudoAngle(double phi) {
    phi = std::clamp(phi, 0.0, 8.0);
    const int octant = std::min(int(phi), 7);
    const double u = phi - octant;
    // Octants 0, 2, 4, 6 start on an axis: f = u; 1, 3, 5, 7 end on one: f = 1 − u.
    const double t = octantInverse(octant % 2 == 0 ? u : 1.0 - u);
    switch (octant) {
        case 0:
            return {1.0, t};
        case 1:
            return {t, 1.0};
        case 2:
            return {-t, 1.0};
        case 3:
            return {-1.0, t};
        case 4:
            return {-1.0, -t};
        case 5:
            return {-t, -1.0};
        case 6:
            return {t, -1.0};
        default:
            return {1.0, -t};
    }
}

SightHorizon::SightHorizon(const HeightField& heights, glm::dvec2 eye, double zEye,
                           std::size_t maxBins)
    : _zEye(zEye) {
    const double cx = heights.cellsX(), cy = heights.cellsY();
    const glm::dvec2 corners[4] = {{0.0, 0.0}, {cx, 0.0}, {0.0, cy}, {cx, cy}};
    const bool inside = eye.x >= 0.0 && eye.y >= 0.0 && eye.x <= cx && eye.y <= cy;
    double farthest = 0.0;
    for (const glm::dvec2 c : corners) farthest = std::max(farthest, glm::length(c - eye));
    // How far the grid reaches from the eye within the wedge [phi0, phi1]: the
    // farthest vertex of the grid's rectangle cut by the wedge (the rays' exits
    // and the rectangle's corners within it). The eye outside: the farthest corner.
    auto exitOf = [&](double phi0, double phi1) {
        if (!inside) return farthest;
        auto along = [&](double phi) {
            const glm::dvec2 d = directionOfPseudoAngle(phi);
            double t = std::numeric_limits<double>::infinity();
            if (d.x > 0.0) t = std::min(t, (cx - eye.x) / d.x);
            if (d.x < 0.0) t = std::min(t, -eye.x / d.x);
            if (d.y > 0.0) t = std::min(t, (cy - eye.y) / d.y);
            if (d.y < 0.0) t = std::min(t, -eye.y / d.y);
            return t * glm::length(d);
        };
        double reach = std::max(along(phi0), along(phi1));
        for (const glm::dvec2 c : corners) {
            const glm::dvec2 d = c - eye;
            if (d.x == 0.0 && d.y == 0.0) continue;
            const double phi = pseudoAngle(d);
            if (phi >= phi0 && phi <= phi1) reach = std::max(reach, glm::length(d));
        }
        return reach;
    };
    // The levels and each wedge's rings, out to the grid's edge and the budget.
    _first.push_back(0);
    for (int level = 0; ringStart(level) < farthest; ++level) {
        const int sectors = sectorsOf(level), rings = ringsOf(level), start = ringStart(level);
        const std::size_t before = _first.size();
        for (int s = 0; s < sectors; ++s) {
            const double reach = exitOf(8.0 * s / sectors, 8.0 * (s + 1) / sectors);
            // Two rings to spare for the rounding of the exits.
            const int n = std::clamp(int(std::ceil(reach)) - start + 2, 0, rings);
            _first.push_back(_first.back() + std::size_t(n));
        }
        if (level > 0 && _first.back() > maxBins) {
            _first.resize(before);
            break;
        }
        _levelFirst.push_back(int(before) - 1);
        _levels = level + 1;
    }
    const float none = -std::numeric_limits<float>::infinity();
    _bounds = largeBuffer(_first.back(), none);
    _near.assign(std::size_t(sectorsOf(0)), none);
    const double reachCells = reach();

    // Each cell's bound into every (wedge, ring) it meets. With g = (h − zEye +
    // margin) / ρ and a line of slope m from the eye, a point p is under the line
    // by the margin when g(p) < m. When all four corners are below the eye, every
    // point of the cell is below it, so no line of slope m ≥ 0 meets the cell;
    // for m < 0, h − zEye − m ρ is convex on each triangle (h linear, ρ convex), so
    // the corners' largest g bounds the cell's. Otherwise, over the part of the cell
    // in ring [ρ0, ρ1): h − zEye + margin ≤ hmax − zEye + margin = num > 0, so g is
    // at most num / max(ρ0, ρmin).
    //
    // Tile by tile (a tile's cells meet a compact set of wedges and rings, so the
    // bounds they raise stay in cache); tiles beyond the reach are skipped whole.
    //
    // In four rounds, one per parity of the tile's column and row, so that no two
    // tiles raising bounds at once share one and a plain maximum will do (an atomic
    // one, a locked compare-and-swap per raise, took a third of the build). A cell
    // raises only the bins whose rings meet its distances from the eye and whose
    // wedges meet its corners' pseudo-angles: bins that lie within a few cells of
    // it, since a bin is one ring deep and under 2 cells wide (kLevel0, kSectors0),
    // and the cells within kNear of the eye (that raise _near) lie within kNear of
    // it. Tiles of one round are a tile (kTile = 32 cells) apart or more.
    constexpr int kTile = 32;
    static_assert(kTile > 2 * kNear + 8, "tiles of a round must not share a bin");
    const int tilesX = (heights.cellsX() + kTile - 1) / kTile;
    const int tilesY = (heights.cellsY() + kTile - 1) / kTile;
    auto distanceTo = [&](double i0, double j0, double i1, double j1) {
        return glm::length(glm::dvec2(std::max({i0 - eye.x, 0.0, eye.x - i1}),
                                      std::max({j0 - eye.y, 0.0, eye.y - j1})));
    };
    const int roundX = (tilesX + 1) / 2, roundY = (tilesY + 1) / 2;
    for (int round = 0; round < 4; ++round) {
        tbb::parallel_for(
            tbb::blocked_range<int>(0, roundX * roundY), [&](const tbb::blocked_range<int>& ts) {
                std::vector<Corner> samples(std::size_t(kTile + 1) * std::size_t(kTile + 1));
                for (int k = ts.begin(); k < ts.end(); ++k) {
                    const int tx = 2 * (k % roundX) + round % 2, ty = 2 * (k / roundX) + round / 2;
                    if (tx >= tilesX || ty >= tilesY) continue;
                    const int i0 = tx * kTile, j0 = ty * kTile;
                    const int i1 = std::min(i0 + kTile, heights.cellsX());
                    const int j1 = std::min(j0 + kTile, heights.cellsY());
                    if (!(distanceTo(i0, j0, i1, j1) < reachCells)) continue;
                    const int across = i1 - i0 + 1;
                    for (int j = j0; j <= j1; ++j)
                        for (int i = i0; i <= i1; ++i) {
                            const glm::dvec2 d = glm::dvec2(i, j) - eye;
                            Corner& s = samples[std::size_t((j - j0) * across + (i - i0))];
                            s.h = heights.at(i, j);
                            s.phi = d.x == 0.0 && d.y == 0.0 ? 0.0 : pseudoAngle(d);
                            s.d = d;
                            s.rho = glm::length(d);
                            s.g = (double(s.h) - zEye + kMargin) / s.rho;  // ±inf at the eye
                        }
                    for (int j = j0; j < j1; ++j)
                        for (int i = i0; i < i1; ++i) {
                            const Corner* top = &samples[std::size_t((j - j0) * across + (i - i0))];
                            const Corner* c[4] = {top, top + 1, top + across, top + across + 1};
                            if (std::isnan(c[0]->h + c[1]->h + c[2]->h + c[3]->h))
                                continue;  // a hole
                            const double rhoMin = distanceTo(i, j, i + 1, j + 1);
                            if (!(rhoMin < reachCells)) continue;
                            insert(c, rhoMin);
                        }
                }
            });
    }
    // Running maxima outwards, each wedge starting from the one of the level below
    // that holds it (its sector halved).
    std::vector<float> carry(std::size_t(sectorsOf(0)), none), next;
    for (int level = 0; level < _levels; ++level) {
        const int sectors = sectorsOf(level);
        next.assign(std::size_t(sectors), none);
        tbb::parallel_for(0, sectors, [&](int s) {
            float running = level == 0 ? none : carry[std::size_t(s / 2)];
            float* bounds = _bounds.data() + firstOf(level, s);
            for (int r = 0, n = countOf(level, s); r < n; ++r)
                bounds[r] = running = std::max(running, bounds[r]);
            next[std::size_t(s)] = running;
        });
        carry.swap(next);
    }
}

void SightHorizon::insert(const Corner* const (&c)[4], double rhoMin) {
    const float hmax = std::max({c[0]->h, c[1]->h, c[2]->h, c[3]->h});
    const double num = double(hmax) - _zEye + kMargin;
    const double gmax = std::max({c[0]->g, c[1]->g, c[2]->g, c[3]->g});
    const double rhoMax = std::max({c[0]->rho, c[1]->rho, c[2]->rho, c[3]->rho});
    // Rounded up: float() moves a value by less than a millionth of it.
    auto up = [](double bound) { return float(bound + 1e-6 * std::abs(bound)); };
    const float byCorners = up(gmax);
    // The cell's wedge: between its corners' extreme pseudo-angles (a cell without
    // the eye spans less than half a turn: a wider spread wraps past 0), widened by
    // a rounding's worth.
    const bool all = !(rhoMin > 1e-9);
    double lo = 0.0, hi = 0.0;
    if (!all) {
        lo = std::min({c[0]->phi, c[1]->phi, c[2]->phi, c[3]->phi});
        hi = std::max({c[0]->phi, c[1]->phi, c[2]->phi, c[3]->phi});
        if (hi - lo > 4.0) {
            double wrapLo = 8.0, wrapHi = 0.0;  // the part above 4 and below
            for (const Corner* q : c) {
                if (q->phi > 4.0)
                    wrapLo = std::min(wrapLo, q->phi);
                else
                    wrapHi = std::max(wrapHi, q->phi);
            }
            lo = wrapLo, hi = wrapHi + 8.0;
        }
        lo -= 1e-9, hi += 1e-9;
    }
    // Near the eye, where ρ → 0, the highest corner over the least distance bounds
    // g loosely (without limit in a cell that touches the eye and rises above it,
    // which stops every line's span at kNear). There the cell's two planes bound
    // it: over a triangle h(p) = h0 + G · p (p from the eye, h0 the plane's height
    // at the eye), so g(p) = c / ρ + G · û with c = h0 − zEye + kMargin and û the
    // direction of p. Over a bin, c / ρ is largest at the bin's (and triangle's)
    // farthest point when c ≤ 0, else at its nearest; G · û over the bin's
    // directions, an arc under half a turn, at one of its ends or, where G points
    // into it, |G|.
    struct Plane {
        double c, rhoMax, length;
        glm::dvec2 g;
    };
    std::array<Plane, 2> planes{};
    const bool nearEye = rhoMin < kNear;
    if (nearEye) {
        const double h00 = c[0]->h, h10 = c[1]->h, h01 = c[2]->h, h11 = c[3]->h;
        const glm::dvec2 g0(h10 - h00, h11 - h10), g1(h11 - h01, h01 - h00);  // trianglePlane
        const glm::dvec2 o = c[0]->d;
        planes[0] = {h00 - glm::dot(g0, o) - _zEye + kMargin,
                     std::max({c[0]->rho, c[1]->rho, c[3]->rho}), glm::length(g0), g0};
        planes[1] = {h00 - glm::dot(g1, o) - _zEye + kMargin,
                     std::max({c[0]->rho, c[2]->rho, c[3]->rho}), glm::length(g1), g1};
    }
    // G · û's largest value over the cell's directions at pseudo-angles [a0, a1]
    // (unwrapped, as lo and hi), per plane.
    auto towards = [&](double a0, double a1) {
        auto unit = [](double phi) {
            return glm::normalize(directionOfPseudoAngle(phi < 0.0    ? phi + 8.0
                                                         : phi >= 8.0 ? phi - 8.0
                                                                      : phi));
        };
        const glm::dvec2 u0 = unit(a0), u1 = unit(a1);
        std::array<double, 2> most{};
        for (std::size_t p = 0; p < planes.size(); ++p) {
            const glm::dvec2 g = planes[p].g;
            // G between u0 and u1, counter-clockwise: the signs of u0 × G and G × u1.
            const bool into = glm::determinant(glm::dmat2(u0, g)) >= 0.0 &&
                              glm::determinant(glm::dmat2(g, u1)) >= 0.0;
            most[p] = into ? planes[p].length : std::max(glm::dot(g, u0), glm::dot(g, u1));
        }
        return most;
    };
    // The planes' bound over those directions (`most`, from towards()) and the
    // distances [rLo, rHi).
    auto byPlanes = [&](const std::array<double, 2>& most, double rLo, double rHi) {
        double bound = -std::numeric_limits<double>::infinity();
        for (std::size_t p = 0; p < planes.size(); ++p) {
            const Plane& pl = planes[p];
            const double byDistance = pl.c <= 0.0 ? pl.c / std::min(rHi, pl.rhoMax) : pl.c / rLo;
            // For the ends' directions (directionOfPseudoAngle's rounding) and the
            // terms' own.
            const double slack = 1e-9 * (std::abs(byDistance) + pl.length + std::abs(pl.c));
            bound = std::max(bound, byDistance + most[p] + slack);
        }
        return bound;
    };
    for (int level = 0; level < _levels; ++level) {
        const int start = ringStart(level), rings = ringsOf(level);
        if (rhoMax < start) break;
        if (rhoMin >= start + rings) continue;
        const int sectors = sectorsOf(level);
        const int r0 = int(std::max(rhoMin, double(start)) - start);
        const int r1 = std::min(int(rhoMax - start), rings - 1);
        int s0 = 0, s1 = sectors - 1;
        if (!all) {  // floor() by truncation of positive values
            const double scale = sectors / 8.0;
            s0 = int(lo * scale + sectors) - sectors;
            s1 = int(hi * scale + sectors) - sectors;
            if (s1 - s0 >= sectors) s0 = 0, s1 = sectors - 1;
        }
        // The corners' bound per ring, the same in every sector: a cell is under 1.5
        // cells across, so it meets at most three rings.
        std::array<float, 3> byRing{};
        for (int r = r0; r <= r1; ++r)
            byRing[std::size_t(r - r0)] =
                num < 0.0 ? byCorners : up(num / std::max(double(start + r), rhoMin));
        for (int s = s0; s <= s1; ++s) {
            const int sector = s & (sectors - 1);  // a power of two
            float* bounds = _bounds.data() + firstOf(level, sector);
            std::array<double, 2> most{};
            if (nearEye) {  // over the sector's arc within the cell's
                const double a0 = 8.0 * s / sectors, a1 = 8.0 * (s + 1) / sectors;
                most = all ? towards(a0, a1) : towards(std::max(lo, a0), std::min(hi, a1));
            }
            for (int r = r0, end = std::min(r1, countOf(level, sector) - 1); r <= end; ++r) {
                float bound = byRing[std::size_t(r - r0)];
                if (nearEye)
                    bound = std::min(bound, up(byPlanes(most, std::max(double(start + r), rhoMin),
                                                        double(start + r + 1))));
                float& to =
                    level == 0 && start + r < kNear ? _near[std::size_t(sector)] : bounds[r];
                to = std::max(to, bound);
            }
        }
    }
}

SightHorizon::Span SightHorizon::clearSpan(glm::dvec2 dir, double slope, double limit) const {
    Span span;
    if (!(dir.x != 0.0 || dir.y != 0.0) || !std::isfinite(slope)) return span;
    const double phi = pseudoAngle(dir);
    span.from = double(_near[std::size_t(sectorOf(phi, 0))]) < slope ? 0.0 : double(kNear);
    const double end = std::min(limit, reach());
    if (!(end > kNear)) return {};  // nothing beyond the near rings to certify
    span.to = end;
    for (int level = 0; level < _levels && ringStart(level) < end; ++level) {
        const int s = sectorOf(phi, level), n = countOf(level, s);
        const float* bounds = _bounds.data() + firstOf(level, s);
        if (n == ringsOf(level) && double(bounds[n - 1]) < slope) continue;  // all rings
        // The first ring whose running bound the line does not beat.
        const float* stop =
            std::partition_point(bounds, bounds + n, [&](float b) { return double(b) < slope; });
        span.to = std::min(end, double(ringStart(level) + int(stop - bounds)));
        break;
    }
    span.to = std::max(span.to, span.from);
    return span;
}

}  // namespace terracast
