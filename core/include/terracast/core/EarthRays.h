#pragma once
// Rays of the round Earth and how the grid-space walk follows them.
//
// A ray is a curve in the world frame of the round Earth (ECEF, heights above the
// ellipsoid times the vertical exaggeration): straight, or bent towards the Earth
// with curvature k / R (terrestrial refraction, k = --refraction, R the mean Earth
// radius) in the vertical plane of its start. In grid space (i, j, height) that
// curve is bent by the Earth's curvature and the map projection. The walk follows
// it as a polyline: knots at fixed depths z_k along the ray (KnotSchedule), each
// knot the exact grid position of the curve there, and between knots the straight
// grid-space segment the existing walks (RayCaster.cpp) traverse exactly.
//
// Why every traversal mode still returns the same hit: the polyline is a property
// of the ray alone (the schedule is fixed per frame, a knot's position a pure
// function of the ray and k), every mode walks the same segments in the same
// order, and within a segment RayCaster.cpp's argument holds. A start distance
// only picks the segment to begin in.
//
// How far the polyline lies from the exact curve (the error bound): a chord of
// length L under a curve of curvature κ sags by L²κ/8. In grid space the curve's
// height bends with the Earth (κ ≤ 1 / R_min, R_min = b²/a = 6335 km, the least
// radius of curvature of WGS84), and on a lon/lat grid its ground track bends
// with the meridians' convergence (κ ≤ tan φ / R); the schedule's segment at
// distance t is L(t) = sqrt(8 R_min (δ0 + ε t) / Φ), Φ = 1 + tan φ_max (φ_max the
// grid's highest |latitude|, capped at 75°), so the sag stays below δ0 + ε t with
// δ0 = 5 mm. ε depends on what the rays are for (KnotSchedule::Use): 4e-6 for the
// views' rays (render, pick, the GPU's boxes: 5 mm near the camera, 0.4 m at
// 100 km, 1.2 m at 300 km), 2e-6 for sight lines (viewshed, los, labels, the
// overlay: 0.2 m at 100 km), whose verdict at a grazing line is the answer itself
// and whose cost is the filter's, not the exact walk's. Both are far inside the
// tolerance of max(2 m, 0.1 % of the distance) of DESIGN.md. (Over 75° the sideways
// sag grows with tan φ / Φ: 2.4 × at 85°, 11 × at 89°, where a lon/lat grid's cells
// shrink to slivers; still within the tolerance.)
// Terrain that a straight ray grazes at an angle α is reached within
// (δ0 + ε t) / sin α of the exact distance: within 0.1 % for α > 0.23° far away
// (0.12° for a sight line) and within 2 m for α > 0.15° near the camera. (A view's
// ε went from 2e-6 to 4e-6 for 4–6 % of the round cast, the floor δ0 from 2 cm to
// 5 mm at a cost of 2–3 %, BENCHMARKS.md; tests/core/TestEarthRays.cpp measures the
// polyline against its ray.)

#include <glm/glm.hpp>

#include <terracast/core/Globe.h>
#include <terracast/core/Terrain.h>

namespace terracast {

/// Terrestrial refraction coefficient by default (PeakFinder-style panoramas and
/// surveying use 0.13; gdal_viewshed -cc 0.85714 is the same k = 1/7 ≈ 0.143).
inline constexpr double kDefaultRefraction = 0.13;

/// The refraction coefficient for sight lines from a camera at `heightMeters` above
/// the ellipsoid: k in the lower atmosphere (up to 10 km), fading smoothly to 0 at
/// 100 km and above. The standard model bends a sight line with curvature k / R over
/// its whole length, which only holds where it runs through air; from orbit the
/// lines of sight run through nothing for thousands of kilometres, and a view of the
/// globe is geometric.
double effectiveRefraction(double refraction, double heightMeters);

/// A ray of the round Earth: X(z) for depth z >= 0 along an unnormalised direction
/// D (primary rays use the image-plane direction, so the rays of neighbouring
/// pixels at equal depth lie on one plane); t = z · |D| world metres along it.
/// Refraction bends it towards the Earth in the vertical plane of its start with
/// curvature k cos(e) / R at elevation e (k / R for a level sight line, the
/// standard model; a ray straight down does not bend).
struct CurvedRay {
    glm::dvec3 origin{0.0};  ///< world (ECEF) metres
    glm::dvec3 dir{0.0};     ///< D
    double dirLength = 1.0;  ///< |D|
    glm::dvec3 down{0.0};    ///< unit, ⊥ D, towards the Earth; zero: no bend
    double curvature = 0.0;  ///< k cos(e) / R, per metre along the ray

