#pragma once
// What the sight lines (Visibility.cpp) and the viewshed's filter (Viewshed.cpp)
// share: the round Earth's sight line as a curve, where a visibility test stops, and
// where a straight grid segment crosses the cells' edges. Internal to core.

#include <algorithm>
#include <cmath>
#include <utility>

#include <glm/glm.hpp>

#include <terracast/core/EarthRays.h>
#include <terracast/core/Visibility.h>

namespace terracast::detail {

/// The round Earth's sight line from `origin` to `to` as a curve with depth 0 at A
/// and 1 at B, dirLength its length: the chord, or with refraction the arc through
/// A and B of curvature κ = k cos(e) / R. The arc leaves A tilted up from the chord
/// by half the angle it turns through, and its "down" turns with it (CurvedRay
/// needs it across the tangent).
CurvedRay sightArc(const SightOrigin& origin, glm::dvec3 to);

/// How far before its end B (grid cells) a sight line lies over one triangle of the
/// surface: half the distance from B to the nearest cell edge or diagonal that does
/// not pass through B (one within 1e-7 cells counts as passing through), so
/// 1/(2√2) for B over a sample. The trace over the grid is straight there to well
/// under a millionth of a cell.
double ownTriangleCells(glm::dvec2 gridB);

/// The fraction of a sight line where its visibility test stops (Visibility.h): its
/// last `ownCells` (ownTriangleCells) of its `cells` over the grid, and at least
/// 1e-6 of its `lengthMeters` and 1 cm. The fraction rises with each length.
double endFractionOf(double lengthMeters, double cells, double ownCells);

/// f(t) for every t in (t0, t1) where the grid segment origin + t · dir crosses a
/// cell edge or diagonal (an integer x, y or x − y): the surface is linear along the
/// segment between them. The crossings of the x lines come in increasing t, then
/// those of the y lines, then those of the diagonals, each family followed by a call
/// of endFamily(). Nothing for a segment over a million cells long (no sight line
/// is).
template <class F, class E>
void forEachCellCrossing(glm::dvec2 origin, glm::dvec2 dir, double t0, double t1, F&& f,
                         E&& endFamily) {
    auto crossings = [&](double o, double d) {
        if (d == 0.0) return;
        const double a = o + t0 * d, b = o + t1 * d;
        const double lo = std::min(a, b), hi = std::max(a, b);
        if (!(hi - lo < 1e6)) return;
        const double first = std::floor(lo) + 1.0, last = std::ceil(hi) - 1.0;
        if (d > 0.0)
            for (double line = first; line < hi; line += 1.0) f((line - o) / d);
        else
            for (double line = last; line > lo; line -= 1.0) f((line - o) / d);
    };
    crossings(origin.x, dir.x);
    endFamily();
    crossings(origin.y, dir.y);
    endFamily();
    crossings(origin.x - origin.y, dir.x - dir.y);
    endFamily();
}
template <class F>
void forEachCellCrossing(glm::dvec2 origin, glm::dvec2 dir, double t0, double t1, F&& f) {
    forEachCellCrossing(origin, dir, t0, t1, std::forward<F>(f), [] {});
}

}  // namespace terracast::detail
