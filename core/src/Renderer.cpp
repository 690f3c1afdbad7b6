#include <terracast/core/Renderer.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <optional>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <glm/gtc/constants.hpp>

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

namespace {

const glm::vec3 kHorizon(0.86f, 0.90f, 0.95f);

/// The sky seen along unit direction `dir`: a gradient from the horizon's haze to
/// the zenith's blue over the elevation angle (against `up`), fading to the dark
/// of space for a camera above the atmosphere.
glm::vec3 skyColor(const glm::dvec3& dir, const ShadingOptions& options) {
    const float e = float(std::clamp(glm::dot(dir, options.up), 0.0, 1.0));
    const glm::vec3 horizon = kHorizon, zenith(0.30f, 0.50f, 0.82f);
    const glm::vec3 sky = glm::mix(horizon, zenith, std::pow(e, 0.6f));
    constexpr double kAtmosphereMeters = 100e3;
    if (!(options.cameraHeightMeters > kAtmosphereMeters)) return sky;
    const float space = float(std::min(1.0, options.cameraHeightMeters / kAtmosphereMeters - 1.0));
    return glm::mix(sky, glm::vec3(0.02f, 0.03f, 0.06f), space);
}

/// World-space normal of the hit triangle (unit, pointing up).
glm::dvec3 triangleNormal(const Terrain& terrain, const Hit& hit) {
    const HeightField& hf = terrain.heights;
    const int i = hit.i, j = hit.j;
    const Globe* globe = terrain.globe;
    const double zx = terrain.frame.exaggeration;
    auto corner = [&](int di, int dj) {
        const glm::dvec3 g(double(i + di), double(j + dj), double(hf.at(i + di, j + dj)));
        return globe ? globe->ecefAt(glm::dvec2(g), g.z * zx) : terrain.frame.worldFromGrid(g);
    };
    const glm::dvec3 p00 = corner(0, 0), p11 = corner(1, 1);
    const glm::dvec3 other = hit.triangle == 0 ? corner(1, 0) : corner(0, 1);
    glm::dvec3 n = glm::cross(other - p00, p11 - p00);
    const glm::dvec3 up = globe ? globe->normalAt({i + 0.5, j + 0.5}) : glm::dvec3(0, 0, 1);
    if (glm::dot(n, up) < 0) n = -n;
    const double len = glm::length(n);
    return len > 0 ? n / len : up;
}

std::uint8_t toByte(float v) {
    return std::uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
}

}  // namespace

RgbImage shadeFrame(const Terrain& terrain, const Camera& camera, const HitBuffer& hits,
                    const ShadingOptions& options) {
    const PrimaryGridRays rays(camera, terrain.frame);
    const PixelRays pixelRays{[&](int x, int y) { return rays(x, y); },
                              [&](int x, int y) { return rays.worldDir(x, y); }};
    return shadeHits(terrain, pixelRays, hits, options);
}

RgbImage shadeHits(const Terrain& terrain, const PixelRays& rays, const HitBuffer& hits,
                   const ShadingOptions& options) {
    RgbImage img;
    img.width = hits.width;
    img.height = hits.height;
    img.rgb.resize(std::size_t(img.width) * std::size_t(img.height) * 3);
    const ColorRamp ramp =
        options.ramp ? *options.ramp : ColorRamp::hypsometric(options.minHeight, options.maxHeight);
    const double az = glm::radians(options.sunAzimuthDeg);
    const double alt = glm::radians(options.sunAltitudeDeg);
    const glm::dvec3 sun = glm::normalize(
        std::cos(alt) * (std::cos(az) * options.north + std::sin(az) * options.east) +
        std::sin(alt) * options.up);
    const glm::dvec3 sunGrid = terrain.frame.gridDirFromWorld(sun);
    const bool round = !hits.hitRays.empty();
    std::optional<EarthRayContext> earthRays;
    if (round && options.shadows) earthRays = earthRayContext(terrain);

    tbb::parallel_for(0, img.height, [&](int y) {
        TraversalStats unused;
        for (int x = 0; x < img.width; ++x) {
            const std::size_t p = std::size_t(y) * std::size_t(img.width) + std::size_t(x);
            const Hit& hit = hits.hits[p];
            glm::vec3 c;
            if (!hit.valid()) {
                c = skyColor(rays.worldDir(x, y), options);
            } else {
                const glm::dvec3 g =
                    round ? hits.hitRays[p].gridPoint() : hitPointGrid(rays.grid(x, y), hit);
                const glm::dvec3 n = triangleNormal(terrain, hit);
                double light = std::max(0.0, glm::dot(n, sun));
                if (options.shadows && light > 0.0) {
                    // Secondary ray towards the sun from just above the hit point.
                    const double lift = 1e-3 * (1.0 + std::abs(g.z));
                    if (round) {
                        const glm::dvec3 from =
                            terrain.globe->ecefAt(glm::dvec2(g), g.z * terrain.frame.exaggeration) +
                            (lift * terrain.frame.exaggeration) * n;
                        const CurvedRay ray = CurvedRay::make(from, sun, n, 0.0);
                        if (castEarthRay(terrain, *earthRays, ray, g.x, 0.0, Traversal::Pyramid,
                                         unused)
                                .hit.valid())
                            light = 0.0;
                    } else {
                        GridRay shadow;
                        shadow.origin = glm::vec3(g + glm::dvec3(0, 0, lift));
                        shadow.dir = glm::vec3(sunGrid);
                        if (castRay(terrain, shadow, Traversal::Pyramid, 0.0f, unused).valid())
                            light = 0.0;
                    }
                }
                const float shade = float(0.30 + 0.70 * light);
                c = ramp.colorAt(g.z) * shade;
                if (!options.imagery.empty()) {
                    const glm::dvec3 w = terrain.frame.worldFromGrid(g);
                    const glm::vec4 drape = compositeImagery(options.imagery, glm::dvec2(w.x, w.y));
                    if (drape.w > 0.0f) {
                        const float imageShade = glm::mix(
                            1.0f, shade, float(std::clamp(options.imageryShade, 0.0, 1.0)));
                        c = drape.w >= 1.0f ? glm::vec3(drape) * imageShade
                                            : glm::mix(c, glm::vec3(drape) * imageShade, drape.w);
                    }
                }
                if (options.hazeMeters > 0.0)
                    c = glm::mix(c, kHorizon,
                                 float(1.0 - std::exp(-double(hit.t) / options.hazeMeters)));
            }
            img.rgb[3 * p + 0] = toByte(c.x);
            img.rgb[3 * p + 1] = toByte(c.y);
            img.rgb[3 * p + 2] = toByte(c.z);
        }
    });
    return img;
}

}  // namespace terracast
