#include <terracast/core/FrameCast.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <terracast/core/Check.h>
#include <terracast/core/PrimaryEarthRays.h>

namespace terracast {

std::vector<float> HitBuffer::distance() const {
    std::vector<float> d(hits.size());
    std::transform(hits.begin(), hits.end(), d.begin(), [](const Hit& h) { return h.t; });
    return d;
}

namespace {

struct TileGrid {
    int tilesX, tilesY, size;
    int count() const { return tilesX * tilesY; }
};

/// Runs `perTile(x0, y0, x1, y1, stats)` over screen tiles, dynamically scheduled.
template <typename F>
void forEachTile(int width, int height, int tileSize, CastStats& total, F&& perTile) {
    const TileGrid grid{(width + tileSize - 1) / tileSize, (height + tileSize - 1) / tileSize,
                        tileSize};
    tbb::enumerable_thread_specific<CastStats> local;
    tbb::parallel_for(
        tbb::blocked_range<int>(0, grid.count(), 1),
        [&](const tbb::blocked_range<int>& range) {
            CastStats& stats = local.local();
            for (int tile = range.begin(); tile != range.end(); ++tile) {
                const int x0 = (tile % grid.tilesX) * tileSize;
                const int y0 = (tile / grid.tilesX) * tileSize;
                const int x1 = std::min(x0 + tileSize, width), y1 = std::min(y0 + tileSize, height);
                perTile(x0, y0, x1, y1, stats);
            }
        },
        tbb::simple_partitioner());
    for (const CastStats& s : local) {
        total.traversal += s.traversal;
        total.skyPixelsSkipped += s.skyPixelsSkipped;
        total.raysStartedFromBuffer += s.raysStartedFromBuffer;
    }
}

/// Runs `perPixel(x, y, stats)` over screen tiles, dynamically scheduled.
template <typename F>
void forEachPixelTiled(int width, int height, int tileSize, CastStats& total, F&& perPixel) {
    forEachTile(width, height, tileSize, total,
                [&](int x0, int y0, int x1, int y1, CastStats& stats) {
                    for (int y = y0; y < y1; ++y)
                        for (int x = x0; x < x1; ++x) perPixel(x, y, stats);
                });
}

/// The start distance of pixel p, or false for a pixel the buffer marks as sky.
bool startOf(const CastOptions& options, std::size_t p, float& tStart, CastStats& s) {
    tStart = 0.0f;
    if (options.startDistance.empty()) return true;
    tStart = options.startDistance[p];
    if (!(tStart < std::numeric_limits<float>::infinity())) {
        ++s.skyPixelsSkipped;
        return false;
    }
    tStart = std::max(tStart, 0.0f);
    ++s.raysStartedFromBuffer;
    return true;
}

void castRoundFrame(const Terrain& terrain, const Camera& camera, const CastOptions& options,
                    HitBuffer& out, CastStats& total) {
    const PrimaryEarthRays rays(terrain, camera);
    out.hitRays.assign(out.hits.size(), HitRay{});
    const bool useStart = !options.startDistance.empty();
    constexpr int kStep = PrimaryEarthRays::kStep;
    forEachTile(camera.width, camera.height, kStep, total,
                [&](int x0, int y0, int x1, int y1, CastStats& s) {
                    PrimaryEarthRays::Cell cell(rays, x0 / kStep, y0 / kStep);
                    for (int y = y0; y < y1; ++y)
                        for (int x = x0; x < x1; ++x) {
                            const std::size_t p =
                                std::size_t(y) * std::size_t(camera.width) + std::size_t(x);
                            float tStart = 0.0f;
                            if (!startOf(options, p, tStart, s)) continue;
                            const PathHit hit = rays.cast(
                                cell, double(x) + 0.5, double(y) + 0.5, double(tStart),
                                options.traversal, s.traversal, useStart ? options.startLevel : -1);
                            out.hits[p] = hit.hit;
                            out.hitRays[p] = {hit.ray, hit.rayT};
                        }
                });
}

}  // namespace

glm::dvec3 HitRay::gridPoint() const {
    return glm::dvec3(ray.origin) + double(t) * glm::dvec3(ray.dir);
}

HitBuffer castFrame(const Terrain& terrain, const Camera& camera, const CastOptions& options,
                    CastStats* stats) {
    const auto start = std::chrono::steady_clock::now();
    TERRACAST_CHECK(camera.width > 0 && camera.height > 0);
    HitBuffer out;
    out.width = camera.width;
    out.height = camera.height;
    out.hits.assign(std::size_t(camera.width) * std::size_t(camera.height), Hit{});
    const bool useStart = !options.startDistance.empty();
    if (useStart) TERRACAST_CHECK_EQ(options.startDistance.size(), out.hits.size());

    CastStats total;
    if (terrain.round()) {
        castRoundFrame(terrain, camera, options, out, total);
    } else {
        const PrimaryGridRays rays(camera, terrain.frame);
        forEachPixelTiled(
            camera.width, camera.height, std::max(1, options.tileSize), total,
            [&](int x, int y, CastStats& s) {
                const std::size_t p = std::size_t(y) * std::size_t(camera.width) + std::size_t(x);
                float tStart = 0.0f;
                if (!startOf(options, p, tStart, s)) return;
                const GridRay ray = rays(x, y);
                out.hits[p] = castRay(terrain, ray, options.traversal, tStart, s.traversal,
                                      useStart ? options.startLevel : -1);
            });
    }
    total.castMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (stats) *stats = total;
    return out;
}

GridRay orthoRay(const Terrain& terrain, glm::dvec2 gridXY) {
    const HeightField& hf = terrain.heights;
    // CRS round trips may land a border sample a rounding error outside.
    constexpr double kSlack = 1e-6;  // cells
    auto clampAxis = [](double v, int cells) {
        if (v < 0.0 && v >= -kSlack) return 0.0;
        if (v > double(cells) && v <= double(cells) + kSlack) return double(cells);
        return v;
    };
    const MinMax root = terrain.pyramid.root();
    const float top = root.empty() ? 0.0f : root.max;
    GridRay ray;
    ray.origin =
        glm::vec3(float(clampAxis(gridXY.x, hf.cellsX())), float(clampAxis(gridXY.y, hf.cellsY())),
                  top + 1.0f + 1e-3f * std::abs(top));
    ray.dir = glm::vec3(terrain.frame.gridDirFromWorld({0.0, 0.0, -1.0}));
    return ray;
}

HitBuffer castOrtho(const Terrain& terrain, int width, int height,
                    const std::function<glm::dvec2(int x, int y)>& gridXY, Traversal traversal,
                    CastStats* stats) {
    const auto start = std::chrono::steady_clock::now();
    HitBuffer out;
    out.width = width;
    out.height = height;
    out.hits.assign(std::size_t(width) * std::size_t(height), Hit{});
    tbb::enumerable_thread_specific<TraversalStats> local;
    tbb::parallel_for(0, height, [&](int y) {
        TraversalStats& s = local.local();
        for (int x = 0; x < width; ++x) {
            const glm::dvec2 g = gridXY(x, y);
            if (!std::isfinite(g.x) || !std::isfinite(g.y)) continue;
            const GridRay ray = orthoRay(terrain, g);
            Hit hit = castRay(terrain, ray, traversal, 0.0f, s);
            if (!hit.valid()) {
                // On a cell edge the walk picks the cell to the right/below; the
                // cells to the left/above share the point.
                const float ox = ray.origin.x, oy = ray.origin.y;
                const bool onX = ox == std::floor(ox) && ox > 0.0f;
                const bool onY = oy == std::floor(oy) && oy > 0.0f;
                for (int k = 1; k <= 3 && !hit.valid(); ++k) {
                    if (((k & 1) && !onX) || ((k & 2) && !onY)) continue;
                    GridRay shifted = ray;
                    if (k & 1) shifted.origin.x = std::nextafter(ox, 0.0f);
                    if (k & 2) shifted.origin.y = std::nextafter(oy, 0.0f);
                    hit = castRay(terrain, shifted, traversal, 0.0f, s);
                }
            }
            out.hits[std::size_t(y) * std::size_t(width) + std::size_t(x)] = hit;
        }
    });
    if (stats) {
        CastStats total;
        for (const TraversalStats& s : local) total.traversal += s;
        total.castMs =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                .count();
        *stats = total;
    }
    return out;
}

}  // namespace terracast