    /// `up`: the local vertical at the origin; `refraction`: k (0: straight).
    static CurvedRay make(glm::dvec3 origin, glm::dvec3 dir, glm::dvec3 up, double refraction);
    /// The world position at depth z (the arc of radius 1 / curvature, or the line).
    glm::dvec3 at(double z) const;
    /// How far the curve lies from the straight line origin + z · D at depth z, metres.
    double bendAt(double z) const;
};

/// The knots of a frame's rays: knot k at depth z_k = k · (a + b · k), so a
/// segment at depth z is about sqrt(a² + 4 b z) long (see the header comment).
struct KnotSchedule {
    /// What the rays are for, which sets the sag budget's ε (the header comment).
    enum class Use { View, Sight };

    double a = 712.0;  ///< first segment's length (depth units)
    double b = 12.7;   ///< growth
    Use use = Use::View;

    double depth(int k) const { return double(k) * (a + b * double(k)); }
    /// The k with depth(k) <= z < depth(k + 1) (0 for z <= 0).
    int segmentOf(double z) const;
    /// segmentOf(z), starting from a guess (a neighbouring pixel's segment): a few
    /// comparisons instead of a square root when the guess is close.
    int segmentNear(double z, int guess) const {
        if (guess >= 0 && depth(guess) <= z) {
            for (int n = guess; n < guess + 4; ++n)
                if (z < depth(n + 1)) return n;
        }
        return segmentOf(z);
    }
    /// The schedule for rays of the round Earth over `globe` whose directions are at
    /// most `maxDirLength` long, for `use`.
    static KnotSchedule make(const Globe& globe, double maxDirLength, Use use);
    /// Upper bound of the polyline's sag below or beside the curve at depth z, metres,
    /// for the schedules of `use` (all of them are made to keep it).
    static double sagBound(double z, double maxDirLength, Use use);
    /// sagBound for this schedule's use.
    double sagBound(double z, double maxDirLength) const { return sagBound(z, maxDirLength, use); }
};

/// A conservative box around a part of the terrain in the world frame: every point
/// of grid rect [x0, x1] × [y0, y1] at a height in [lo, hi] (DEM units, times the
/// exaggeration) lies inside. `axes` are orthonormal (east-ish, north-ish, up at
/// the rect's centre).
struct EarthBox {
    glm::dvec3 centre{0.0};
    glm::dmat3 axes{1.0};         ///< columns: the box's unit axes
    glm::dvec3 halfExtent{-1.0};  ///< negative: empty
    bool empty() const { return !(halfExtent.x >= 0.0); }
    /// Entry and exit depths of the straight ray o + z · d, dilated by `pad` metres;
    /// false when it misses.
    bool clip(glm::dvec3 o, glm::dvec3 d, double pad, double& zEnter, double& zExit) const;
    /// Distance from `p` to the box's farthest corner, metres.
    double farthestFrom(glm::dvec3 p) const;
};
EarthBox earthBox(const Globe& globe, double x0, double y0, double x1, double y1, double lo,
                  double hi, double exaggeration);

/// Where a round-Earth terrain can be hit at all: the box of the pyramid's root and
/// the sphere through the highest possible point.
struct TerrainBounds {
    EarthBox box;
    double outerRadius = 0;  ///< metres from the Earth's centre
    /// The depths [zEnter, zExit] of `ray` that can meet the terrain, allowing for
    /// the ray's bend and the polyline's sag; false when none.
    bool clip(const CurvedRay& ray, const KnotSchedule& schedule, double& zEnter,
              double& zExit) const;
};
TerrainBounds terrainBounds(const Terrain& terrain);

/// The curve of `ray` in grid space at depth z: (i, j, height / exaggeration), i
/// within half a turn of `nearI` on a wrapping grid.
glm::dvec3 gridPointOf(const Terrain& terrain, const CurvedRay& ray, double z, double nearI);

}  // namespace terracast
