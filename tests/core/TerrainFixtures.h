#pragma once
// Generated terrains for core tests: random heights with holes, and planes, owned in
// memory.

#include <cmath>
#include <random>

#include <memory>

#include <terracast/core/Globe.h>
#include <terracast/core/GridGeography.h>
#include <terracast/core/MinMaxPyramid.h>
#include <terracast/core/Terrain.h>
#include <terracast/core/World.h>

namespace terracast::test {

/// A height grid, its pyramid and a frame, all owned (Terrain is a view of them).
struct OwnedTerrain {
    HeightGrid grid;
    OwnedPyramid pyramid;
    GridFrame frame;
    Terrain terrain() const { return {grid.view(), pyramid.view(), frame}; }
};

/// Smooth random hills (sums of sines) plus noise, with `holeFraction` of the
/// samples set to nodata in blobs.
inline OwnedTerrain makeRandomTerrain(int width, int height, unsigned seed, double holeFraction,
                                      int tileLog2 = 2, double cellMeters = 30.0) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    HeightGrid grid(width, height);
    const double f1 = 0.05 + 0.2 * u(rng), f2 = 0.1 + 0.4 * u(rng), ph = 6.28 * u(rng);
    const double amp = 50 + 400 * u(rng), base = -100 + 1000 * u(rng);
    for (int j = 0; j < height; ++j)
        for (int i = 0; i < width; ++i) {
            const double h = base +
                             amp * (std::sin(f1 * i + ph) * std::cos(f1 * 0.7 * j) +
                                    0.3 * std::sin(f2 * (i + j))) +
                             20.0 * (u(rng) - 0.5);
            grid.set(i, j, float(h));
        }
    const int holes = int(holeFraction * width * height / 9.0);
    for (int k = 0; k < holes; ++k) {
        const int ci = int(u(rng) * width), cj = int(u(rng) * height);
        for (int dj = -1; dj <= 1; ++dj)
            for (int di = -1; di <= 1; ++di) {
                const int i = ci + di, j = cj + dj;
                if (i >= 0 && i < width && j >= 0 && j < height) grid.set(i, j, NAN);
            }
    }
    GridFrame frame;
    frame.xyFromGrid = glm::dmat2(cellMeters, 0.0, 0.0, -cellMeters);  // rows run south
    frame.xyOffset = glm::dvec2(-0.5 * cellMeters * width, 0.5 * cellMeters * height);
    OwnedPyramid pyramid(grid.view(), tileLog2);
    return {std::move(grid), std::move(pyramid), frame};
}

/// The plane h(i, j) = h0 + riseI · i + riseJ · j (DEM unit per cell) on
/// `cellMeters` cells, rows running south as in makeRandomTerrain: riseI > 0 rises to
/// the east, riseJ > 0 to the south. Pick h0, riseI and riseJ so that every sample
/// is a float exactly (e.g. multiples of 1/8 below 2^20) and the plane is exact.
inline OwnedTerrain makePlaneTerrain(int width, int height, double h0, double riseI, double riseJ,
                                     double cellMeters = 30.0, int tileLog2 = 2) {
    HeightGrid grid(width, height);
    for (int j = 0; j < height; ++j)
        for (int i = 0; i < width; ++i) grid.set(i, j, float(h0 + riseI * i + riseJ * j));
    GridFrame frame;
    frame.xyFromGrid = glm::dmat2(cellMeters, 0.0, 0.0, -cellMeters);
    frame.xyOffset = glm::dvec2(-0.5 * cellMeters * width, 0.5 * cellMeters * height);
    OwnedPyramid pyramid(grid.view(), tileLog2);
    return {std::move(grid), std::move(pyramid), frame};
}

/// A terrain of makeRandomTerrain's heights on the round Earth: a lon/lat grid
/// (sample (i, j) at lon0 + cellDeg·i, lat0 − cellDeg·j) with its Globe, a map
/// frame in degrees and a PlainGeoReference that reads it as lon/lat. Not movable:
/// its views point into it.
struct OwnedRoundTerrain {
    explicit OwnedRoundTerrain(OwnedTerrain terrain) : owned(std::move(terrain)) {}
    OwnedTerrain owned;
    std::unique_ptr<LonLatGridGeography> geography;
    std::shared_ptr<const Globe> globe;
    PlainGeoReference geo{1.0, 1.0, true};

    Terrain terrain(double exaggeration = 1.0, double refraction = 0.0) const {
        Terrain t = owned.terrain();
        t.frame.exaggeration = exaggeration;
        t.globe = globe.get();
        t.refraction = refraction;
        return t;
    }
    World world(const Terrain& t) const { return World::round(geo, *globe, t.frame); }
    /// (lonDeg, latDeg) of grid position (i, j).
    glm::dvec2 lonLatAt(double i, double j) const { return geography->lonLatFromGrid({i, j}); }
};

inline std::unique_ptr<OwnedRoundTerrain> makeRoundTerrain(int width, int height, unsigned seed,
                                                           double holeFraction, double lon0Deg,
                                                           double lat0Deg, double cellDeg,
                                                           int tileLog2 = 2) {
    auto r = std::make_unique<OwnedRoundTerrain>(
        makeRandomTerrain(width, height, seed, holeFraction, tileLog2));
    const LonLatAxes axes{lon0Deg, cellDeg, lat0Deg, -cellDeg};
    r->geography = std::make_unique<LonLatGridGeography>(axes, width);
    r->globe = Globe::create(*r->geography, width, height);
    r->owned.frame.xyFromGrid = glm::dmat2(cellDeg, 0.0, 0.0, -cellDeg);
    r->owned.frame.xyOffset = glm::dvec2(lon0Deg, lat0Deg);
    return r;
}

}  // namespace terracast::test
