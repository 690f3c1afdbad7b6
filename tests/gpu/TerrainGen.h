#pragma once
// Generated terrains for the GPU tests: fBm-like value noise plus nodata holes,
// under axis-aligned or rotated/anisotropic grid frames with exaggeration.

#include <cmath>
#include <random>
#include <vector>

#include <glm/glm.hpp>

#include <terracast/core/MinMaxPyramid.h>
#include <terracast/core/Terrain.h>

#include "core/TerrainFixtures.h"

namespace terracast::test {

/// The GPU tests' terrains are the core tests' owned terrains.
using GpuTestTerrain = OwnedTerrain;

/// `width` × `height` samples of fBm (4 octaves of bilinear value noise) in
/// [base, base + amplitude], `holeFraction` of it nodata in square blobs.
inline GpuTestTerrain makeFbmTerrain(int width, int height, unsigned seed, double holeFraction,
                                     int tileLog2, const GridFrame& frame, double amplitude = 800,
                                     double base = 200, double terraceStep = 0) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    HeightGrid grid(width, height);
    std::vector<double> h(std::size_t(width) * std::size_t(height), 0.0);
    double scale = 1.0, period = 48.0;
    for (int octave = 0; octave < 4; ++octave, scale *= 0.5, period *= 0.5) {
        const int nx = int(width / period) + 2, ny = int(height / period) + 2;
        std::vector<double> lattice(std::size_t(nx) * std::size_t(ny));
        for (double& v : lattice) v = u(rng);
        for (int j = 0; j < height; ++j)
            for (int i = 0; i < width; ++i) {
                const double x = i / period, y = j / period;
                const int x0 = int(x), y0 = int(y);
                const double fx = x - x0, fy = y - y0;
                auto at = [&](int a, int b) {
                    return lattice[std::size_t(b) * std::size_t(nx) + std::size_t(a)];
                };
                const double v = (at(x0, y0) * (1 - fx) + at(x0 + 1, y0) * fx) * (1 - fy) +
                                 (at(x0, y0 + 1) * (1 - fx) + at(x0 + 1, y0 + 1) * fx) * fy;
                h[std::size_t(j) * std::size_t(width) + std::size_t(i)] += scale * v;
            }
    }
    for (int j = 0; j < height; ++j)
        for (int i = 0; i < width; ++i) {
            double z =
                base + amplitude / 1.875 * h[std::size_t(j) * std::size_t(width) + std::size_t(i)];
            // Terraces: flat plateaus put hits exactly on box faces (z = node max).
            if (terraceStep > 0) z = terraceStep * std::floor(z / terraceStep);
            grid.set(i, j, float(z));
        }
    const int holes = int(holeFraction * width * height / 16.0);
    for (int k = 0; k < holes; ++k) {
        const int ci = int(u(rng) * width), cj = int(u(rng) * height);
        for (int dj = -2; dj <= 1; ++dj)
            for (int di = -2; di <= 1; ++di) {
                const int i = ci + di, j = cj + dj;
                if (i >= 0 && i < width && j >= 0 && j < height) grid.set(i, j, NAN);
            }
    }
    OwnedPyramid pyramid(grid.view(), tileLog2);
    return {std::move(grid), std::move(pyramid), frame};
}

/// North-up frame: `cell` metres, rows running south, centred on the origin.
inline GridFrame northUpFrame(int width, int height, double cell, double exaggeration) {
    GridFrame f;
    f.xyFromGrid = glm::dmat2(cell, 0.0, 0.0, -cell);
    f.xyOffset = glm::dvec2(-0.5 * cell * width, 0.5 * cell * height);
    f.exaggeration = exaggeration;
    return f;
}

/// A rotated, anisotropic frame (cells `cx` × `cy` metres, rotated by `deg`).
inline GridFrame rotatedFrame(double cx, double cy, double deg, double exaggeration) {
    const double a = glm::radians(deg);
    GridFrame f;
    const glm::dmat2 rot(std::cos(a), std::sin(a), -std::sin(a), std::cos(a));
    f.xyFromGrid = rot * glm::dmat2(cx, 0.0, 0.0, -cy);
    f.xyOffset = glm::dvec2(-1234.5, 987.25);
    f.exaggeration = exaggeration;
    return f;
}

}  // namespace terracast::test
