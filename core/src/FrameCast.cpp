#include <terracast/core/FrameCast.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <terracast/core/Check.h>
#include <terracast/core/LargeBuffer.h>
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

/// Asks for the start distances of tile [x0, x1) × [y0, y1) ahead of its rays. Its rows
/// lie a frame's row apart, each on a cache line or two the hardware prefetcher does
/// not foresee (on the round Earth the first load of each was a fifth of a tile's
/// work beyond its rays).
void prefetchRows(std::span<const float> start, int width, int x0, int y0, int x1, int y1) {
    constexpr int kLine = 64 / sizeof(float);
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; x += kLine)
            __builtin_prefetch(&start[std::size_t(y) * std::size_t(width) + std::size_t(x)]);
}

/// Runs `perRay(x, y, p, tStart, tile, stats)` for every pixel of the camera's image
/// that has a ray to cast (startOf), over screen tiles dynamically scheduled, and makes
/// every other one (marked as sky) a miss in `hits`; `tileState(x0, y0)` makes what the
/// rays of the tile at (x0, y0) share.
template <typename TileState, typename PerRay>
void forEachRay(const Camera& camera, int tileSize, const CastOptions& options, CastStats& total,
                std::span<Hit> hits, TileState&& tileState, PerRay&& perRay) {
    const bool useStart = !options.startDistance.empty();
    forEachTile(camera.width, camera.height, tileSize, total,
                [&](int x0, int y0, int x1, int y1, CastStats& s) {
                    auto tile = tileState(x0, y0);
                    if (useStart) prefetchRows(options.startDistance, camera.width, x0, y0, x1, y1);
                    for (int y = y0; y < y1; ++y)
                        for (int x = x0; x < x1; ++x) {
                            const std::size_t p =
                                std::size_t(y) * std::size_t(camera.width) + std::size_t(x);
                            float tStart = 0.0f;
                            if (startOf(options, p, tStart, s))
                                perRay(x, y, p, tStart, tile, s);
                            else
                                hits[p] = Hit{};
                        }
                });
}

/// Casts the round Earth's ray through image-plane point pointOf(x, y) of every pixel
/// (within the pixel, so in its lattice cell), writing every pixel's hit (a miss's
/// HitRay is left as it was: nothing reads it).
template <typename PointOf>
void castRoundFrame(const Terrain& terrain, const Camera& camera, const CastOptions& options,
                    PointOf&& pointOf, HitBuffer& out, CastStats& total) {
    const PrimaryEarthRays rays(terrain, camera);
    TERRACAST_CHECK_EQ(out.hitRays.size(), out.hits.size());
    const bool useStart = !options.startDistance.empty();
    constexpr int kStep = PrimaryEarthRays::kStep;
    forEachRay(
        camera, kStep, options, total, out.hits,
        [&](int x0, int y0) { return PrimaryEarthRays::Cell(rays, x0 / kStep, y0 / kStep); },
        [&](int x, int y, std::size_t p, float tStart, PrimaryEarthRays::Cell& cell, CastStats& s) {
            const glm::dvec2 point = pointOf(x, y);
            if (!rays.cast(cell, point.x, point.y, double(tStart), options.traversal, s.traversal,
                           PathHitOut(out.hits[p], out.hitRays[p]),
                           useStart ? options.startLevel : -1))
                out.hits[p] = Hit{};
        });
}

template <class T>
void keepOrMake(std::vector<T>& buffer, std::size_t n) {
    if (buffer.size() != n) buffer = largeBuffer(n, T{});
}

/// Makes `out` a frame's hit buffers, `width` × `height`, for a cast that writes every
/// pixel's hit: a buffer of that size already there is kept as it is. A new one is a
/// prepared buffer (largeBuffer): fresh pages, faulted in one at a time by the thread
/// writing them, cost a one-frame render as much as its rays. The round Earth's two
/// are made side by side (one thread each: 15 and 29 MB at 1280 × 720).
void prepareHitBuffers(HitBuffer& out, int width, int height, bool round) {
    out.width = width;
    out.height = height;
    const std::size_t n = std::size_t(width) * std::size_t(height);
    if (!round) {
        keepOrMake(out.hits, n);
        out.hitRays = {};
        return;
    }
    tbb::parallel_invoke([&] { keepOrMake(out.hits, n); }, [&] { keepOrMake(out.hitRays, n); });
}

