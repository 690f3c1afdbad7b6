#pragma once
// A horizon around one eye over a height field: in narrow wedges around the eye and
// rings one cell wide, an upper bound on the slope at which the surface rises from
// the eye's height. A straight line from the eye whose slope beats the bounds of
// its wedge over a range of distances is above the surface there, without a walk
// (the round Earth viewshed's filter, CurvedEarthFilter::decide, and the flat
// Earth's sight lines, SightLine::obstruction, walk only the rest of a line).

#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include <terracast/core/HeightField.h>

namespace terracast {

/// A monotone pseudo-angle of direction `d` (not zero) in [0, 8): one unit per
/// octant, counter-clockwise from +x, within 15 % of uniform in the angle. Cheaper
/// than atan2, and the same function orders both what the horizon stores and what
/// it is asked.
double pseudoAngle(glm::dvec2 d);
/// A direction (not normalised) whose pseudoAngle is `phi` ∈ [0, 8].
glm::dvec2 directionOfPseudoAngle(double phi);

class SightHorizon {
  public:
    /// Rings within kNear cells of the eye share one bound per wedge of level 0,
    /// apart from the rest: an eye a little above sloping ground has higher ground
    /// in the cells around it, and cells that near bound slopes loosely; were they
    /// in the running maxima they would stop every span there. clearSpan then
    /// starts at kNear, and the caller walks the near part.
    static constexpr int kNear = 8;
    /// Level 0 holds rings [0, kLevel0) in kSectors0 wedges; level l ≥ 1 rings
    /// [kLevel0 · 2^(l−1), kLevel0 · 2^l) in kSectors0 · 2^l: wedges 0.7 to 1.8
    /// cells wide at every level (the pseudo-angle is within 15 % of uniform).
    static constexpr int kLevel0 = 16, kSectors0 = 64;

    /// The horizon of the surface of `heights` (its two triangles per cell; a cell
    /// with a NaN corner is a hole, with no surface to bound) around the eye at grid
    /// point `eye`, height `zEye`, out to the distance (cells, reach()) at which it
    /// would hold more than `maxBins` rings of wedges (level 0 at least).
    SightHorizon(const HeightField& heights, glm::dvec2 eye, double zEye, std::size_t maxBins);

    /// What a line from the eye clears: every point p of the surface in direction
    /// `dir` from the eye at a distance ρ ∈ [from, to) (cells) lies under the line
    /// of that slope (height per cell) by more than kMargin:
    /// h(p) < zEye + slope · ρ − kMargin. `from` is 0 or kNear; to ≥ from, and at
    /// most `limit`.
    struct Span {
        double from = 0, to = 0;
    };
    Span clearSpan(glm::dvec2 dir, double slope, double limit) const;

    /// What a line's walk is left when the horizon has `span` of it clear: over
    /// fractions [0, tEnd] of a line `length` cells long, the first hit of
    /// walk(t0, t1, startLevel) over the near part (when the span starts past it)
    /// and then over what follows the span; the near part from the pyramid's bottom,
    /// the rest too when it is short (a walk near the surface), else from its top.
    template <class Walk>
    static auto walkOutside(const Span& span, double length, double tEnd, const Walk& walk) {
        if (span.from > 0.0) {
            const auto near = walk(0.0, span.from / length, 0);
            if (near.valid()) return near;
        }
        return walk(span.to / length, tEnd, tEnd * length - span.to < 64.0 ? 0 : -1);
    }

    /// The viewsheds' budget: 8 MiB, 512 to 1024 cells around the eye (the rest of a
    /// longer line is walked).
    static constexpr std::size_t kViewshedBins = std::size_t(2) << 20;

    static constexpr double kMargin = 1e-3;
    /// The distance out to which it holds (cells).
    double reach() const { return double(ringStart(_levels)); }

  private:
    /// A sample seen from the eye: its height, offset from the eye (cells),
    /// pseudo-angle, distance and slope bound g = (h − zEye + kMargin) / ρ.
    struct Corner {
        float h;
        glm::dvec2 d;
        double phi, rho, g;
    };
    /// Raises the bound of every (wedge, ring) that the cell with corners `c` (all
    /// with heights) meets; rhoMin: the cell's least distance from the eye.
    void insert(const Corner* const (&c)[4], double rhoMin);

    static int ringStart(int level) { return level == 0 ? 0 : kLevel0 << (level - 1); }
    static int ringsOf(int level) { return level == 0 ? kLevel0 : kLevel0 << (level - 1); }
    static int sectorsOf(int level) { return kSectors0 << level; }
    static int sectorOf(double phi, int level) {
        const int k = sectorsOf(level);
        return std::min(int(phi * (double(k) / 8.0)), k - 1);
    }
    std::size_t firstOf(int level, int sector) const {
        return _first[std::size_t(_levelFirst[std::size_t(level)] + sector)];
    }
    int countOf(int level, int sector) const {
        const std::size_t n = std::size_t(_levelFirst[std::size_t(level)] + sector);
        return int(_first[n + 1] - _first[n]);
    }

    double _zEye;
    int _levels = 0;
    /// Per level, the index of its first wedge in _first.
    std::vector<int> _levelFirst;
    /// Per wedge of every level, the index of its first ring in _bounds (one more
    /// at the end): a wedge holds the rings out to where it leaves the grid.
    std::vector<std::size_t> _first;
    /// Per wedge and ring, after the build the running maximum of the slope bounds
    /// from kNear out (the wedge at level l − 1 that holds it included).
    std::vector<float> _bounds;
    /// Per wedge of level 0, the bound over rings [0, kNear).
    std::vector<float> _near;
};

}  // namespace terracast