/// A 32-bit integer hash (the "lowbias32" finaliser of Wellons' hash prospector).
std::uint32_t hash32(std::uint32_t v) {
    v ^= v >> 16;
    v *= 0x7feb352dU;
    v ^= v >> 15;
    v *= 0x846ca68bU;
    v ^= v >> 16;
    return v;
}

/// A number in [0, 1) from a hash.
double unitFrom(std::uint32_t v) { return double(v >> 8) * (1.0 / double(1U << 24)); }

}  // namespace

HitBuffer castFrame(const Terrain& terrain, const Camera& camera, const CastOptions& options,
                    CastStats* stats) {
    HitBuffer out;
    castFrame(terrain, camera, options, out, stats);
    return out;
}

void castFrame(const Terrain& terrain, const Camera& camera, const CastOptions& options,
               HitBuffer& out, CastStats* stats) {
    const auto start = std::chrono::steady_clock::now();
    TERRACAST_CHECK(camera.width > 0 && camera.height > 0);
    prepareHitBuffers(out, camera.width, camera.height, terrain.round());
    const bool useStart = !options.startDistance.empty();
    if (useStart) TERRACAST_CHECK_EQ(options.startDistance.size(), out.hits.size());

    CastStats total;
    if (terrain.round()) {
        castRoundFrame(
            terrain, camera, options,
            [](int x, int y) { return glm::dvec2(double(x) + 0.5, double(y) + 0.5); }, out, total);
    } else {
        const PrimaryGridRays rays(camera, terrain.frame);
        forEachRay(
            camera, std::max(1, options.tileSize), options, total, out.hits,
            [](int, int) { return 0; },
            [&](int x, int y, std::size_t p, float tStart, int, CastStats& s) {
                out.hits[p] = castRay(terrain, rays(x, y), options.traversal, tStart, s.traversal,
                                      useStart ? options.startLevel : -1);
            });
    }
    total.castMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (stats) *stats = total;
}

bool validSampleCount(int samples) {
    if (samples < 1 || samples > kMaxSamples) return false;
    const int side = int(std::lround(std::sqrt(double(samples))));
    return side * side == samples;
}

glm::dvec2 subpixelPoint(int x, int y, int k, int samples) {
    TERRACAST_DCHECK(validSampleCount(samples) && k >= 0 && k < samples);
    if (samples == 1) return {double(x) + 0.5, double(y) + 0.5};
    const int side = int(std::lround(std::sqrt(double(samples))));
    const std::uint32_t seed =
        hash32(std::uint32_t(x) * 0x9e3779b9U ^
               hash32(std::uint32_t(y) * 0x85ebca6bU ^ std::uint32_t(k) * 0xc2b2ae35U));
    const double jx = unitFrom(hash32(seed ^ 0x68e31da4U));
    const double jy = unitFrom(hash32(seed ^ 0xb5297a4dU));
    // Below 1 by construction: the point stays inside pixel (x, y).
    return {double(x) + (double(k % side) + jx) / side, double(y) + (double(k / side) + jy) / side};
}

HitBuffer castFrameSample(const Terrain& terrain, const Camera& camera, int k, int samples,
                          Traversal traversal, CastStats* stats) {
    const auto start = std::chrono::steady_clock::now();
    TERRACAST_CHECK(validSampleCount(samples) && k >= 0 && k < samples);
    TERRACAST_CHECK(camera.width > 0 && camera.height > 0);
    HitBuffer out;
    prepareHitBuffers(out, camera.width, camera.height, terrain.round());
    CastOptions options;
    options.traversal = traversal;
    auto pointOf = [&](int x, int y) { return subpixelPoint(x, y, k, samples); };
    CastStats total;
    if (terrain.round()) {
        castRoundFrame(terrain, camera, options, pointOf, out, total);
    } else {
        const double tanY = camera.tanHalfFovY(), tanX = tanY * camera.aspect();
        forEachRay(
            camera, options.tileSize, options, total, out.hits, [](int, int) { return 0; },
            [&](int x, int y, std::size_t p, float, int, CastStats& s) {
                const glm::dvec2 q = pointOf(x, y);
                const WorldRay ray{camera.position,
                                   glm::normalize(camera.dirThrough(q.x, q.y, tanX, tanY))};
                out.hits[p] = castRay(terrain, gridRayFromWorld(terrain.frame, ray), traversal,
                                      0.0f, s.traversal);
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
